#include "services/learner/learner_app.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <thread>

#include "libs/agent/rate_limiter.h"
#include "libs/nn/gemm.h"
#include "libs/rl/learner.h"
#include "libs/transport/pubsub.h"
#include "libs/wire/limits.h"
#include "libs/wire/transitions_codec.h"
#include "libs/wire/verdict.h"
#include "services/common/service_runtime.h"

namespace softarm::services {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// Publishes the newest weights handed to it, on its own thread.
class WeightsBroadcaster {
 public:
  explicit WeightsBroadcaster(transport::Participant& participant)
      : publisher_(participant), thread_([this] { Loop(); }) {}
  ~WeightsBroadcaster() {
    {
      std::lock_guard lock(mu_);
      stop_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
  void Offer(proto::ActorWeights w) {
    {
      std::lock_guard lock(mu_);
      next_ = std::move(w);
    }
    cv_.notify_all();
  }
  std::uint64_t published() const { return published_.load(); }
  // Waits until everything offered so far is published and acknowledged (shutdown).
  void Drain(std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    while (Clock::now() < deadline) {
      {
        std::lock_guard lock(mu_);
        if (!next_ && !busy_) break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    publisher_.WaitForAcknowledgments(timeout);
  }

 private:
  void Loop() {
    std::unique_lock lock(mu_);
    while (true) {
      cv_.wait(lock, [this] { return stop_ || next_.has_value(); });
      if (!next_) return;
      proto::ActorWeights w = std::move(*next_);
      next_.reset();
      busy_ = true;
      lock.unlock();
      if (publisher_.Publish(w)) published_.fetch_add(1);
      lock.lock();
      busy_ = false;
      if (stop_ && !next_) return;
    }
  }

  transport::Publisher<proto::ActorWeights> publisher_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::optional<proto::ActorWeights> next_;
  bool busy_ = false;
  bool stop_ = false;
  std::atomic<std::uint64_t> published_{0};
  std::thread thread_;
};

std::vector<fs::path> CheckpointsNewestFirst(const fs::path& dir) {
  std::vector<fs::path> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.starts_with("learner-") && name.ends_with(".ckpt")) out.push_back(e.path());
  }
  // Zero-padded update counts: lexical order is numeric order.
  std::sort(out.rbegin(), out.rend());
  return out;
}

// Longest a worker waits for an ack while the learner is taking its data.
constexpr auto kAckRefresh = std::chrono::milliseconds(250);

}  // namespace

int LearnerApp::Run() {
  const agent::TrainerSettings& t = config_.trainer;
  const LearnerServiceSettings& ls = config_.learner_service;
  nn::SetBlasThreads(1);
  const fs::path ckpt_dir = fs::path(config_.RunDir()) / "checkpoints";
  fs::create_directories(ckpt_dir);

  rl::Learner learner(t.learner);
  spdlog::info("learner: replay capacity {} ({:.3f} GiB)", learner.replay().capacity(),
               rl::ReplayBytesNeeded(learner.replay().settings()) / double(1ull << 30));
  for (const fs::path& path : CheckpointsNewestFirst(ckpt_dir)) {
    std::string error;
    if (learner.LoadCheckpoint(path.string(), &error)) {
      spdlog::info("learner: resumed from {} ({} updates, replay {})", path.string(),
                   learner.stats().updates, learner.replay().size());
      break;
    }
    spdlog::warn("learner: skipping checkpoint {}: {}", path.string(), error);
  }
  agent::RateLimiter limiter(t.rate_limiter);
  // The limiter's counters follow from the restored state (samples = updates x batch).
  limiter.Restore(learner.replay().total_added(), learner.stats().updates * t.learner.batch_size);

  auto participant = transport::CreateParticipant(TransportFor(config_));
  transport::Subscriber<proto::TransitionBatch> transitions(*participant);
  transport::Publisher<proto::Metrics> metrics_pub(*participant);
  WeightsBroadcaster broadcaster(*participant);

  // Highest batch seq taken per worker, sent back with the weights (credit window).
  std::map<std::string, std::uint64_t> taken_seq;
  bool taken_since_offer = false;
  auto last_offer = Clock::now();
  auto offer = [&] {
    proto::ActorWeights w;
    w.set_schema_version(wire::kSchemaVersion);
    w.set_version(static_cast<std::uint64_t>(learner.stats().updates) + 1);
    w.set_learner_id("learner");
    w.set_updates(static_cast<std::uint64_t>(learner.stats().updates));
    *w.mutable_actor() = learner.ActorProto();
    w.set_publish_time_ns(NowNs());
    w.set_inserted_transitions(static_cast<std::uint64_t>(learner.replay().total_added()));
    for (const auto& [worker, seq] : taken_seq) {
      proto::WorkerAck* a = w.add_acks();
      a->set_worker_id(worker);
      a->set_seq(seq);
    }
    broadcaster.Offer(std::move(w));
    taken_since_offer = false;
    last_offer = Clock::now();
  };
  offer();  // workers waiting for weights can start at once

  std::int64_t last_ckpt_updates = learner.stats().updates;
  auto last_ckpt_time = Clock::now();
  auto checkpoint = [&] {
    char name[64];
    std::snprintf(name, sizeof(name), "learner-%012lld.ckpt",
                  static_cast<long long>(learner.stats().updates));
    std::string error;
    const auto start = Clock::now();
    if (!learner.SaveCheckpoint((ckpt_dir / name).string(), &error)) {
      spdlog::error("learner: checkpoint failed: {}", error);
      return;
    }
    spdlog::info("learner: checkpoint {} ({:.2f} s)", name,
                 std::chrono::duration<double>(Clock::now() - start).count());
    const auto all = CheckpointsNewestFirst(ckpt_dir);
    for (size_t i = static_cast<size_t>(ls.checkpoints_kept); i < all.size(); ++i) {
      std::error_code ec;
      fs::remove(all[i], ec);
    }
    last_ckpt_updates = learner.stats().updates;
    last_ckpt_time = Clock::now();
  };

  std::deque<proto::TransitionBatch> pending;
  rl::Batch batch = learner.MakeBatch();
  std::map<std::string, Clock::time_point> workers_seen;
  // Bad batches are refused (and counted per reason) by the transitions subscriber; the
  // counter stays for the metrics layout.
  const std::uint64_t bad_batches = 0;
  double lag_sum = 0;
  std::uint64_t lag_count = 0;
  std::int64_t updates_since_publish = 0;
  MetricsBuilder mb("learner", "learner");
  auto window_start = Clock::now();
  std::int64_t window_updates = 0, window_inserts = 0;
  auto next_metrics = Clock::now();
  const std::int64_t batch_size = t.learner.batch_size;

  while (!StopRequested()) {
    if (ls.max_updates > 0 && learner.stats().updates >= ls.max_updates) break;
    bool worked = false;
    // Take from DDS only while the queue is short: otherwise let DDS push back.
    if (pending.size() < 4) {
      for (proto::TransitionBatch& b : transitions.Take(8)) pending.push_back(std::move(b));
    }
    // A batch goes in when its first transition may: requiring room for the whole batch
    // would deadlock whenever batch x samples_per_insert exceeds the error buffer.
    while (!pending.empty() && limiter.CanInsert(1)) {
      proto::TransitionBatch& b = pending.front();
      const std::int64_t before = learner.replay().total_added();
      // The transitions subscriber validated the batch (libs/wire/transitions.h).
      wire::InsertBatch(b, &learner.replay());
      const std::int64_t n = learner.replay().total_added() - before;
      limiter.Inserted(n);
      window_inserts += n;
      const double current = static_cast<double>(learner.stats().updates) + 1;
      lag_sum += std::max(0.0, current - static_cast<double>(b.policy_version()));
      ++lag_count;
      workers_seen[b.worker_id()] = Clock::now();
      // Dropped batches are acknowledged too: the worker must not wait for them.
      if (!b.worker_id().empty()) taken_seq[b.worker_id()] = b.seq();
      taken_since_offer = true;
      pending.pop_front();
      worked = true;
    }
    // A bounded burst of updates keeps the loop responsive to data and signals.
    for (int i = 0; i < 32 && limiter.CanSample(batch_size); ++i) {
      learner.Step(&batch);
      limiter.Sampled(batch_size);
      ++window_updates;
      worked = true;
      if (++updates_since_publish >= ls.publish_every_updates) {
        offer();
        updates_since_publish = 0;
      }
      if (ls.max_updates > 0 && learner.stats().updates >= ls.max_updates) break;
    }
    // Acks must flow even when updates wait for data (the workers may be waiting for
    // credit): re-send the current weights with fresh acks.
    if (taken_since_offer && Clock::now() - last_offer >= kAckRefresh) offer();
    if (learner.stats().updates - last_ckpt_updates >= ls.checkpoint_every_updates ||
        (learner.stats().updates > last_ckpt_updates &&
         Clock::now() - last_ckpt_time >= std::chrono::duration<double>(ls.checkpoint_every_s))) {
      checkpoint();
    }
    const auto now = Clock::now();
    if (now >= next_metrics) {
      const double dt = std::chrono::duration<double>(now - window_start).count();
      int live = 0;
      for (const auto& [worker, seen] : workers_seen) live += now - seen < std::chrono::seconds(10);
      const rl::UpdateStats& us = learner.stats();
      const transport::RejectStats rejects = transitions.Stats();
      mb.Counter("updates", "updates", static_cast<std::uint64_t>(us.updates))
          .Counter("skipped_updates", "updates", static_cast<std::uint64_t>(us.skipped_updates))
          .Counter("inserted", "transitions",
                   static_cast<std::uint64_t>(learner.replay().total_added()))
          .Counter("weights_published", "messages", broadcaster.published())
          .Counter("bad_batches", "batches", bad_batches)
          .Gauge("updates_per_s", "updates/s", dt > 0 ? window_updates / dt : 0)
          .Gauge("inserts_per_s", "transitions/s", dt > 0 ? window_inserts / dt : 0)
          .Gauge("replay_size", "transitions", static_cast<double>(learner.replay().size()))
          .Gauge("samples_per_insert", "ratio", limiter.achieved_ratio())
          .Gauge("samples_per_insert_target", "ratio", t.rate_limiter.samples_per_insert)
          .Gauge("critic_loss", "loss", us.critic_loss)
          .Gauge("actor_loss", "loss", us.actor_loss)
          .Gauge("mean_q", "return", us.mean_q)
          .Gauge("policy_lag", "versions", lag_count ? lag_sum / lag_count : 0)
          .Gauge("live_workers", "workers", live)
          .Gauge("pending_batches", "batches", static_cast<double>(pending.size()))
          .Gauge("healthy", "bool", 1.0);
      mb.Counter("transitions_gaps", "batches", rejects.gaps)
          .Counter("transitions_missing", "batches", rejects.missing);
      for (std::size_t r = 0; r < wire::kRejectReasonCount; ++r) {
        const auto reason = static_cast<wire::RejectReason>(r);
        mb.Counter("rejected_" + std::string(wire::RejectReasonName(reason)), "samples",
                   rejects.rejected_for(reason));
      }
      metrics_pub.Publish(mb.Take());
      window_start = now;
      window_updates = window_inserts = 0;
      lag_sum = 0;
      lag_count = 0;
      next_metrics = After(now, config_.metrics_period_s);
    }
    if (!worked) {
      // Nothing to insert and nothing to sample: wait for data (or a signal) briefly.
      if (pending.empty()) {
        if (auto b = transitions.WaitFor(std::chrono::milliseconds(5)))
          pending.push_back(std::move(*b));
      } else {
        WaitForStop(std::chrono::milliseconds(1));
      }
    }
  }
  offer();
  checkpoint();
  broadcaster.Drain(std::chrono::milliseconds(2000));
  spdlog::info("learner: stopped at {} updates", learner.stats().updates);
  return 0;
}

}  // namespace softarm::services
