// softarm-learner: inserts the workers' transitions into replay, runs DDPG/TD3 updates
// under a samples-per-insert rate limiter, broadcasts versioned actor weights and
// checkpoints its whole state.
//
// Data flow: transitions topic -> validation (libs/wire) -> pending queue -> rate limiter
// -> replay -> updates -> weights topic (every learner.publish_every_updates, from a
// publisher thread so that a 2 MB broadcast never stalls the updates).
//
// Contract: Run() resumes from the newest valid checkpoint under <run>/checkpoints (a
// damaged one is skipped with a warning), blocks until SIGINT/SIGTERM or
// learner.max_updates, writes a final checkpoint and returns 0. When the limiter refuses
// inserts the learner stops taking from DDS, so the reliable transitions topic pushes
// back on the workers instead of anything being dropped. Checkpoints are written every
// learner.checkpoint_every_updates updates or learner.checkpoint_every_s seconds,
// atomically; a SIGKILL loses at most that period.
#ifndef SOFTARM_SERVICES_LEARNER_LEARNER_APP_H_
#define SOFTARM_SERVICES_LEARNER_LEARNER_APP_H_

#include "services/common/run_config.h"

namespace softarm::services {

class LearnerApp {
 public:
  explicit LearnerApp(const RunConfig& config) : config_(config) {}
  int Run();

 private:
  RunConfig config_;
};

}  // namespace softarm::services

#endif  // SOFTARM_SERVICES_LEARNER_LEARNER_APP_H_
