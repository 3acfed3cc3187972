#include "services/evaluator/evaluator_app.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <mutex>
#include <optional>

#include "libs/agent/trainer.h"
#include "libs/eval/ranking.h"
#include "libs/nn/gemm.h"
#include "libs/transport/pubsub.h"
#include "libs/transport/request_reply.h"
#include "libs/wire/limits.h"
#include "libs/wire/network_codec.h"
#include "libs/wire/policy_file.h"
#include "libs/wire/reports_codec.h"
#include "services/common/service_runtime.h"

namespace softarm::services {
namespace {

using Clock = std::chrono::steady_clock;

class Inbox {
 public:
  void Put(proto::ActorWeights&& w) {
    std::lock_guard lock(mu_);
    ++received_;
    if (latest_ && latest_->version() >= w.version()) return;
    latest_ = std::move(w);
    cv_.notify_all();
  }
  std::optional<proto::ActorWeights> Wait(std::chrono::milliseconds timeout) {
    std::unique_lock lock(mu_);
    cv_.wait_for(lock, timeout, [this] { return latest_.has_value(); });
    std::optional<proto::ActorWeights> out = std::move(latest_);
    latest_.reset();
    return out;
  }
  std::uint64_t received() {
    std::lock_guard lock(mu_);
    return received_;
  }

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  std::optional<proto::ActorWeights> latest_;
  std::uint64_t received_ = 0;
};

}  // namespace

int EvaluatorApp::Run() {
  nn::SetBlasThreads(1);
  const agent::TrainerSettings& t = config_.trainer;
  const std::filesystem::path best_path =
      std::filesystem::path(config_.RunDir()) / "best_policy.pb";
  std::filesystem::create_directories(config_.RunDir());
  const auto started = Clock::now();

  std::mutex best_mu;  // guards `best` (read by the request handler thread)
  std::optional<proto::PolicyFile> best;
  {
    std::string error;
    if (std::filesystem::exists(best_path)) {
      if (auto loaded = wire::LoadPolicyFile(best_path.string(), &error)) {
        best = loaded->file;
        spdlog::info("evaluator: kept best policy v{} (score {:.2f}) from {}",
                     best->policy_version(), best->report().score(), best_path.string());
      } else {
        spdlog::warn("evaluator: ignoring {}: {}", best_path.string(), error);
      }
    }
  }

  auto participant = transport::CreateParticipant(TransportFor(config_));
  transport::Publisher<proto::EvaluationReport> reports(*participant);
  transport::Publisher<proto::Metrics> metrics_pub(*participant);
  Inbox inbox;
  transport::Subscriber<proto::ActorWeights> weights(
      *participant,
      [&inbox](proto::ActorWeights&& w, const transport::SampleMeta&) { inbox.Put(std::move(w)); });
  transport::PolicyServer server(*participant, [&](const proto::PolicyRequest&) {
    proto::PolicyReply reply;
    std::lock_guard lock(best_mu);
    if (!best) {
      reply.set_found(false);
      reply.set_error("no policy evaluated yet");
      return reply;
    }
    reply.set_found(true);
    proto::ActorWeights* w = reply.mutable_policy();
    w->set_schema_version(wire::kSchemaVersion);
    w->set_version(std::max<std::uint64_t>(best->policy_version(), 1));
    w->set_updates(best->updates());
    w->set_learner_id("learner");
    *w->mutable_actor() = best->actor();
    *reply.mutable_report() = best->report();
    *reply.mutable_environment() = best->environment();
    return reply;
  });

  auto publish_report = [&](proto::EvaluationReport r) {
    r.set_schema_version(wire::kSchemaVersion);
    r.set_evaluator_id("evaluator");
    r.set_time_ns(NowNs());
    r.set_suite_seed(t.eval.heldout_seed);
    reports.Publish(r);
  };

  if (config_.evaluator.baseline) {
    const auto start = Clock::now();
    const eval::EvalReport b = eval::Evaluate(
        t.env, t.eval,
        eval::IkBaselineController(arm::PccModel(t.env.arm), t.env.max_increment_mm));
    proto::EvaluationReport r = wire::ToProto(b);
    r.set_baseline(true);
    publish_report(r);
    spdlog::info(
        "evaluator: IK baseline score {:.2f}, success {:.2f}, steady-state {:.3f} mm, "
        "tracking {:.3f} mm ({:.1f} s)",
        b.score, b.position_success_rate, b.steady_state_mean_mm, b.tracking_mean_mm,
        std::chrono::duration<double>(Clock::now() - start).count());
  }
  // Re-announce a kept best so watchers and `softarm train` see it after a restart.
  {
    std::lock_guard lock(best_mu);
    if (best) {
      proto::EvaluationReport r = best->report();
      r.set_is_best(true);
      publish_report(r);
    }
  }

  MetricsBuilder mb("evaluator", "evaluator");
  std::uint64_t evaluated = 0, bad_weights = 0, considered = 0;
  double last_eval_s = 0;
  auto next_metrics = Clock::now();
  while (!StopRequested()) {
    std::optional<proto::ActorWeights> w = inbox.Wait(std::chrono::milliseconds(200));
    if (w && (++considered % static_cast<std::uint64_t>(config_.evaluator.every_kth) == 0)) {
      nn::Mlp actor = wire::MlpFromValidatedProto(w->actor());  // the subscriber validated it
      if (actor.input_size() != env::kObsDim || actor.output_size() != env::kActionDim) {
        ++bad_weights;
        spdlog::warn("evaluator: ignoring weights v{}: not a 9 -> 6 actor", w->version());
      } else {
        const auto start = Clock::now();
        const eval::EvalReport e = eval::Evaluate(t.env, t.eval, agent::PolicyController(actor));
        last_eval_s = std::chrono::duration<double>(Clock::now() - start).count();
        ++evaluated;
        proto::EvaluationReport r = wire::ToProto(e);
        r.set_policy_version(w->version());
        r.set_updates(w->updates());
        r.set_env_steps(w->inserted_transitions());
        bool is_best = false;
        {
          std::lock_guard lock(best_mu);
          is_best = !best || eval::Outranks(r, best->report());
        }
        if (is_best) {
          r.set_is_best(true);
          proto::PolicyFile file;
          file.set_format_version(wire::kPolicyFileFormatVersion);
          *file.mutable_actor() = w->actor();
          file.set_policy_version(w->version());
          file.set_updates(w->updates());
          *file.mutable_environment() = wire::ToProto(t.env);
          *file.mutable_report() = r;
          file.set_run_id(config_.run_id);
          file.set_saved_time_ns(NowNs());
          std::string save_error;
          if (wire::SavePolicyFile(best_path.string(), file, &save_error)) {
            std::lock_guard lock(best_mu);
            best = std::move(file);
          } else {
            spdlog::error("evaluator: cannot persist the best policy: {}", save_error);
          }
        }
        publish_report(r);
        spdlog::info(
            "evaluator: v{} score {:.2f} success {:.2f} steady-state {:.2f} mm tracking "
            "{:.2f}/{:.2f} mm{}",
            w->version(), e.score, e.position_success_rate, e.steady_state_mean_mm,
            e.tracking_mean_mm, e.tracking_max_mm, is_best ? " (best)" : "");
      }
    }
    const auto now = Clock::now();
    if (now >= next_metrics) {
      double best_score = 0;
      std::uint64_t best_version = 0;
      {
        std::lock_guard lock(best_mu);
        if (best) {
          best_score = best->report().score();
          best_version = best->policy_version();
        }
      }
      mb.Counter("evaluated", "policies", evaluated)
          .Counter("weights_received", "messages", inbox.received())
          .Counter("bad_weights", "messages", bad_weights)
          .Gauge("best_score", "score", best_score)
          .Gauge("best_version", "version", static_cast<double>(best_version))
          .Gauge("last_eval_s", "s", last_eval_s)
          .Gauge("uptime_s", "s", std::chrono::duration<double>(now - started).count())
          .Gauge("healthy", "bool", 1.0);
      metrics_pub.Publish(mb.Take());
      next_metrics = After(now, config_.metrics_period_s);
    }
  }
  reports.WaitForAcknowledgments(std::chrono::milliseconds(1000));
  spdlog::info("evaluator: stopped after {} evaluations", evaluated);
  return 0;
}

}  // namespace softarm::services
