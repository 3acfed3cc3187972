// softarm-learner: inserts the workers' transitions into replay, runs DDPG/TD3 updates
// under a samples-per-insert rate limiter, broadcasts versioned actor weights and
// checkpoints its whole state.
//
// Data flow: transitions topic -> validation (libs/wire) -> pending queue -> rate limiter
// -> replay -> updates -> weights topic (every learner.publish_every_updates, from a
// publisher thread so that a 2 MB broadcast never stalls the updates).
//
// Contract: the caller owns the transport (a DDS participant in main.cc, the in-process
// one in tests) and must keep it alive while the app runs. Run() resumes from the newest
// valid checkpoint under <run>/checkpoints (a damaged one is skipped with a warning),
// loops over the steps below until Stop() or learner.max_updates, writes a final
// checkpoint and returns 0. Stop() may be called from any thread, before or during Run().
// When the limiter refuses inserts the learner stops taking from the transport, so the
// reliable transitions topic pushes back on the workers instead of anything being
// dropped. Checkpoints are written every learner.checkpoint_every_updates updates or
// learner.checkpoint_every_s seconds, atomically; a SIGKILL loses at most that period.
// Run() throws TransportError when the transport fails.
#ifndef SOFTARM_SERVICES_LEARNER_LEARNER_APP_H_
#define SOFTARM_SERVICES_LEARNER_LEARNER_APP_H_

#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <string>

#include "libs/agent/rate_limiter.h"
#include "libs/rl/checkpoint_rotation.h"
#include "libs/rl/learner.h"
#include "libs/transport/pubsub.h"
#include "services/common/run_config.h"
#include "services/common/service_runtime.h"
#include "services/learner/weights_broadcaster.h"

namespace softarm::services {

class LearnerApp {
 public:
  LearnerApp(const RunConfig& config, transport::Participant& participant);
  LearnerApp(const LearnerApp&) = delete;
  LearnerApp& operator=(const LearnerApp&) = delete;

  // Call once.
  int Run();
  void Stop() { stop_.Stop(); }

 private:
  using Clock = std::chrono::steady_clock;

  // The steps of Run(), in loop order.
  void Resume();          // newest valid checkpoint, limiter counters
  void TakeBatches();     // transport -> pending_, while pending_ is short
  bool InsertPending();   // pending_ -> replay, as the limiter allows
  bool Update();          // a bounded burst of updates, publishing every N
  void PublishWeights();  // actor + acks -> broadcaster
  bool AcksDue() const;   // taken batches not yet acknowledged for a while
  bool CheckpointDue() const;
  void WriteCheckpoint();  // save, then rotate
  void MaybePublishMetrics();
  void WaitForWork();  // nothing inserted or updated: wait briefly for data
  bool ReachedMaxUpdates() const;

  const RunConfig config_;
  transport::Participant& participant_;
  StopSource stop_;
  rl::CheckpointRotation checkpoints_;
  rl::Learner learner_;
  agent::RateLimiter limiter_;
  rl::Batch batch_;

  // Opened by Run() after Resume(), so nothing is taken before the state is restored.
  std::optional<transport::Subscriber<proto::TransitionBatch>> transitions_;
  std::optional<transport::Publisher<proto::Metrics>> metrics_pub_;
  std::optional<WeightsBroadcaster> broadcaster_;

  std::deque<proto::TransitionBatch> pending_;
  // Highest batch seq taken per worker, sent back with the weights (credit window).
  std::map<std::string, std::uint64_t> taken_seq_;
  bool taken_since_offer_ = false;
  Clock::time_point last_offer_;
  std::int64_t updates_since_publish_ = 0;
  std::int64_t last_ckpt_updates_ = 0;
  Clock::time_point last_ckpt_time_;

  // Metrics: totals, and the window since the last snapshot.
  MetricsBuilder metrics_;
  std::map<std::string, Clock::time_point> workers_seen_;
  std::uint64_t bad_batches_ = 0;
  double lag_sum_ = 0;
  std::uint64_t lag_count_ = 0;
  Clock::time_point window_start_;
  std::int64_t window_updates_ = 0;
  std::int64_t window_inserts_ = 0;
  Clock::time_point next_metrics_;
};

}  // namespace softarm::services

#endif  // SOFTARM_SERVICES_LEARNER_LEARNER_APP_H_
