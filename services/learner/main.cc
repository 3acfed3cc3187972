// softarm-learner: the DDPG learner service; see learner_app.h.
#include "services/common/run_lock.h"
#include "services/common/service_runtime.h"
#include "services/learner/learner_app.h"

int main(int argc, char** argv) {
  return softarm::services::ServiceMain(
      argc, argv,
      {"softarm-learner",
       "Learner: inserts the workers' transitions into replay, runs DDPG/TD3 updates under a\n"
       "samples-per-insert rate limiter, broadcasts actor weights and checkpoints itself;\n"
       "on start it resumes from the newest valid checkpoint of the run."},
      [](const softarm::services::RunConfig& c) {
        // The runs folder must be this host's own (throws ConfigError: exit 2) before
        // anything joins DDS.
        softarm::services::CheckLocalRunRoot(c);
        // The process owns the transport; the app runs over it until a signal stops it.
        auto participant = softarm::transport::CreateParticipant(c.Transport("learner"));
        softarm::services::LearnerApp app(c, *participant);
        softarm::services::StopOnSignal stop_on_signal([&app] { app.Stop(); });
        return app.Run();
      });
}
