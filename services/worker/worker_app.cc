#include "services/worker/worker_app.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <mutex>
#include <optional>

#include "libs/agent/credit_window.h"
#include "libs/agent/rollout.h"
#include "libs/transport/pubsub.h"
#include "libs/wire/network_codec.h"
#include "libs/wire/transitions_codec.h"
#include "services/common/service_runtime.h"

namespace softarm::services {
namespace {

using Clock = std::chrono::steady_clock;

// The newest weights received, handed from the subscriber's thread to the rollout loop.
class WeightsSlot {
 public:
  void Put(proto::ActorWeights&& w) {
    std::lock_guard lock(mu_);
    if (latest_ && latest_->version() >= w.version()) return;  // stale or duplicate
    latest_ = std::move(w);
  }
  std::optional<proto::ActorWeights> TakeNewerThan(std::uint64_t version) {
    std::lock_guard lock(mu_);
    if (!latest_ || latest_->version() <= version) return std::nullopt;
    std::optional<proto::ActorWeights> out = std::move(latest_);
    latest_.reset();
    return out;
  }

 private:
  std::mutex mu_;
  std::optional<proto::ActorWeights> latest_;
};

}  // namespace

int WorkerApp::Run() {
  const std::string& id = config_.worker.id;
  auto participant = transport::CreateParticipant(TransportFor(config_));
  transport::Publisher<proto::TransitionBatch> transitions(*participant);
  transport::Publisher<proto::Metrics> metrics_pub(*participant);
  WeightsSlot slot;
  agent::CreditWindow credit(
      config_.worker.max_batches_in_flight,
      std::chrono::milliseconds(static_cast<int>(config_.worker.credit_timeout_s * 1000)));
  transport::Subscriber<proto::ActorWeights> weights(
      *participant, [&slot, &credit, &id](proto::ActorWeights&& w, const transport::SampleMeta&) {
        for (const proto::WorkerAck& a : w.acks()) {
          if (a.worker_id() == id) credit.Ack(a.seq());
        }
        slot.Put(std::move(w));
      });

  const agent::TrainerSettings& t = config_.trainer;
  nn::Mlp actor = agent::MakeActor(env::kObsDim, env::kActionDim, t.learner.actor_hidden);
  {
    std::mt19937_64 rng(rl::DeriveSeed(t.rollout.seed, 7919u * config_.worker.index + 1));
    actor.Initialize(rng, t.learner.final_layer_init);
  }
  std::uint64_t version = 0;
  std::uint64_t bad_weights = 0;
  auto apply = [&](const proto::ActorWeights& w, agent::RolloutActor* rollout) {
    nn::Mlp next = wire::MlpFromValidatedProto(w.actor());  // the subscriber validated it
    if (!next.SameArchitecture(actor)) {
      ++bad_weights;
      spdlog::warn("{}: ignoring weights v{}: architecture differs from the configured actor", id,
                   w.version());
      return;
    }
    if (rollout) {
      rollout->SetPolicy(next, w.version());
    } else {
      actor = std::move(next);
    }
    version = w.version();
  };

  if (config_.worker.wait_for_weights) {
    spdlog::info("{}: waiting for the learner's weights", id);
    while (!StopRequested()) {
      if (auto w = slot.TakeNewerThan(0)) {
        apply(*w, nullptr);
        if (version > 0) break;
      }
      WaitForStop(std::chrono::milliseconds(20));
    }
    if (StopRequested()) return 0;
  }

  agent::RolloutSettings rs = t.rollout;
  rs.seed = rl::DeriveSeed(t.rollout.seed, 7919u * config_.worker.index + 2);
  agent::RolloutActor rollout(t.env, actor, rs);
  if (version > 0) rollout.SetPolicy(actor, version);
  spdlog::info("{}: acting with {} envs, policy v{}", id, rs.num_envs, version);

  wire::BatchBuilder builder(id, env::kObsDim, env::kActionDim);
  std::uint64_t seq = 0, published = 0, publish_retries = 0, episodes = 0, successes = 0;
  std::uint64_t credit_waits = 0, published_seq = 0;
  MetricsBuilder mb(id, "worker");
  auto next_metrics = Clock::now();
  auto window_start = Clock::now();
  std::int64_t window_steps = 0;
  double return_sum = 0, final_dist_sum = 0;
  std::int64_t window_episodes = 0;

  // Also called while a publish waits on back-pressure, so a blocked worker still
  // shows up as alive on the metrics topic.
  auto maybe_metrics = [&]() {
    const auto now = Clock::now();
    if (now >= next_metrics) {
      const agent::EpisodeStats s = rollout.TakeStats();
      episodes += s.episodes;
      successes += s.successes;
      window_episodes += s.episodes;
      return_sum += s.return_sum;
      final_dist_sum += s.final_distance_sum;
      const double dt = std::chrono::duration<double>(now - window_start).count();
      mb.Counter("env_steps", "steps", rollout.env_steps())
          .Counter("episodes", "episodes", episodes)
          .Counter("successes", "episodes", successes)
          .Counter("transitions_published", "transitions", published)
          .Counter("publish_retries", "calls", publish_retries)
          .Counter("credit_waits", "batches", credit_waits)
          .Counter("credit_timeouts", "batches", credit.timeouts())
          .Gauge("batches_in_flight", "batches",
                 static_cast<double>(credit.InFlight(published_seq + 1)))
          .Counter("bad_weights", "messages", bad_weights)
          .Gauge("env_steps_per_s", "steps/s", dt > 0 ? window_steps / dt : 0)
          .Gauge("policy_version", "version", static_cast<double>(rollout.policy_version()))
          .Gauge("success_rate", "fraction", s.success_rate())
          .Gauge("mean_return", "reward", window_episodes ? return_sum / window_episodes : 0)
          .Gauge("mean_final_distance_mm", "mm",
                 window_episodes ? final_dist_sum / window_episodes : 0)
          .Gauge("noise_std", "action", rollout.noise().standard_deviation())
          .Gauge("healthy", "bool", 1.0);
      metrics_pub.Publish(mb.Take());
      window_start = now;
      window_steps = 0;
      window_episodes = 0;
      return_sum = final_dist_sum = 0;
      next_metrics = After(now, config_.metrics_period_s);
    }
  };

  auto flush = [&]() {
    if (builder.size() == 0) return;
    const proto::TransitionBatch& msg = builder.Finish(++seq, rollout.policy_version());
    // Credit: wait (not stepping) while too much of ours is still unread by the learner.
    if (!credit.MayPublish(seq, Clock::now())) {
      ++credit_waits;
      while (!credit.MayPublish(seq, Clock::now()) && !StopRequested()) {
        maybe_metrics();
        WaitForStop(std::chrono::milliseconds(1));
      }
    }
    // Back-pressure from the learner: retry until it takes the batch or we stop.
    while (!transitions.Publish(msg)) {
      ++publish_retries;
      maybe_metrics();
      if (StopRequested()) break;
    }
    published += builder.size();
    published_seq = seq;
    builder.Clear();
  };

  while (!StopRequested()) {
    if (config_.worker.max_env_steps > 0 && rollout.env_steps() >= config_.worker.max_env_steps) {
      break;
    }
    if (auto w = slot.TakeNewerThan(rollout.policy_version())) apply(*w, &rollout);
    const std::int64_t before = rollout.env_steps();
    rollout.Step(&builder);
    window_steps += rollout.env_steps() - before;
    if (builder.size() >= config_.worker.batch_transitions) flush();
    maybe_metrics();
  }
  flush();
  transitions.WaitForAcknowledgments(std::chrono::milliseconds(2000));
  spdlog::info("{}: stopped after {} env steps, {} transitions published", id, rollout.env_steps(),
               published);
  return 0;
}

}  // namespace softarm::services
