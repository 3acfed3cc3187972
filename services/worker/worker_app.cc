#include "services/worker/worker_app.h"

#include <spdlog/spdlog.h>

#include <algorithm>

#include "libs/nn/network_codec.h"
#include "services/common/metric_names.h"
#include "services/common/process_identity.h"

namespace softarm::services {
WorkerApp::WorkerApp(const RunConfig& config, transport::Participant& participant)
    : config_(config),
      id_(config_.worker.id),
      identity_(MakeProcessIdentity(metric::kRoleWorker, id_)),
      follower_(config_.FollowerSlack()),
      participant_(participant),
      transitions_(std::make_unique<transport::Publisher<proto::TransitionBatch>>(participant)),
      metrics_pub_(participant),
      credit_(config_.worker.max_transitions_in_flight,
              std::chrono::milliseconds(static_cast<int>(config_.worker.credit_timeout_s * 1000))),
      actor_(config_.InitialActor(
          rl::DeriveSeed(config_.trainer.rollout.seed, 7919u * config_.worker.index + 1))),
      builder_(id_, env::ObservationSize(config_.trainer.env.observation), env::kActionDim),
      metrics_(id_, metric::kRoleWorker),
      weights_(participant, [this](proto::ActorWeights&& w, const transport::SampleMeta&) {
        OnWeights(std::move(w));
      }) {
  metrics_.SetSender(identity_);
  // With (worker id, seq) it names each batch, so the learner takes it once.
  builder_.SetWorkerIncarnation(identity_.incarnation());
}

int WorkerApp::Run() {
  if (config_.worker.wait_for_weights && !WaitForFirstWeights()) return 0;
  StartActing();
  while (!stop_.stop_requested() && !ReachedMaxEnvSteps()) {
    ApplyNewestWeights();
    StepEnvs();
    if (builder_.size() >= config_.worker.batch_transitions) FlushBatch();
    MaybePublishMetrics();
  }
  FlushBatch();
  transitions_->WaitForAcknowledgments(std::chrono::milliseconds(2000));
  // tests/net compares the batch count with the learner's batches_taken.<id>.
  spdlog::info("{}: stopped after {} env steps, {} transitions published in {} batches", id_,
               rollout_->env_steps(), published_, published_seq_);
  return 0;
}

void WorkerApp::OnWeights(proto::ActorWeights&& w) {
  const IncarnationFollower::Decision d = follower_.Consider(w);
  if (!d.log.empty()) {
    if (d.accept) {
      spdlog::info("{}: {}", id_, d.log);
    } else {
      spdlog::error("{}: {}", id_, d.log);
    }
  }
  if (!d.accept) return;  // neither its weights nor its acks
  // A successor will never ack what its predecessor held: write that credit off now
  // rather than after worker.credit_timeout_s.
  if (d.switched) {
    credit_.Release();
    ++credit_write_offs_;
    writer_stale_ = true;
  }
  for (const proto::WorkerAck& a : w.acks()) {
    if (a.worker_id() == id_) credit_.Ack(a.seq());
  }
  if (d.switched) {
    mailbox_.Replace(std::move(w));
    switch_pending_ = true;
  } else {
    mailbox_.Put(std::move(w));
  }
}

bool WorkerApp::WaitForFirstWeights() {
  spdlog::info("{}: waiting for the learner's weights", id_);
  while (!stop_.stop_requested()) {
    if (auto w = mailbox_.TakeNewerThan(0)) {
      nn::Mlp next;
      if (LoadWeights(*w, &next)) {
        actor_ = std::move(next);
        version_ = w->version();
        if (version_ > 0) return true;
      }
    }
    stop_.WaitFor(std::chrono::milliseconds(20));
  }
  return false;
}

void WorkerApp::StartActing() {
  const agent::TrainerSettings& t = config_.trainer;
  agent::RolloutSettings rs = t.rollout;
  rs.seed = rl::DeriveSeed(t.rollout.seed, 7919u * config_.worker.index + 2);
  rollout_.emplace(t.env, actor_, rs);
  if (version_ > 0) rollout_->SetPolicy(actor_, version_);
  spdlog::info("{}: acting with {} envs, policy v{}", id_, rs.num_envs, version_);
  next_metrics_ = window_start_ = Clock::now();
}

void WorkerApp::ApplyNewestWeights() {
  // After a switch of learner the versions start again from its checkpoint.
  auto w = switch_pending_.exchange(false) ? mailbox_.WaitTake(std::chrono::milliseconds(0))
                                           : mailbox_.TakeNewerThan(rollout_->policy_version());
  if (!w) return;
  nn::Mlp next;
  if (!LoadWeights(*w, &next)) return;
  rollout_->SetPolicy(next, w->version());
  spdlog::debug("{}: acting with policy v{}", id_, w->version());
}

bool WorkerApp::LoadWeights(const proto::ActorWeights& w, nn::Mlp* out) {
  *out = nn::MlpFromValidatedProto(w.actor());  // the subscriber validated it
  if (!out->SameArchitecture(actor_)) {
    ++bad_weights_;
    spdlog::warn("{}: ignoring weights v{}: architecture differs from the configured actor", id_,
                 w.version());
    return false;
  }
  return true;
}

void WorkerApp::StepEnvs() {
  const std::int64_t before = rollout_->env_steps();
  rollout_->Step(&builder_);
  window_steps_ += rollout_->env_steps() - before;
}

void WorkerApp::FlushBatch() {
  if (builder_.size() == 0) return;
  const int max = config_.worker.batch_transitions;
  const proto::TransitionBatch& all = builder_.Finish(seq_ + 1, rollout_->policy_version());
  if (builder_.size() <= max) {
    ++seq_;
    SendBatch(all);
  } else {
    // A burst: batches of at most worker.batch_transitions, each under credit.
    ++split_bursts_;
    spdlog::debug("{}: splitting {} transitions into batches of {}", id_, builder_.size(), max);
    for (int begin = 0; begin < builder_.size() && !stop_.stop_requested(); begin += max) {
      proto::TransitionBatch part =
          rl::SliceBatch(all, begin, std::min(max, builder_.size() - begin));
      part.set_seq(++seq_);
      if (!SendBatch(part)) break;
    }
  }
  builder_.Clear();
}

bool WorkerApp::SendBatch(const proto::TransitionBatch& msg) {
  if (writer_stale_.exchange(false)) RenewWriter();
  WatchLearnersReader();
  WaitForCredit(msg.seq(), msg.count());
  // Stopped while the learner pushed back: the batch was not sent and is not counted.
  if (!PublishBatch(msg)) return false;
  credit_.Sent(msg.seq(), msg.count());
  published_ += msg.count();
  published_seq_ = msg.seq();
  return true;
}

void WorkerApp::WaitForCredit(std::uint64_t seq, std::int64_t transitions) {
  // Not stepping while too much of ours is still unread by the learner.
  if (credit_.MayPublish(seq, transitions, Clock::now())) return;
  ++credit_waits_;
  spdlog::debug("{}: batch {} waits for credit ({} transitions in {} batches in flight)", id_, seq,
                credit_.InFlight(), credit_.InFlightBatches());
  const std::uint64_t timeouts = credit_.timeouts();
  Clock::time_point waiting_since = Clock::now();
  while (!credit_.MayPublish(seq, transitions, Clock::now()) && !stop_.stop_requested()) {
    // Metrics are published inside the wait: count the time up to each snapshot in its
    // own window.
    const Clock::time_point now = Clock::now();
    window_waiting_ += now - waiting_since;
    waiting_since = now;
    // The next step acts with the newest weights, however long this wait (a burst's
    // batches under credit, a healed partition's catch-up).
    ApplyNewestWeights();
    WatchLearnersReader();
    MaybePublishMetrics();
    stop_.WaitFor(std::chrono::milliseconds(1));
  }
  window_waiting_ += Clock::now() - waiting_since;
  if (credit_.timeouts() != timeouts) {
    spdlog::info("{}: batch {} published without credit after {} s with no ack from the learner",
                 id_, seq, config_.worker.credit_timeout_s);
  }
}

void WorkerApp::RenewWriter() {
  const auto start = Clock::now();
  // The old writer goes on another thread: deleting a Cyclone writer with unacknowledged
  // samples lingers (1 s) before it returns.
  if (retiring_.valid()) retiring_.wait();
  retiring_ =
      std::async(std::launch::async, [old = std::move(transitions_)]() mutable { old.reset(); });
  transitions_ = std::make_unique<transport::Publisher<proto::TransitionBatch>>(participant_);
  ++writers_renewed_;
  spdlog::info(
      "{}: following a successor learner: a new transitions writer ({:.2f} s), so that the "
      "dead learner's reader cannot hold it and the successor is not fed the old one's "
      "retained batches",
      id_, std::chrono::duration<double>(Clock::now() - start).count());
}

void WorkerApp::WatchLearnersReader() {
  const bool was_lost = credit_.readers_lost();
  // Before the write-off, which empties the window.
  const std::size_t in_flight = credit_.InFlightBatches();
  if (credit_.ObserveMatchedReaders(transitions_->MatchedReaders())) {
    ++credit_write_offs_;
    spdlog::info(
        "{}: the learner's transitions reader is matched again after {:.1f} s: writing off "
        "{} batches in flight",
        id_, std::chrono::duration<double>(Clock::now() - reader_lost_since_).count(), in_flight);
  } else if (!was_lost && credit_.readers_lost()) {
    reader_lost_since_ = Clock::now();
    spdlog::warn(
        "{}: no transitions reader matched (the learner is not up, gone or cut off): {} batches "
        "in flight",
        id_, in_flight);
  }
}

bool WorkerApp::PublishBatch(const proto::TransitionBatch& msg) {
  // Back-pressure from the learner: retry until it takes the batch or we stop.
  // A write blocked by a full reader is time spent waiting for the learner too (a fast
  // one is just the write).
  auto timed_publish = [&] {
    const Clock::time_point start = Clock::now();
    const bool sent = transitions_->Publish(msg);
    const Clock::duration took = Clock::now() - start;
    if (took > std::chrono::milliseconds(2)) window_waiting_ += took;
    return sent;
  };
  while (!timed_publish()) {
    ++publish_retries_;
    spdlog::debug("{}: batch {} publish timed out, retrying", id_, msg.seq());
    MaybePublishMetrics();
    if (stop_.stop_requested()) return false;
  }
  return true;
}

void WorkerApp::MaybePublishMetrics() {
  const auto now = Clock::now();
  if (now < next_metrics_) return;
  namespace m = metric;
  const agent::EpisodeStats s = rollout_->TakeStats();
  episodes_ += s.episodes;
  successes_ += s.successes;
  window_episodes_ += s.episodes;
  return_sum_ += s.return_sum;
  final_dist_sum_ += s.final_distance_sum;
  const double dt = std::chrono::duration<double>(now - window_start_).count();
  if (window_episodes_ > 0) {
    last_episodes_ = EpisodeWindow{
        s.success_rate(),
        return_sum_ / static_cast<double>(window_episodes_),
        final_dist_sum_ / static_cast<double>(window_episodes_), now};
  }
  metrics_.Counter(m::kEnvSteps, "steps", rollout_->env_steps())
      .Counter(m::kEpisodes, "episodes", episodes_)
      .Counter(m::kSuccesses, "episodes", successes_)
      .Counter(m::kTransitionsPublished, "transitions", published_)
      .Counter(m::kBatchesPublished, "batches", published_seq_)
      .Counter(m::kPublishRetries, "calls", publish_retries_)
      .Counter(m::kCreditWaits, "batches", credit_waits_)
      .Counter(m::kCreditTimeouts, "batches", credit_.timeouts())
      .Counter(m::kCreditWriteOffs, "events", credit_write_offs_.load())
      .Gauge(m::kBatchesInFlight, "batches", static_cast<double>(credit_.InFlightBatches()))
      .Gauge(m::kTransitionsInFlight, "transitions", static_cast<double>(credit_.InFlight()))
      .Counter(m::kSplitBursts, "steps", split_bursts_)
      .Counter(m::kWritersRenewed, "writers", writers_renewed_)
      .Counter(m::kBadWeights, "messages", bad_weights_)
      .Counter(m::kForeignWeights, "messages", follower_.refused())
      .Gauge(m::kEnvStepsPerS, "steps/s", dt > 0 ? window_steps_ / dt : 0)
      .Gauge(m::kWaitingFraction, "fraction",
             dt > 0 ? std::min(1.0, std::chrono::duration<double>(window_waiting_).count() / dt)
                    : 0)
      .Gauge(m::kPolicyVersion, "version", static_cast<double>(rollout_->policy_version()));
  if (last_episodes_) {
    metrics_.Gauge(m::kSuccessRate, "fraction", last_episodes_->success_rate)
        .Gauge(m::kMeanReturn, "reward", last_episodes_->mean_return)
        .Gauge(m::kMeanFinalDistanceMm, "mm", last_episodes_->mean_final_distance_mm)
        .Gauge(m::kEpisodeStatsAgeS, "s",
               std::chrono::duration<double>(now - last_episodes_->at).count());
  }
  metrics_.Gauge(m::kNoiseStd, "action", rollout_->noise().standard_deviation())
      .Gauge(m::kHealthy, "bool", 1.0);
  metrics_pub_.Publish(metrics_.Take());
  window_start_ = now;
  window_steps_ = 0;
  window_episodes_ = 0;
  window_waiting_ = {};
  return_sum_ = final_dist_sum_ = 0;
  next_metrics_ = After(now, config_.metrics_period_s);
}

bool WorkerApp::ReachedMaxEnvSteps() const {
  const std::int64_t max = config_.worker.max_env_steps;
  return max > 0 && rollout_->env_steps() >= max;
}

}  // namespace softarm::services
