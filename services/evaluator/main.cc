// softarm-evaluator: scores, keeps and serves the best policy; see evaluator_app.h.
#include "services/common/run_lock.h"
#include "services/common/service_runtime.h"
#include "services/evaluator/evaluator_app.h"

int main(int argc, char** argv) {
  return softarm::services::ServiceMain(
      argc, argv,
      {"softarm-evaluator",
       "Evaluator: scores each new actor on the position and tracking tasks without noise,\n"
       "publishes a report per version, keeps the best policy (persisted atomically in the\n"
       "run folder) and answers best-policy requests (softarm pull)."},
      [](const softarm::services::RunConfig& c) {
        // The runs folder must be this host's own (throws ConfigError: exit 2) before
        // anything joins DDS.
        softarm::services::CheckLocalRunRoot(c);
        // The process owns the transport; the app runs over it until a signal stops it.
        auto participant = softarm::transport::CreateParticipant(c.Transport("evaluator"));
        softarm::services::EvaluatorApp app(c, *participant);
        softarm::services::StopOnSignal stop_on_signal([&app] { app.Stop(); });
        return app.Run();
      });
}
