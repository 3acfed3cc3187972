// softarm-evaluator: scores policies as they are published, keeps the best one and
// serves it.
//
// Data flow: weights topic -> (newest version, every evaluator.every_kth) -> evaluation
// suite without noise (libs/eval) -> eval_reports topic; best (eval::Outranks: goal met,
// then score) -> <run>/best_policy.pb
// (a PolicyFile, written atomically) -> policy request/reply.
//
// Contract: Run() loads a previous best policy of the run if there is one (so a restart
// keeps it), scores the IK baseline once (evaluator.baseline), then evaluates until
// SIGINT/SIGTERM and returns 0. Evaluation runs on the main thread; weights arriving
// meanwhile replace each other (only the newest waits). Best-policy requests are
// answered from the subscriber thread with the persisted best, never a half-written one.
#ifndef SOFTARM_SERVICES_EVALUATOR_EVALUATOR_APP_H_
#define SOFTARM_SERVICES_EVALUATOR_EVALUATOR_APP_H_

#include "services/common/run_config.h"

namespace softarm::services {

class EvaluatorApp {
 public:
  explicit EvaluatorApp(const RunConfig& config) : config_(config) {}
  int Run();

 private:
  RunConfig config_;
};

}  // namespace softarm::services

#endif  // SOFTARM_SERVICES_EVALUATOR_EVALUATOR_APP_H_
