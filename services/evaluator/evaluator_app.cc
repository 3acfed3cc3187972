#include "services/evaluator/evaluator_app.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <thread>

#include "libs/agent/trainer.h"
#include "libs/eval/ranking.h"
#include "libs/eval/reports_codec.h"
#include "libs/nn/gemm.h"
#include "libs/nn/network_codec.h"
#include "libs/policy/policy_controller.h"
#include "libs/policy/policy_file.h"
#include "libs/wire/limits.h"
#include "services/common/metric_names.h"
#include "services/common/process_identity.h"

namespace softarm::services {
namespace {

// A previous best policy of the run (kept across restarts), if it loads.
std::optional<proto::PolicyFile> LoadKeptBest(const RunConfig& config,
                                              const std::filesystem::path& path) {
  std::filesystem::create_directories(config.RunDir());
  if (!std::filesystem::exists(path)) return std::nullopt;
  auto loaded = policy::LoadPolicyFile(path.string());
  if (!loaded.ok()) {
    spdlog::warn("evaluator: ignoring {}: {}", path.string(), loaded.error().message());
    return std::nullopt;
  }
  spdlog::info("evaluator: kept best policy v{} (score {:.2f}) from {}",
               loaded->file.policy_version(), loaded->file.report().score(), path.string());
  return std::move(loaded->file);
}

RunLock TakeEvaluatorLock(const RunConfig& config, const proto::ProcessIdentity& me) {
  std::string error;
  std::optional<RunLock> lock = RunLock::Acquire(config.RunDir(), "evaluator", me, &error);
  if (!lock) throw std::runtime_error("evaluator: " + error);
  return std::move(*lock);
}

}  // namespace

EvaluatorApp::EvaluatorApp(const RunConfig& config, transport::Participant& participant)
    : config_(config),
      identity_(MakeProcessIdentity(metric::kRoleEvaluator, "evaluator")),
      lock_(TakeEvaluatorLock(config_, identity_)),
      follower_(config_.FollowerSlack()),
      best_path_(std::filesystem::path(config_.RunDir()) / "best_policy.pb"),
      started_(Clock::now()),
      best_(LoadKeptBest(config_, best_path_)),
      reports_(participant),
      metrics_pub_(participant),
      metrics_("evaluator", metric::kRoleEvaluator),
      weights_(participant,
               [this](proto::ActorWeights&& w, const transport::SampleMeta&) {
                 const IncarnationFollower::Decision d = follower_.Consider(w);
                 if (!d.log.empty()) {
                   if (d.accept) {
                     spdlog::info("evaluator: {}", d.log);
                   } else {
                     spdlog::error("evaluator: {}", d.log);
                   }
                 }
                 if (!d.accept) return;
                 if (d.switched) {
                   mailbox_.Replace(std::move(w));  // its versions restart from its checkpoint
                 } else {
                   mailbox_.Put(std::move(w));
                 }
               }),
      server_(participant, [this](const proto::PolicyRequest& r) { return ServeBest(r); }) {
  nn::SetBlasThreads(1);
  metrics_.SetSender(identity_);
  spdlog::info("evaluator: {} holds {}", Describe(identity_), lock_.path());
}

int EvaluatorApp::Run() {
  ScoreBaseline();
  AnnounceKeptBest();
  next_metrics_ = Clock::now();
  const double duty = config_.evaluator.max_duty;
  while (!stop_.stop_requested()) {
    const Clock::time_point now = Clock::now();
    if (now < rest_until_) {
      // In slices, so that Stop(), metrics and save retries stay prompt.
      std::this_thread::sleep_for(
          std::min<Clock::duration>(rest_until_ - now, std::chrono::milliseconds(200)));
    } else if (std::optional<proto::ActorWeights> w =
                   mailbox_.WaitTake(std::chrono::milliseconds(200))) {
      const std::uint64_t before = evaluated_;
      Consider(*w);
      if (evaluated_ != before && duty < 1.0) {
        rest_until_ =
            Clock::now() + std::chrono::duration_cast<Clock::duration>(
                               std::chrono::duration<double>(last_eval_s_ * (1.0 / duty - 1.0)));
      }
    }
    if (unsaved_best_ && Clock::now() >= retry_save_at_) RetrySave();
    MaybePublishMetrics();
  }
  if (unsaved_best_) RetrySave();
  next_metrics_ = Clock::now();
  MaybePublishMetrics();  // the final counts, write failures included
  reports_.WaitForAcknowledgments(std::chrono::milliseconds(1000));
  spdlog::info("evaluator: stopped after {} evaluations", evaluated_);
  if (unsaved_best_) {
    // Built piecewise: GCC 12 warns (-Wrestrict, falsely) on "v" + std::to_string(...).
    std::string on_disk = "nothing";
    if (best_) on_disk = fmt::format("v{}", best_->policy_version());
    spdlog::error(
        "evaluator: the best policy v{} could not be written to {} ({} failed writes); the "
        "file there holds {}",
        unsaved_best_->policy_version(), best_path_.string(), best_write_failures_, on_disk);
    return 1;
  }
  return 0;
}

void EvaluatorApp::RetrySave() {
  proto::PolicyFile file = *unsaved_best_;
  if (KeepBest(std::move(file))) {
    spdlog::info("evaluator: best policy v{} written on retry", best_->policy_version());
  }
}

void EvaluatorApp::ScoreBaseline() {
  const agent::TrainerSettings& t = config_.trainer;
  const auto start = Clock::now();
  // The suite once, and the tasks the IK baseline cannot do (left out of every score).
  suite_ = eval::BuildSuite(t.env, t.eval);
  const eval::EvalReport b = eval::MarkUnreachable(t.env, t.eval, &suite_);
  spdlog::info(
      "evaluator: IK baseline score {:.2f}, success {:.2f}, steady-state {:.3f} mm, "
      "tracking {:.3f} mm, {} unreachable tasks ({:.1f} s)",
      b.score, b.position_success_rate, b.steady_state_mean_mm, b.tracking_mean_mm,
      b.unreachable_count, std::chrono::duration<double>(Clock::now() - start).count());
  if (!config_.evaluator.baseline) return;
  proto::EvaluationReport r = eval::ToProto(b);
  r.set_baseline(true);
  PublishReport(r);
}

void EvaluatorApp::AnnounceKeptBest() {
  // Re-announced so watchers and `softarm train` see it after a restart.
  std::optional<proto::EvaluationReport> r;
  {
    std::lock_guard lock(best_mu_);
    if (best_) r = best_->report();
  }
  if (!r) return;
  r->set_is_best(true);
  PublishReport(*r);
}

void EvaluatorApp::Consider(const proto::ActorWeights& w) {
  if (++considered_ % static_cast<std::uint64_t>(config_.evaluator.every_kth) != 0) {
    spdlog::debug("evaluator: skipping weights v{} (every_kth {})", w.version(),
                  config_.evaluator.every_kth);
    return;
  }
  const nn::Mlp actor = nn::MlpFromValidatedProto(w.actor());  // the subscriber validated it
  if (actor.input_size() != env::ObservationSize(config_.trainer.env.observation) ||
      actor.output_size() != env::kActionDim) {
    ++bad_weights_;
    spdlog::warn("evaluator: ignoring weights v{}: not an actor of the environment's widths",
                 w.version());
    return;
  }
  const agent::TrainerSettings& t = config_.trainer;
  const auto start = Clock::now();
  const eval::EvalReport e = eval::Evaluate(t.env, t.eval, suite_, policy::PolicyController(actor));
  last_eval_s_ = std::chrono::duration<double>(Clock::now() - start).count();
  ++evaluated_;
  proto::EvaluationReport r = eval::ToProto(e);
  r.set_policy_version(w.version());
  r.set_updates(w.updates());
  r.set_env_steps(w.inserted_transitions());
  bool is_best = false;
  {
    std::lock_guard lock(best_mu_);
    // Ranked against the best found, saved or not (an unsaved one is retried).
    const proto::PolicyFile* current = unsaved_best_ ? &*unsaved_best_ : best_ ? &*best_ : nullptr;
    is_best = current == nullptr || eval::Outranks(r, current->report());
  }
  if (is_best) {
    r.set_is_best(true);
    // A report says is_best only for a policy that is on disk (and served).
    r.set_is_best(KeepBest(policy::MakePolicyFile(w.actor(), policy::ToProto(t.env),
                                                  {.policy_version = w.version(),
                                                   .updates = w.updates(),
                                                   .report = r,
                                                   .run_id = config_.run_id,
                                                   .saved_time_ns = NowNs()})));
  }
  PublishReport(r);
  spdlog::info(
      "evaluator: v{} score {:.2f} success {:.2f} steady-state {:.2f} mm tracking "
      "{:.2f}/{:.2f} mm{}",
      w.version(), e.score, e.position_success_rate, e.steady_state_mean_mm, e.tracking_mean_mm,
      e.tracking_max_mm, is_best ? " (best)" : "");
}

bool EvaluatorApp::KeepBest(proto::PolicyFile file) {
  // Written before it is served: a reply never carries a policy that is not on disk.
  if (const util::Status saved = policy::SavePolicyFile(best_path_.string(), file); !saved.ok()) {
    ++best_write_failures_;
    // 1 s, 2 s, 4 s, ... up to 60 s between tries; the newest best replaces an older
    // unsaved one.
    const auto backoff =
        std::chrono::seconds(1 << std::min<std::uint64_t>(best_write_failures_ - 1, 6));
    retry_save_at_ = Clock::now() + std::min<Clock::duration>(backoff, std::chrono::seconds(60));
    spdlog::error("evaluator: cannot persist the best policy v{} ({} failures so far): {}",
                  file.policy_version(), best_write_failures_, saved.error().message());
    std::lock_guard lock(best_mu_);
    unsaved_best_ = std::move(file);
    return false;
  }
  spdlog::debug("evaluator: best policy v{} written to {}", file.policy_version(),
                best_path_.string());
  std::lock_guard lock(best_mu_);
  best_ = std::move(file);
  unsaved_best_.reset();
  return true;
}

void EvaluatorApp::PublishReport(proto::EvaluationReport r) {
  r.set_schema_version(wire::kSchemaVersion);
  r.set_evaluator_id("evaluator");
  *r.mutable_sender() = identity_;
  r.set_time_ns(NowNs());
  r.set_suite_seed(config_.trainer.eval.heldout_seed);
  reports_.Publish(r);
}

void EvaluatorApp::MaybePublishMetrics() {
  const auto now = Clock::now();
  if (now < next_metrics_) return;
  namespace m = metric;
  double best_score = 0;
  std::uint64_t best_version = 0;
  {
    std::lock_guard lock(best_mu_);
    if (best_) {
      best_score = best_->report().score();
      best_version = best_->policy_version();
    }
  }
  metrics_.Counter(m::kEvaluated, "policies", evaluated_)
      .Counter(m::kWeightsReceived, "messages", mailbox_.received())
      .Counter(m::kBadWeights, "messages", bad_weights_)
      .Counter(m::kForeignWeights, "messages", follower_.refused())
      .Counter(m::kBestWriteFailures, "writes", best_write_failures_)
      .Gauge(m::kBestScore, "score", best_score)
      .Gauge(m::kBestVersion, "version", static_cast<double>(best_version))
      .Gauge(m::kLastEvalS, "s", last_eval_s_)
      .Gauge(m::kUptimeS, "s", std::chrono::duration<double>(now - started_).count())
      .Gauge(m::kHealthy, "bool", 1.0);
  metrics_pub_.Publish(metrics_.Take());
  next_metrics_ = After(now, config_.metrics_period_s);
}

proto::PolicyReply EvaluatorApp::ServeBest(const proto::PolicyRequest& request) const {
  proto::PolicyReply reply;
  *reply.mutable_sender() = identity_;
  std::lock_guard lock(best_mu_);
  if (!best_) {
    reply.set_found(false);
    reply.set_error("no policy evaluated yet");
    spdlog::debug("evaluator: request {} of {}: no policy yet", request.request_id(),
                  request.client_id());
    return reply;
  }
  reply.set_found(true);
  proto::ActorWeights* w = reply.mutable_policy();
  w->set_schema_version(wire::kSchemaVersion);
  w->set_version(std::max<std::uint64_t>(best_->policy_version(), 1));
  w->set_updates(best_->updates());
  w->set_learner_id("learner");
  *w->mutable_actor() = best_->actor();
  *reply.mutable_report() = best_->report();
  *reply.mutable_environment() = best_->environment();
  spdlog::debug("evaluator: request {} of {}: served best policy v{}", request.request_id(),
                request.client_id(), best_->policy_version());
  return reply;
}

}  // namespace softarm::services
