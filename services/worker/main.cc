// softarm-worker: a rollout worker; see worker_app.h.
#include "services/common/service_runtime.h"
#include "services/worker/worker_app.h"

int main(int argc, char** argv) {
  return softarm::services::ServiceMain(
      argc, argv,
      {"softarm-worker",
       "Rollout worker: steps a batch of soft-arm environments with the latest actor plus\n"
       "its own exploration noise and streams the transitions to the learner over DDS."},
      [](const softarm::services::RunConfig& c) {
        // The process owns the transport; the app runs over it until a signal stops it.
        auto participant = softarm::transport::CreateParticipant(c.Transport(c.worker.id));
        softarm::services::WorkerApp app(c, *participant);
        softarm::services::StopOnSignal stop_on_signal([&app] { app.Stop(); });
        return app.Run();
      });
}
