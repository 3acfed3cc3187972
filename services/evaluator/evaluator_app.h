// softarm-evaluator: scores policies as they are published, keeps the best one and
// serves it.
//
// Data flow: weights topic -> mailbox (newest version, every evaluator.every_kth) ->
// evaluation suite without noise (libs/eval) -> eval_reports topic; best (eval::Outranks:
// goal met, then score) -> <run>/best_policy.pb (a PolicyFile, written atomically) ->
// policy request/reply.
//
// Ownership: the constructor takes <run>/evaluator.lock and throws std::runtime_error
// naming the holder when another evaluator has it. It scores only the weights of the
// learner incarnation it follows (services/common/incarnation.h), and its reports,
// replies and metrics carry its identity, so `pull` and `watch` can tell two evaluators
// apart.
//
// Contract: the caller owns the transport and keeps it alive while the app lives. The
// constructor loads a previous best policy of the run if there is one (so a restart
// keeps it) and starts serving best-policy requests. Run() scores the IK baseline once
// (evaluator.baseline), re-announces a kept best, then evaluates until Stop() and
// returns 0, or 1 when the best policy it found could not be written (a failed write is
// retried after a backoff of 1 s doubling to 60 s, and once more at the end; reports say
// is_best only for a policy that is on disk). Stop() may be called from any thread; Run() notices
// it within 200 ms or after the evaluation in progress. Evaluation runs on Run()'s thread, and
// with evaluator.max_duty < 1 it rests between evaluations; weights arriving meanwhile replace
// each other (only the newest waits).
// Best-policy requests are answered from the request subscriber's thread with the persisted best,
// never a half-written one. The constructor and Run() throw TransportError when the transport
// fails.
#ifndef SOFTARM_SERVICES_EVALUATOR_EVALUATOR_APP_H_
#define SOFTARM_SERVICES_EVALUATOR_EVALUATOR_APP_H_

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <mutex>
#include <optional>

#include "libs/transport/pubsub.h"
#include "libs/transport/request_reply.h"
#include "proto/policy_file.pb.h"
#include "services/common/incarnation.h"
#include "services/common/latest_mailbox.h"
#include "services/common/run_config.h"
#include "services/common/run_lock.h"
#include "services/common/service_runtime.h"

namespace softarm::services {

class EvaluatorApp {
 public:
  EvaluatorApp(const RunConfig& config, transport::Participant& participant);
  EvaluatorApp(const EvaluatorApp&) = delete;
  EvaluatorApp& operator=(const EvaluatorApp&) = delete;

  int Run();
  void Stop() { stop_.Stop(); }

 private:
  using Clock = std::chrono::steady_clock;

  // The steps of Run().
  void ScoreBaseline();
  void AnnounceKeptBest();
  // Evaluates `w` when it falls due (every_kth) and is a loadable actor.
  void Consider(const proto::ActorWeights& w);
  // Persists `file` as the best policy; false (logged, counted, kept for a retry after a
  // backoff) when it cannot be written.
  bool KeepBest(proto::PolicyFile file);
  void RetrySave();
  void PublishReport(proto::EvaluationReport r);
  void MaybePublishMetrics();
  // Request thread: the persisted best, or found = false.
  proto::PolicyReply ServeBest(const proto::PolicyRequest& request) const;

  const RunConfig config_;
  // The suite and its unreachable tasks, built once in Run() before any evaluation.
  eval::EvalSuite suite_;
  const proto::ProcessIdentity identity_;
  RunLock lock_;  // <run>/evaluator.lock: one evaluator per run
  IncarnationFollower follower_;
  const std::filesystem::path best_path_;
  const Clock::time_point started_;
  StopSource stop_;
  mutable std::mutex best_mu_;                     // guards best_ (read by the request thread)
  std::optional<proto::PolicyFile> best_;          // the one on disk
  std::optional<proto::PolicyFile> unsaved_best_;  // better, but its write failed
  std::uint64_t best_write_failures_ = 0;
  Clock::time_point retry_save_at_{};

  transport::Publisher<proto::EvaluationReport> reports_;
  transport::Publisher<proto::Metrics> metrics_pub_;
  LatestMailbox<proto::ActorWeights> mailbox_;

  MetricsBuilder metrics_;
  std::uint64_t evaluated_ = 0;
  std::uint64_t bad_weights_ = 0;
  std::uint64_t considered_ = 0;
  double last_eval_s_ = 0;
  Clock::time_point rest_until_{};  // evaluator.max_duty: no new evaluation before
  Clock::time_point next_metrics_;

  // Last: their threads call into the state above, so they stop before it goes.
  transport::Subscriber<proto::ActorWeights> weights_;
  transport::PolicyServer server_;
};

}  // namespace softarm::services

#endif  // SOFTARM_SERVICES_EVALUATOR_EVALUATOR_APP_H_
