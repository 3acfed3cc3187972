#include "services/learner/learner_app.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>
#include <thread>

#include "libs/nn/gemm.h"
#include "libs/nn/packed_gemm.h"
#include "libs/rl/gemm_plan_file.h"
#include "libs/rl/transitions_codec.h"
#include "libs/wire/limits.h"
#include "libs/wire/verdict.h"
#include "services/common/metric_names.h"
#include "services/common/process_identity.h"

namespace softarm::services {
namespace {

namespace fs = std::filesystem;

// Longest a worker waits for an ack while the learner is taking its data.
constexpr auto kAckRefresh = std::chrono::milliseconds(250);
// Take from the transport only while fewer batches than this wait: otherwise let the
// transport push back.
constexpr std::size_t kMaxPending = 4;
constexpr std::size_t kTakeAtOnce = 8;
// Updates per loop turn: keeps the loop responsive to data and Stop().
constexpr int kUpdateBurst = 32;
// Tries at the final checkpoint before the learner gives up and exits 1.
constexpr int kFinalCheckpointAttempts = 3;

// The transitions subscriber accepts any width within wire::Limits; replay refuses
// (throws on) all but its own, so a batch of a misconfigured worker is turned away here.
bool FitsReplay(const proto::TransitionBatch& b, const rl::ReplaySettings& replay,
                std::string* error) {
  if (b.obs_dim() == static_cast<std::uint32_t>(replay.obs_dim) &&
      b.action_dim() == static_cast<std::uint32_t>(replay.action_dim)) {
    return true;
  }
  *error = "obs/action width " + std::to_string(b.obs_dim()) + "/" +
           std::to_string(b.action_dim()) + ", replay holds " + std::to_string(replay.obs_dim) +
           "/" + std::to_string(replay.action_dim);
  return false;
}

RunLock TakeRunLock(const RunConfig& config, const proto::ProcessIdentity& me) {
  std::string error;
  std::optional<RunLock> lock = RunLock::Acquire(config.RunDir(), "learner", me, &error);
  if (!lock) throw RunHeldError("learner: " + error);
  return std::move(*lock);
}

}  // namespace

LearnerApp::LearnerApp(const RunConfig& config, transport::Participant& participant)
    : config_(config),
      participant_(participant),
      identity_(MakeProcessIdentity(metric::kRoleLearner, "learner")),
      lock_(TakeRunLock(config_, identity_)),
      checkpoints_(fs::path(config_.RunDir()) / "checkpoints",
                   config_.learner_service.checkpoints_kept),
      learner_(config_.trainer.learner),
      limiter_(config_.trainer.rate_limiter),
      batch_(learner_.MakeBatch()),
      metrics_("learner", metric::kRoleLearner) {
  nn::SetBlasThreads(1);
  nn::SetGemmKernel(rl::LearnerGemmKernel(config_.trainer.learner));
  SetUpGemmPlan();
  metrics_.SetSender(identity_);
  spdlog::info("learner: {} holds {}{}", Describe(identity_), lock_.path(),
               lock_.previous_incarnation().empty()
                   ? std::string()
                   : ", after incarnation " + lock_.previous_incarnation().substr(0, 8));
  const bool bf16 = rl::LearnerPrecision(config_.trainer.learner) == nn::Precision::kBf16;
  spdlog::info("learner: GEMM kernel {} ({} thread(s), learner.precision {}: {})",
               bf16 ? nn::PackedKernelName(nn::Precision::kBf16) : nn::GemmKernelName(),
               config_.trainer.learner.threads, config_.trainer.learner.precision,
               bf16 ? "bf16" : "fp32");
  spdlog::info("learner: replay capacity {} ({:.3f} GiB)", learner_.replay().capacity(),
               rl::ReplayBytesNeeded(learner_.replay().settings()) / double(1ull << 30));
}

int LearnerApp::Run() {
  try {
    owners_.emplace(participant_,
                    [this](proto::Metrics&& m, const transport::SampleMeta&) { OnMetrics(m); });
  } catch (const transport::TransportError& e) {
    // DDS Security permissions of an older `softarm security init` grant no metrics
    // reader: run, but without the check across hosts.
    spdlog::warn("learner: cannot listen for other learners of the run ({}): {}", config_.run_id,
                 e.what());
  }
  // A fresh learner (no predecessor) may be a second one of a run that lives elsewhere.
  const double probe =
      lock_.previous_incarnation().empty() ? config_.learner_service.ownership_probe_s : 0.0;
  if (auto holder = Holder(std::chrono::duration<double>(probe))) return StepDown(*holder);
  Resume();
  transitions_.emplace(participant_);
  metrics_pub_.emplace(participant_);
  broadcaster_.emplace(participant_);
  PublishWeights();  // workers waiting for weights can start at once
  window_start_ = next_metrics_ = Clock::now();

  while (!stop_.stop_requested() && !ReachedMaxUpdates()) {
    if (auto holder = Holder(std::chrono::seconds(0))) return StepDown(*holder);
    TakeBatches();
    const bool inserted = InsertPending();
    const bool updated = Update();
    // Acks must flow even when updates wait for data (the workers may be waiting for
    // credit): re-send the current weights with fresh acks.
    if (AcksDue()) PublishWeights();
    if (CheckpointDue()) {
      // Announced before it is written: a successor resuming from this checkpoint never
      // claims more updates than the followers have heard of (incarnation.h).
      PublishWeights();
      WriteCheckpoint();
    }
    MaybePublishMetrics();
    if (!inserted && !updated) WaitForWork();
  }
  PublishWeights();
  // The final checkpoint is what a restart resumes from: a few tries, a second apart.
  bool saved = false;
  for (int attempt = 0; attempt < kFinalCheckpointAttempts && !saved; ++attempt) {
    if (attempt > 0) std::this_thread::sleep_for(std::chrono::seconds(1));
    saved = WriteCheckpoint();
  }
  next_metrics_ = Clock::now();
  MaybePublishMetrics();  // the final counts, checkpoint failures included
  broadcaster_->Drain(std::chrono::milliseconds(2000));
  std::string taken;
  for (const auto& [worker, count] : taken_count_) {
    taken += " " + worker + "=" + std::to_string(count);
  }
  spdlog::info("learner: stopped at {} updates; batches taken:{}", learner_.stats().updates,
               taken.empty() ? " none" : taken);
  if (!saved) {
    spdlog::error(
        "learner: the final checkpoint could not be written ({} failed writes); "
        "a restart resumes from {}",
        checkpoint_failures_,
        last_saved_.empty() ? "nothing (no checkpoint was ever written)" : last_saved_);
    return 1;
  }
  return 0;
}

void LearnerApp::Resume() {
  fs::create_directories(checkpoints_.dir());
  for (const fs::path& path : checkpoints_.NewestFirst()) {
    const util::Status loaded = learner_.LoadCheckpoint(path.string());
    if (loaded.ok()) {
      spdlog::info("learner: resumed from {} ({} updates, replay {})", path.string(),
                   learner_.stats().updates, learner_.replay().size());
      break;
    }
    spdlog::warn("learner: skipping checkpoint {}: {}", path.string(), loaded.error().message());
  }
  // The limiter's counters follow from the restored state (samples = updates x batch).
  limiter_.Restore(learner_.replay().total_added(),
                   learner_.stats().updates * config_.trainer.learner.batch_size);
  last_ckpt_updates_ = learner_.stats().updates;
  resumed_updates_ = learner_.stats().updates;
  last_ckpt_time_ = Clock::now();
}

namespace {

// Learners are ordered by their epoch: start time, then incarnation.
bool StartedBefore(const proto::ProcessIdentity& a, const proto::ProcessIdentity& b) {
  if (a.start_time_ns() != b.start_time_ns()) return a.start_time_ns() < b.start_time_ns();
  return a.incarnation() < b.incarnation();
}

}  // namespace

void LearnerApp::OnMetrics(const proto::Metrics& m) {
  if (m.role() != metric::kRoleLearner || !m.has_sender()) return;
  const proto::ProcessIdentity& other = m.sender();
  if (other.incarnation().empty() || other.incarnation() == identity_.incarnation() ||
      other.incarnation() == lock_.previous_incarnation()) {
    return;
  }
  std::lock_guard lock(owner_mu_);
  if (StartedBefore(other, identity_)) {
    if (!holder_) holder_ = other;
  } else if (later_learners_.insert(other.incarnation()).second) {
    spdlog::warn(
        "learner: another learner of run {} is up, {}, started after this one: it is to step "
        "down; the workers follow this one",
        config_.run_id, Describe(other));
  }
}

std::optional<proto::ProcessIdentity> LearnerApp::Holder(std::chrono::duration<double> wait) {
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(wait);
  while (true) {
    {
      std::lock_guard lock(owner_mu_);
      if (holder_) return holder_;
    }
    if (Clock::now() >= deadline || stop_.stop_requested()) return std::nullopt;
    stop_.WaitFor(std::chrono::milliseconds(20));
  }
}

int LearnerApp::StepDown(const proto::ProcessIdentity& holder) {
  spdlog::error(
      "learner: run {} is held by {}, a learner of this run id that started earlier (another "
      "host or run folder: the run lock cannot see it); this learner ({}) steps down without "
      "a checkpoint. Stop that one first, or give this one another run.id",
      config_.run_id, Describe(holder), Describe(identity_));
  return kExitNotOwner;
}

void LearnerApp::SetUpGemmPlan() {
  // A fixed kernel, or bf16 (every product of the update on the AVX512_BF16 kernel):
  // nothing to choose.
  if (rl::LearnerGemmKernel(config_.trainer.learner) != nn::GemmKernel::kAuto ||
      rl::LearnerPrecision(config_.trainer.learner) != nn::Precision::kFp32) {
    return;
  }
  nn::GemmTuning tuning;
  tuning.enabled = true;
  nn::SetGemmTuning(tuning);
  gemm_plan_path_ = (fs::path(config_.RunDir()) / "gemm_plan.pb").string();
  std::error_code ec;
  if (!fs::exists(gemm_plan_path_, ec)) {
    spdlog::info("learner: measuring the GEMM kernels of each shape (no {} yet)", gemm_plan_path_);
    return;
  }
  const util::Result<std::vector<nn::GemmPlanEntry>> plan = rl::ReadGemmPlan(gemm_plan_path_);
  if (!plan.ok()) {
    spdlog::warn("learner: measuring the GEMM kernels anew: {}", plan.error().message());
    return;
  }
  const int taken = nn::LoadGemmPlan(*plan);
  gemm_plan_saved_ = nn::GemmPlan().size();
  spdlog::info("learner: GEMM plan from {}: {} ({} of {} entries taken)", gemm_plan_path_,
               rl::DescribeGemmPlan(nn::GemmPlan()), taken, plan->size());
}

void LearnerApp::MaybeSaveGemmPlan() {
  if (gemm_plan_path_.empty() || learner_.stats().updates < next_plan_check_) return;
  // Every shape of an update shows in its first actor_delay updates; a doubling check
  // catches the rare later one (a changed batch) at no cost in a steady loop.
  next_plan_check_ = std::max<std::int64_t>(2 * learner_.stats().updates, 2);
  const std::vector<nn::GemmPlanEntry> plan = nn::GemmPlan();
  if (plan.size() == gemm_plan_saved_) return;
  if (const util::Status saved = rl::SaveGemmPlan(gemm_plan_path_, plan); !saved.ok()) {
    spdlog::warn("learner: GEMM plan not saved (a restart measures again): {}",
                 saved.error().message());
    return;
  }
  for (std::size_t i = gemm_plan_saved_; i < plan.size(); ++i) {
    spdlog::info("learner: GEMM {}", rl::DescribeGemmPlanEntry(plan[i]));
  }
  gemm_plan_saved_ = plan.size();
  spdlog::info("learner: GEMM kernels measured in {:.0f} ms: {}; saved to {}",
               1e3 * nn::GemmTuningSeconds(), rl::DescribeGemmPlan(plan), gemm_plan_path_);
}

void LearnerApp::TakeBatches() {
  if (pending_.size() >= kMaxPending) return;
  for (proto::TransitionBatch& b : transitions_->Take(kTakeAtOnce)) {
    pending_.push_back(std::move(b));
  }
}

bool LearnerApp::InsertPending() {
  bool worked = false;
  // A batch goes in when its first transition may: requiring room for the whole batch
  // would deadlock whenever batch x samples_per_insert exceeds the error buffer.
  while (!pending_.empty() && limiter_.CanInsert(1)) {
    proto::TransitionBatch& b = pending_.front();
    if (!ledger_.Take(b.worker_id(), b.worker_incarnation(), b.seq())) {
      LogCopy(b);
      pending_.pop_front();
      worked = true;
      continue;
    }
    std::string error;
    const std::int64_t before = learner_.replay().total_added();
    if (!FitsReplay(b, learner_.replay().settings(), &error)) {
      ++bad_batches_;
      spdlog::warn("learner: dropping batch {} of {}: {}", b.seq(), b.worker_id(), error);
    } else {
      // The transitions subscriber validated the batch (libs/wire/transitions.h).
      rl::InsertBatch(b, &learner_.replay());
      const std::int64_t n = learner_.replay().total_added() - before;
      limiter_.Inserted(n);
      window_inserts_ += n;
      const double current = static_cast<double>(learner_.stats().updates) + 1;
      lag_sum_ += std::max(0.0, current - static_cast<double>(b.policy_version()));
      ++lag_count_;
      workers_seen_[b.worker_id()] = Clock::now();
      spdlog::debug("learner: inserted batch {} of {} ({} transitions, policy v{})", b.seq(),
                    b.worker_id(), n, b.policy_version());
    }
    // Dropped batches are acknowledged too: the worker must not wait for them.
    if (!b.worker_id().empty()) {
      taken_seq_[b.worker_id()] = b.seq();
      ++taken_count_[b.worker_id()];
    }
    taken_since_offer_ = true;
    pending_.pop_front();
    worked = true;
  }
  return worked;
}

void LearnerApp::LogCopy(const proto::TransitionBatch& b) {
  // The first copies of a worker, then every 64th: a redelivered history is ~32 batches.
  const std::uint64_t n = ledger_.copies(b.worker_id());
  if (n > 4 && n % 64 != 0) return;
  std::string senders;
  for (const transport::SenderStats& s : transitions_->Stats().senders) {
    senders += " " + s.sender + "=" + std::to_string(s.accepted);
  }
  spdlog::info(
      "learner: dropping batch {} of {} (incarnation {}): taken before, a copy the transport "
      "delivered again ({} copies of it so far; transitions senders and samples accepted:{})",
      b.seq(), b.worker_id(), b.worker_incarnation().substr(0, 8), n, senders);
}

bool LearnerApp::Update() {
  const std::int64_t batch_size = config_.trainer.learner.batch_size;
  bool worked = false;
  for (int i = 0; i < kUpdateBurst && limiter_.CanSample(batch_size); ++i) {
    learner_.Step(&batch_);
    limiter_.Sampled(batch_size);
    ++window_updates_;
    worked = true;
    if (++updates_since_publish_ >= config_.learner_service.publish_every_updates) {
      PublishWeights();
      updates_since_publish_ = 0;
    }
    if (ReachedMaxUpdates()) break;
  }
  if (worked) MaybeSaveGemmPlan();
  return worked;
}

void LearnerApp::PublishWeights() {
  proto::ActorWeights w;
  w.set_schema_version(wire::kSchemaVersion);
  w.set_version(static_cast<std::uint64_t>(learner_.stats().updates) + 1);
  w.set_learner_id("learner");
  *w.mutable_sender() = identity_;
  w.set_previous_incarnation(lock_.previous_incarnation());
  w.set_resumed_updates(static_cast<std::uint64_t>(resumed_updates_));
  w.set_updates(static_cast<std::uint64_t>(learner_.stats().updates));
  *w.mutable_actor() = learner_.ActorProto();
  w.set_publish_time_ns(NowNs());
  w.set_inserted_transitions(static_cast<std::uint64_t>(learner_.replay().total_added()));
  for (const auto& [worker, seq] : taken_seq_) {
    proto::WorkerAck* a = w.add_acks();
    a->set_worker_id(worker);
    a->set_seq(seq);
  }
  broadcaster_->Offer(std::move(w));
  taken_since_offer_ = false;
  last_offer_ = Clock::now();
}

bool LearnerApp::AcksDue() const {
  return taken_since_offer_ && Clock::now() - last_offer_ >= kAckRefresh;
}

bool LearnerApp::CheckpointDue() const {
  const LearnerServiceSettings& ls = config_.learner_service;
  // After a failed write, wait out the backoff: a full disk must not become a hot loop.
  if (Clock::now() < retry_checkpoint_at_) return false;
  const std::int64_t since = learner_.stats().updates - last_ckpt_updates_;
  return since >= ls.checkpoint_every_updates ||
         (since > 0 &&
          Clock::now() - last_ckpt_time_ >= std::chrono::duration<double>(ls.checkpoint_every_s));
}

bool LearnerApp::WriteCheckpoint() {
  const std::string name = rl::CheckpointRotation::FileName(learner_.stats().updates);
  const auto start = Clock::now();
  if (const util::Status saved = learner_.SaveCheckpoint((checkpoints_.dir() / name).string());
      !saved.ok()) {
    ++checkpoint_failures_;
    // 1 s, 2 s, 4 s, ... up to 60 s between tries.
    const auto backoff =
        std::chrono::seconds(1 << std::min<std::uint64_t>(checkpoint_failures_ - 1, 6));
    retry_checkpoint_at_ =
        Clock::now() + std::min<Clock::duration>(backoff, std::chrono::seconds(60));
    spdlog::error("learner: checkpoint {} failed ({} failures so far): {}", name,
                  checkpoint_failures_, saved.error().message());
    return false;
  }
  last_saved_ = (checkpoints_.dir() / name).string();
  retry_checkpoint_at_ = {};
  // The fault test and operators look for this line.
  spdlog::info("learner: checkpoint {} ({:.2f} s)", name,
               std::chrono::duration<double>(Clock::now() - start).count());
  const int removed = checkpoints_.Prune();
  if (removed > 0) spdlog::debug("learner: removed {} old checkpoint(s)", removed);
  last_ckpt_updates_ = learner_.stats().updates;
  last_ckpt_time_ = Clock::now();
  return true;
}

void LearnerApp::MaybePublishMetrics() {
  const auto now = Clock::now();
  if (now < next_metrics_) return;
  namespace m = metric;
  const double dt = std::chrono::duration<double>(now - window_start_).count();
  int live = 0;
  for (const auto& [worker, seen] : workers_seen_) live += now - seen < std::chrono::seconds(10);
  const rl::UpdateStats& us = learner_.stats();
  const transport::RejectStats rejects = transitions_->Stats();
  const agent::RateLimiterSettings& rl_settings = config_.trainer.rate_limiter;
  metrics_.Counter(m::kUpdates, "updates", static_cast<std::uint64_t>(us.updates))
      .Counter(m::kSkippedUpdates, "updates", static_cast<std::uint64_t>(us.skipped_updates))
      .Counter(m::kInserted, "transitions",
               static_cast<std::uint64_t>(learner_.replay().total_added()))
      .Counter(m::kWeightsPublished, "messages", broadcaster_->published())
      .Counter(m::kBadBatches, "batches", bad_batches_)
      .Counter(m::kDuplicateBatches, "batches", ledger_.copies())
      .Counter(m::kCheckpointFailures, "writes", checkpoint_failures_)
      .Gauge(m::kLastCheckpointUpdates, "updates", static_cast<double>(last_ckpt_updates_))
      .Gauge(m::kUpdatesPerS, "updates/s", dt > 0 ? window_updates_ / dt : 0)
      .Gauge(m::kInsertsPerS, "transitions/s", dt > 0 ? window_inserts_ / dt : 0)
      .Gauge(m::kReplaySize, "transitions", static_cast<double>(learner_.replay().size()))
      .Gauge(m::kSamplesPerInsert, "ratio", limiter_.achieved_ratio())
      .Gauge(m::kSamplesPerInsertTarget, "ratio", rl_settings.samples_per_insert)
      .Gauge(m::kCriticLoss, "loss", us.critic_loss)
      .Gauge(m::kActorLoss, "loss", us.actor_loss)
      .Gauge(m::kTeacherLoss, "loss", us.teacher_loss)
      .Gauge(m::kMeanQ, "return", us.mean_q)
      .Gauge(m::kPolicyLag, "versions", lag_count_ ? lag_sum_ / lag_count_ : 0)
      .Gauge(m::kLiveWorkers, "workers", live)
      .Gauge(m::kPendingBatches, "batches", static_cast<double>(pending_.size()))
      .Gauge(m::kHealthy, "bool", 1.0);
  metrics_.Counter(m::kTransitionsGaps, "batches", rejects.gaps)
      .Counter(m::kTransitionsMissing, "batches", rejects.missing);
  for (const auto& [worker, count] : taken_count_) {
    metrics_.Counter(m::kBatchesTakenPrefix + worker, "batches", count);
  }
  for (std::size_t r = 0; r < wire::kRejectReasonCount; ++r) {
    const auto reason = static_cast<wire::RejectReason>(r);
    metrics_.Counter(m::kRejectedPrefix + std::string(wire::RejectReasonName(reason)), "samples",
                     rejects.rejected_for(reason));
  }
  metrics_pub_->Publish(metrics_.Take());
  window_start_ = now;
  window_updates_ = window_inserts_ = 0;
  lag_sum_ = 0;
  lag_count_ = 0;
  next_metrics_ = After(now, config_.metrics_period_s);
}

void LearnerApp::WaitForWork() {
  if (pending_.empty()) {
    if (auto b = transitions_->WaitFor(std::chrono::milliseconds(5))) {
      pending_.push_back(std::move(*b));
    }
  } else {
    // Pending batches wait for the limiter: yield briefly.
    stop_.WaitFor(std::chrono::milliseconds(1));
  }
}

bool LearnerApp::ReachedMaxUpdates() const {
  const std::int64_t max = config_.learner_service.max_updates;
  return max > 0 && learner_.stats().updates >= max;
}

}  // namespace softarm::services
