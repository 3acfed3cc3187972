// softarm-worker: steps a batch of environments with the latest actor and its own
// exploration noise, and streams the transitions to the learner.
//
// Data flow: weights topic -> (latest version, applied between steps, never stopping)
// -> RolloutActor -> BatchBuilder -> transitions topic. Episode statistics and rates go
// to the metrics topic every metrics.period_s.
//
// Contract: Run() blocks until SIGINT/SIGTERM or worker.max_env_steps, then flushes the
// pending batch and returns 0. Publishing blocks under the learner's back-pressure (the
// learner's rate limiter holds inserts); a publish that times out is retried, never
// dropped. Weights (validated once, by the subscriber) whose architecture differs from
// the configured actor are counted and skipped.
#ifndef SOFTARM_SERVICES_WORKER_WORKER_APP_H_
#define SOFTARM_SERVICES_WORKER_WORKER_APP_H_

#include "services/common/run_config.h"

namespace softarm::services {

class WorkerApp {
 public:
  explicit WorkerApp(const RunConfig& config) : config_(config) {}
  int Run();

 private:
  RunConfig config_;
};

}  // namespace softarm::services

#endif  // SOFTARM_SERVICES_WORKER_WORKER_APP_H_
