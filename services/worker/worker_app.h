// softarm-worker: steps a batch of environments with the latest actor and its own
// exploration noise, and streams the transitions to the learner.
//
// Data flow: weights topic -> mailbox (latest version, applied between steps, never
// stopping) -> RolloutActor -> BatchBuilder -> transitions topic. Episode statistics and
// rates go to the metrics topic every metrics.period_s.
//
// Contract: the caller owns the transport and keeps it alive while the app runs. Run()
// (optionally) waits for the learner's first weights, then steps until Stop() or
// worker.max_env_steps, flushes the pending batch and returns 0; stopped while waiting
// for weights it returns 0 at once. Stop() may be called from any thread. Batches hold
// at most worker.batch_transitions: a step that adds more (a burst of episode ends with
// hindsight relabels) is split. Each batch waits for credit
// (worker.max_transitions_in_flight unacknowledged transitions, with the credit_timeout_s
// valve; written off when the learner's reader is matched again after none was, as
// after a partition) and then blocks under the learner's back-pressure; a publish that
// times out is retried, never dropped. Every batch carries this process's incarnation,
// so the learner takes each one once. Following a successor learner, the worker
// publishes on a new transitions writer (RenewWriter). Weights (validated once, by the subscriber)
// whose architecture differs from the configured actor are counted and skipped. Run()
// throws TransportError when the transport fails.
#ifndef SOFTARM_SERVICES_WORKER_WORKER_APP_H_
#define SOFTARM_SERVICES_WORKER_WORKER_APP_H_

#include <atomic>
#include <chrono>
#include <cstdint>
#include <future>
#include <memory>
#include <optional>

#include "libs/agent/credit_window.h"
#include "libs/agent/rollout.h"
#include "libs/rl/transitions_codec.h"
#include "libs/transport/pubsub.h"
#include "services/common/incarnation.h"
#include "services/common/latest_mailbox.h"
#include "services/common/run_config.h"
#include "services/common/service_runtime.h"

namespace softarm::services {

class WorkerApp {
 public:
  WorkerApp(const RunConfig& config, transport::Participant& participant);
  WorkerApp(const WorkerApp&) = delete;
  WorkerApp& operator=(const WorkerApp&) = delete;

  int Run();
  void Stop() { stop_.Stop(); }

 private:
  using Clock = std::chrono::steady_clock;

  // Subscriber thread: credit from the acks, weights into the mailbox.
  void OnWeights(proto::ActorWeights&& w);
  // The steps of Run().
  bool WaitForFirstWeights();  // false: stopped while waiting
  void StartActing();          // builds the rollout with the current actor
  void ApplyNewestWeights();   // between steps and while waiting for credit
  bool LoadWeights(const proto::ActorWeights& w, nn::Mlp* out);  // false: counted, skipped
  void StepEnvs();
  // Publishes what the builder holds, split into batches of at most
  // worker.batch_transitions, each under credit.
  void FlushBatch();
  // Credit, then publish with retries; false when stopped before it was sent.
  bool SendBatch(const proto::TransitionBatch& msg);
  void WaitForCredit(std::uint64_t seq, std::int64_t transitions);
  // After a switch to a successor learner: a new transitions writer. The old one stays
  // matched with the dead learner's reader until its lease ends (Cyclone's keep-all
  // writer then blocks once its history is unacknowledged, ~10 s), and hands the
  // successor its retained batches, which the successor takes at its rate limiter's pace
  // before it acks anything newer (18.5 s in a traced run). The batches in flight when the
  // learner died (at most one credit window) are written off, as before.
  void RenewWriter();
  // Feeds the transitions writer's matched readers to the credit window (a healed
  // partition writes the window off) and logs when the learner's reader goes and comes.
  void WatchLearnersReader();
  // True when sent; false when stopped while the learner pushed back (not sent).
  bool PublishBatch(const proto::TransitionBatch& msg);
  // Also called while a publish waits for credit or back-pressure, so a blocked worker
  // still shows up as alive on the metrics topic.
  void MaybePublishMetrics();
  bool ReachedMaxEnvSteps() const;

  const RunConfig config_;
  const std::string id_;
  const proto::ProcessIdentity identity_;
  // The learner incarnation this worker acts for (acks and weights of others ignored).
  IncarnationFollower follower_;
  std::atomic<bool> switch_pending_{false};
  std::atomic<bool> writer_stale_{false};  // set on a switch, consumed by SendBatch
  std::uint64_t writers_renewed_ = 0;
  StopSource stop_;
  transport::Participant& participant_;
  // Renewed (RenewWriter) when the worker follows a successor learner.
  std::unique_ptr<transport::Publisher<proto::TransitionBatch>> transitions_;
  std::future<void> retiring_;  // deletes a renewed writer's predecessor
  transport::Publisher<proto::Metrics> metrics_pub_;
  LatestMailbox<proto::ActorWeights> mailbox_;
  agent::CreditWindow credit_;
  nn::Mlp actor_;              // the configured actor until weights arrive
  std::uint64_t version_ = 0;  // of actor_ before acting
  std::optional<agent::RolloutActor> rollout_;
  rl::BatchBuilder builder_;

  std::uint64_t seq_ = 0;
  std::uint64_t published_ = 0;
  std::uint64_t published_seq_ = 0;
  std::uint64_t publish_retries_ = 0;
  std::uint64_t credit_waits_ = 0;
  std::uint64_t split_bursts_ = 0;  // flushes split into several batches
  // Windows written off: a successor learner, or the learner's reader matched again.
  std::atomic<std::uint64_t> credit_write_offs_{0};
  Clock::time_point reader_lost_since_;  // when credit_ last saw the reader go
  std::uint64_t bad_weights_ = 0;
  std::uint64_t episodes_ = 0;
  std::uint64_t successes_ = 0;
  MetricsBuilder metrics_;
  Clock::time_point next_metrics_;
  Clock::time_point window_start_;
  std::int64_t window_steps_ = 0;
  std::int64_t window_episodes_ = 0;
  double return_sum_ = 0;
  double final_dist_sum_ = 0;
  Clock::duration window_waiting_{};  // of the window, spent waiting for the learner
  // The last window in which episodes ended (watchers show it with its age).
  struct EpisodeWindow {
    double success_rate = 0, mean_return = 0, mean_final_distance_mm = 0;
    Clock::time_point at;
  };
  std::optional<EpisodeWindow> last_episodes_;

  // Last: its dispatch thread calls OnWeights, so it stops before the state above goes.
  transport::Subscriber<proto::ActorWeights> weights_;
};

}  // namespace softarm::services

#endif  // SOFTARM_SERVICES_WORKER_WORKER_APP_H_
