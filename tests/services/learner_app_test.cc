// LearnerApp over the in-process transport: the test plays the workers (transitions in,
// weights and acks out) and reads the learner's files.
#include "services/learner/learner_app.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <optional>

#include "libs/nn/gemm.h"
#include "libs/rl/checkpoint_rotation.h"
#include "services/common/metric_names.h"
#include "tests/services/app_test_support.h"

namespace softarm::services {
namespace {

using namespace std::chrono_literals;
using testing::Eventually;
using testing::MetricValue;
using testing::RunningApp;
using testing::SmallRun;

// Weights the learner published so far, newest last.
class WeightsLog {
 public:
  explicit WeightsLog(transport::Participant& p) : sub_(p) {}
  const std::vector<proto::ActorWeights>& Poll() {
    for (auto& w : sub_.Take()) all_.push_back(std::move(w));
    return all_;
  }
  // The seq acknowledged for `worker` by the newest weights, 0 when none.
  std::uint64_t AckedSeq(const std::string& worker) {
    Poll();
    if (all_.empty()) return 0;
    for (const proto::WorkerAck& a : all_.back().acks()) {
      if (a.worker_id() == worker) return a.seq();
    }
    return 0;
  }
  std::int64_t NewestUpdates() {
    Poll();
    return all_.empty() ? -1 : static_cast<std::int64_t>(all_.back().updates());
  }

 private:
  transport::Subscriber<proto::ActorWeights> sub_;
  std::vector<proto::ActorWeights> all_;
};

TEST(LearnerAppTest, LearnerPublishesWeightsAfterMinReplay) {
  SmallRun run;  // min_size_to_sample 64, batches of 16 here
  auto side = run.Join();
  auto learner_side = run.Join();
  WeightsLog weights(*side);
  transport::Publisher<proto::TransitionBatch> batches(*side);
  RunningApp<LearnerApp> learner(run.config(), *learner_side);

  // At once: the initial actor, so waiting workers can start.
  ASSERT_TRUE(Eventually([&] { return !weights.Poll().empty(); }));
  EXPECT_EQ(weights.Poll().front().version(), 1u);
  EXPECT_EQ(weights.Poll().front().updates(), 0u);

  // 48 transitions: taken and acknowledged, but too few to learn from.
  for (std::uint64_t seq = 1; seq <= 3; ++seq)
    ASSERT_TRUE(batches.Publish(run.Batch("w", seq, 16)));
  ASSERT_TRUE(Eventually([&] { return weights.AckedSeq("w") == 3; }));
  for (const proto::ActorWeights& w : weights.Poll()) EXPECT_EQ(w.updates(), 0u);

  // From 64 on the updates start, and weights with them.
  for (std::uint64_t seq = 4; seq <= 5; ++seq)
    ASSERT_TRUE(batches.Publish(run.Batch("w", seq, 16)));
  ASSERT_TRUE(Eventually([&] { return weights.NewestUpdates() > 0; }));
  const proto::ActorWeights& newest = weights.Poll().back();
  EXPECT_EQ(newest.version(), newest.updates() + 1);
  EXPECT_GE(newest.inserted_transitions(), 64u);
  EXPECT_EQ(learner.Join(), 0);
}

// learner.gemm reaches the process: a learner configured for the reference kernel
// multiplies on it (the before/after comparison of `softarm train` relies on this).
TEST(LearnerAppTest, LearnerRunsOnTheConfiguredGemmKernel) {
  SmallRun run;
  run.config().trainer.learner.gemm = "reference";
  auto learner_side = run.Join();
  {
    LearnerApp app(run.config(), *learner_side);
    EXPECT_EQ(nn::GetGemmKernel(), nn::GemmKernel::kReference);
  }
  run.config().trainer.learner.gemm = "packed";
  {
    LearnerApp app(run.config(), *learner_side);
    EXPECT_EQ(nn::GetGemmKernel(), nn::GemmKernel::kPacked);
  }
  nn::SetGemmKernel(nn::GemmKernel::kAuto);
}

// learner.gemm auto: the first updates measure the kernel of each shape and save the
// plan in the run folder; a restart loads it (no measuring), a damaged plan is ignored.
TEST(LearnerAppTest, LearnerSavesItsGemmPlanAndARestartReusesIt) {
  SmallRun run;
  run.config().trainer.learner.precision = "fp32";  // bf16 runs on one kernel: no plan
  const std::filesystem::path plan_path =
      std::filesystem::path(run.config().RunDir()) / "gemm_plan.pb";
  nn::ClearGemmPlan();
  {
    auto side = run.Join();
    auto learner_side = run.Join();
    WeightsLog weights(*side);
    transport::Publisher<proto::TransitionBatch> batches(*side);
    RunningApp<LearnerApp> learner(run.config(), *learner_side);
    for (std::uint64_t seq = 1; seq <= 6; ++seq)
      ASSERT_TRUE(batches.Publish(run.Batch("w", seq, 16)));
    ASSERT_TRUE(Eventually([&] { return weights.NewestUpdates() > 2; }));
    ASSERT_TRUE(Eventually([&] { return std::filesystem::exists(plan_path); }));
    EXPECT_EQ(learner.Join(), 0);
  }
  const std::vector<nn::GemmPlanEntry> measured = nn::GemmPlan();
  ASSERT_FALSE(measured.empty());
  EXPECT_TRUE(nn::GetGemmTuning().enabled);

  nn::ClearGemmPlan();
  auto learner_side = run.Join();
  {
    LearnerApp restarted(run.config(), *learner_side);
    const std::vector<nn::GemmPlanEntry> loaded = nn::GemmPlan();
    ASSERT_EQ(loaded.size(), measured.size());
    for (std::size_t i = 0; i < loaded.size(); ++i) {
      EXPECT_EQ(loaded[i].shape, measured[i].shape);
      EXPECT_EQ(loaded[i].choice, measured[i].choice);
    }
    EXPECT_EQ(nn::GemmTuningSeconds(), 0.0);
  }
  nn::ClearGemmPlan();
  {
    std::ofstream f(plan_path, std::ios::binary | std::ios::trunc);
    f << "not a plan";
  }
  {
    LearnerApp restarted(run.config(), *learner_side);
    EXPECT_TRUE(nn::GemmPlan().empty());
  }
  nn::SetGemmTuning(nn::GemmTuning{});
  nn::ClearGemmPlan();
}

TEST(LearnerAppTest, LearnerDropsBatchOfAnotherWidthAndStillAcksIt) {
  SmallRun run;
  auto side = run.Join();
  auto learner_side = run.Join();
  WeightsLog weights(*side);
  transport::Subscriber<proto::Metrics> metrics(*side);
  transport::Publisher<proto::TransitionBatch> batches(*side);
  RunningApp<LearnerApp> learner(run.config(), *learner_side);

  // Valid on the wire (the transport allows any width in its limits), wrong for replay.
  ASSERT_TRUE(batches.Publish(wire::SampleTransitionBatch("w", 1, 16, 12, 3)));
  ASSERT_TRUE(batches.Publish(run.Batch("w", 2, 16)));
  ASSERT_TRUE(Eventually([&] { return weights.AckedSeq("w") == 2; }));
  std::optional<proto::Metrics> last;
  ASSERT_TRUE(Eventually([&] {
    for (auto& m : metrics.Take()) last = std::move(m);
    return last && MetricValue(*last, metric::kBadBatches) == 1 &&
           MetricValue(*last, metric::kInserted) == 16;
  }));
  EXPECT_EQ(last->role(), metric::kRoleLearner);
  EXPECT_FALSE(learner.Finished(0ms)) << "a bad batch must not stop the learner";
  EXPECT_EQ(learner.Join(), 0);
}

// net.faults_multicast_mixed counted 89 batches taken of a worker that published 66:
// after a partition longer than the leases the worker's writer rediscovered the
// learner's reader and handed it its retained history (transient-local, keep-all) again,
// and the transport's per-writer sequence check let those copies through. Here a
// second writer plays the rediscovered one (a sender the transport has not seen): the
// learner must take each (worker, incarnation, seq) once, not roll its ack back, and
// still take a restarted worker's batches that count from 1 again.
TEST(LearnerAppTest, LearnerTakesEachBatchOnceHoweverOftenTheTransportDeliversIt) {
  SmallRun run;
  auto side = run.Join();
  auto rediscovered_side = run.Join();
  auto learner_side = run.Join();
  WeightsLog weights(*side);
  transport::Subscriber<proto::Metrics> metrics(*side);
  transport::Publisher<proto::TransitionBatch> first(*side);
  transport::Publisher<proto::TransitionBatch> again(*rediscovered_side);
  RunningApp<LearnerApp> learner(run.config(), *learner_side);
  auto batch = [&](std::uint64_t seq, const std::string& incarnation) {
    proto::TransitionBatch b = run.Batch("w", seq, 16);
    b.set_worker_incarnation(incarnation);
    return b;
  };

  for (std::uint64_t seq = 1; seq <= 5; ++seq) ASSERT_TRUE(first.Publish(batch(seq, "life1")));
  ASSERT_TRUE(Eventually([&] { return weights.AckedSeq("w") == 5; }));
  const std::size_t before_copies = weights.Poll().size();
  // The history again, then one batch written while cut off.
  for (std::uint64_t seq = 2; seq <= 6; ++seq) ASSERT_TRUE(again.Publish(batch(seq, "life1")));
  std::optional<proto::Metrics> last;
  auto value = [&](const std::string& name) { return last ? MetricValue(*last, name) : -2; };
  const std::string taken = std::string(metric::kBatchesTakenPrefix) + "w";
  ASSERT_TRUE(Eventually([&] {
    for (auto& m : metrics.Take()) last = std::move(m);
    return value(metric::kDuplicateBatches) == 4 && value(taken) == 6;
  })) << "batches_taken.w "
      << value(taken) << ", duplicate_batches " << value(metric::kDuplicateBatches);
  ASSERT_TRUE(Eventually([&] { return weights.AckedSeq("w") == 6; }));
  const std::vector<proto::ActorWeights>& all = weights.Poll();
  for (std::size_t i = before_copies; i < all.size(); ++i) {
    for (const proto::WorkerAck& a : all[i].acks()) EXPECT_GE(a.seq(), 5u) << "ack rolled back";
  }
  // The worker restarted: its own count from 1 again, which is no copy.
  ASSERT_TRUE(again.Publish(batch(1, "life2")));
  ASSERT_TRUE(Eventually([&] {
    for (auto& m : metrics.Take()) last = std::move(m);
    return value(taken) == 7;
  })) << "batches_taken.w "
      << value(taken);
  EXPECT_EQ(value(metric::kDuplicateBatches), 4);
  EXPECT_EQ(value(metric::kInserted), 7 * 16);
  EXPECT_EQ(learner.Join(), 0);
}

TEST(LearnerAppTest, LearnerStopsAtMaxUpdatesWithCheckpointAndResumesFromIt) {
  SmallRun run;
  run.config().learner_service.max_updates = 8;
  run.config().learner_service.checkpoints_kept = 1;
  const std::filesystem::path ckpt_dir = run.dir() / "checkpoints";
  auto side = run.Join();
  {
    // Scoped: its retained batches must not reach the resumed learner below.
    transport::Publisher<proto::TransitionBatch> batches(*side);
    auto learner_side = run.Join();
    RunningApp<LearnerApp> learner(run.config(), *learner_side);
    for (std::uint64_t seq = 1; seq <= 8; ++seq)
      ASSERT_TRUE(batches.Publish(run.Batch("w", seq, 16)));
    ASSERT_TRUE(learner.Finished(20s)) << "max_updates must end Run() by itself";
    EXPECT_EQ(learner.Join(), 0);
  }
  const auto files = rl::CheckpointRotation(ckpt_dir, 1).NewestFirst();
  ASSERT_EQ(files.size(), 1u) << "rotation keeps learner.checkpoints_kept";
  EXPECT_EQ(files.front().filename(), rl::CheckpointRotation::FileName(8));

  // A new learner of the run starts where the last one stopped: its updates count on
  // from 8 (it may update a little more from the restored replay; a fresh learner
  // without data would stay at 0).
  run.config().learner_service.max_updates = 0;
  auto learner_side = run.Join();
  WeightsLog weights(*side);
  RunningApp<LearnerApp> resumed(run.config(), *learner_side);
  ASSERT_TRUE(Eventually([&] { return !weights.Poll().empty(); }));
  EXPECT_GE(weights.Poll().front().updates(), 8u);
  EXPECT_GE(weights.Poll().front().inserted_transitions(), 64u);
  EXPECT_EQ(resumed.Join(), 0);
}

TEST(LearnerAppTest, LearnerStoppedBeforeDataStillCheckpoints) {
  SmallRun run;
  auto learner_side = run.Join();
  LearnerApp learner(run.config(), *learner_side);
  learner.Stop();
  EXPECT_EQ(learner.Run(), 0);
  EXPECT_EQ(rl::CheckpointRotation(run.dir() / "checkpoints", 2).NewestFirst().size(), 1u);
}

}  // namespace
}  // namespace softarm::services
