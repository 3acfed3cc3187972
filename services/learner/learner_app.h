// softarm-learner: inserts the workers' transitions into replay, runs DDPG/TD3 updates
// under a samples-per-insert rate limiter, broadcasts versioned actor weights and
// checkpoints its whole state.
//
// Data flow: transitions topic -> validation (libs/wire) -> pending queue -> rate limiter
// -> replay -> updates -> weights topic (every learner.publish_every_updates, from a
// publisher thread so that a 2 MB broadcast never stalls the updates).
//
// Ownership: the constructor takes <run>/learner.lock (services/common/run_lock.h) and
// throws RunHeldError naming the holder when another learner has it. The lock cannot
// see a learner of the same run id with another run folder (another host), so learners
// also listen on the metrics topic, where every learner announces its identity (an
// epoch: start time and random incarnation) each metrics period: a learner that hears a
// live learner of the run that started before it (and is not its predecessor) steps
// down: Run() logs the holder (host, pid, incarnation) and returns kExitNotOwner without
// a checkpoint. A fresh learner (no predecessor in its lock) first listens for
// learner.ownership_probe_s before it takes or publishes anything; a later one is
// ignored (logged once) by the earlier one, and workers ignore its weights. Every weights
// message carries this learner's identity, the incarnation that held the lock before it
// and the updates it resumed from, which is how workers and the evaluator tell a
// successor from a foreign learner (services/common/incarnation.h).
//
// Contract: the caller owns the transport (a DDS participant in main.cc, the in-process
// one in tests) and must keep it alive while the app runs. Run() resumes from the newest
// valid checkpoint under <run>/checkpoints (a damaged one is skipped with a warning),
// loops over the steps below until Stop() or learner.max_updates, writes a final
// checkpoint and returns 0; 1 when the final checkpoint cannot be written (three tries a
// second apart). A failed periodic checkpoint is logged, counted (metric
// checkpoint_failures) and retried after a backoff (1 s doubling to 60 s), never in a
// hot loop. Stop() may be called from any thread, before or during Run().
// When the limiter refuses inserts the learner stops taking from the transport, so the
// reliable transitions topic pushes back on the workers instead of anything being
// dropped. Checkpoints are written every learner.checkpoint_every_updates updates or
// learner.checkpoint_every_s seconds, atomically; a SIGKILL loses at most that period.
// Run() throws TransportError when the transport fails. Each batch, named by (worker id,
// worker incarnation, seq), is taken once: a copy DDS hands over again (a writer's
// retained history after a partition) is dropped, counted (duplicate_batches) and
// neither acknowledged nor counted in batches_taken.<worker>.
// With learner.gemm auto and fp32 GEMMs, the first update measures the kernel of each shape (at
// most ~0.3 s, nn::SetGemmTuning) and the plan is saved to <run>/gemm_plan.pb; a
// restart on the same CPU and build loads it instead (another CPU's or build's plan, or
// a damaged file, is ignored with a warning and measured anew).
#ifndef SOFTARM_SERVICES_LEARNER_LEARNER_APP_H_
#define SOFTARM_SERVICES_LEARNER_LEARNER_APP_H_

#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>

#include "libs/agent/batch_ledger.h"
#include "libs/agent/rate_limiter.h"
#include "libs/rl/checkpoint_rotation.h"
#include "libs/rl/learner.h"
#include "libs/transport/pubsub.h"
#include "services/common/run_config.h"
#include "services/common/run_lock.h"
#include "services/common/service_runtime.h"
#include "services/learner/weights_broadcaster.h"

namespace softarm::services {

// Another process holds the run's lock.
class RunHeldError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Run()'s result when an earlier learner of the run id is live elsewhere.
inline constexpr int kExitNotOwner = 3;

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
  void SetUpGemmPlan();      // learner.gemm auto: measure per shape, or reuse <run>/gemm_plan.pb
  void MaybeSaveGemmPlan();  // the plan grew: save it for a restart
  void Resume();             // newest valid checkpoint, limiter counters
  void TakeBatches();        // transport -> pending_, while pending_ is short
  bool InsertPending();      // pending_ -> replay, as the limiter allows
  bool Update();             // a bounded burst of updates, publishing every N
  void PublishWeights();     // actor + acks -> broadcaster
  bool AcksDue() const;      // taken batches not yet acknowledged for a while
  bool CheckpointDue() const;
  bool WriteCheckpoint();  // save, then rotate; false (counted, backoff set) on failure
  void MaybePublishMetrics();
  void WaitForWork();  // nothing inserted or updated: wait briefly for data
  bool ReachedMaxUpdates() const;
  // Logs a copy refused by ledger_ (rate-limited), with the transport's sender ids.
  void LogCopy(const proto::TransitionBatch& b);
  // Metrics subscriber thread: an earlier live learner of the run sets holder_.
  void OnMetrics(const proto::Metrics& m);
  // The earlier learner heard, if any; `wait` listens up to that long for one first.
  std::optional<proto::ProcessIdentity> Holder(std::chrono::duration<double> wait);
  int StepDown(const proto::ProcessIdentity& holder);

  const RunConfig config_;
  transport::Participant& participant_;
  const proto::ProcessIdentity identity_;
  // Taken first, before the replay is allocated: a second learner fails fast.
  RunLock lock_;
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
  // Batches taken per worker id by this process (metric batches_taken.<id>).
  std::map<std::string, std::uint64_t> taken_count_;
  // Each (worker, worker incarnation, seq) is taken once: copies are dropped and counted.
  agent::BatchLedger ledger_;
  bool taken_since_offer_ = false;
  Clock::time_point last_offer_;
  std::int64_t updates_since_publish_ = 0;
  std::int64_t last_ckpt_updates_ = 0;
  std::int64_t resumed_updates_ = 0;
  std::string gemm_plan_path_;  // empty: learner.gemm names a fixed kernel
  std::size_t gemm_plan_saved_ = 0;
  std::int64_t next_plan_check_ = 1;
  Clock::time_point last_ckpt_time_;
  std::uint64_t checkpoint_failures_ = 0;
  Clock::time_point retry_checkpoint_at_{};
  std::string last_saved_;  // path of the last checkpoint written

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

  std::mutex owner_mu_;
  std::optional<proto::ProcessIdentity> holder_;  // an earlier learner of the run
  std::set<std::string> later_learners_;          // logged once each
  // Last: its dispatch thread calls OnMetrics.
  std::optional<transport::Subscriber<proto::Metrics>> owners_;
};

}  // namespace softarm::services

#endif  // SOFTARM_SERVICES_LEARNER_LEARNER_APP_H_
