// Outcomes that tell the truth: a learner that cannot write its final checkpoint and an
// evaluator that cannot write its best policy exit 1 (what `softarm train` turns into
// result=failed), and a report says is_best only for a policy that is on disk.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "libs/rl/checkpoint_rotation.h"
#include "services/common/metric_names.h"
#include "services/evaluator/evaluator_app.h"
#include "services/learner/learner_app.h"
#include "tests/services/app_test_support.h"

namespace softarm::services {
namespace {

using namespace std::chrono_literals;
using testing::RunningApp;
using testing::SmallRun;

// A non-empty folder where a file is to be renamed: the write fails as on a full disk
// (root ignores permissions, so a read-only folder would not do).
void Block(const std::filesystem::path& file) {
  std::filesystem::create_directories(file);
  std::ofstream(file / "x") << "x";
}

TEST(OutcomeTest, LearnerThatCannotWriteItsFinalCheckpointExitsOne) {
  SmallRun run;
  Block(run.dir() / "checkpoints" / rl::CheckpointRotation::FileName(0));
  auto side = run.Join();
  LearnerApp learner(run.config(), *side);
  learner.Stop();
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(learner.Run(), 1);
  // Three tries a second apart, not a hot loop and not forever.
  const double took =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_GE(took, 1.5);
  EXPECT_LT(took, 10.0);
}

TEST(OutcomeTest, EvaluatorThatCannotWriteTheBestPolicyExitsOneAndDoesNotClaimIt) {
  SmallRun run;
  Block(run.dir() / "best_policy.pb");
  auto side = run.Join();
  transport::Publisher<proto::ActorWeights> weights(*side);
  transport::Subscriber<proto::EvaluationReport> reports(*side);
  auto evaluator_side = run.Join();
  RunningApp<EvaluatorApp> evaluator(run.config(), *evaluator_side);
  ASSERT_TRUE(weights.Publish(run.Weights(1, /*seed=*/7)));
  auto report = reports.WaitFor(20s);
  ASSERT_TRUE(report.has_value());
  EXPECT_EQ(report->policy_version(), 1u);
  EXPECT_FALSE(report->is_best()) << "a best policy that is not on disk must not be claimed";
  EXPECT_EQ(report->sender().role(), "evaluator");
  EXPECT_EQ(evaluator.Join(), 1);
}

// The probe: a CRC-valid crafted checkpoint (replay size near 2^63) crashed the
// learner with SIGSEGV on every restart. It is refused, and the older valid one is used.
TEST(OutcomeTest, LearnerSkipsACraftedCheckpointAndResumesFromTheOlderValidOne) {
  SmallRun run;
  testing::ForgeCheckpoint(run.config(), 5,
                           [](proto::Checkpoint& c) { c.mutable_learner()->set_updates(5); });
  testing::ForgeCheckpoint(run.config(), 100, [](proto::Checkpoint& c) {
    c.mutable_learner()->set_updates(100);
    c.mutable_replay()->set_capacity(std::uint64_t{1} << 63);
    c.mutable_replay()->set_size((std::uint64_t{1} << 63) - 5);
    c.mutable_replay()->set_next_index(0);
  });
  testing::ForgeCheckpoint(run.config(), 50, [](proto::Checkpoint& c) {
    c.mutable_learner()->set_updates(50);
    c.mutable_replay()->set_size((std::uint64_t{1} << 62) + 3);  // capacity as configured
    c.mutable_replay()->set_next_index(0);
  });
  auto side = run.Join();
  transport::Subscriber<proto::ActorWeights> weights(*side);
  auto learner_side = run.Join();
  RunningApp<LearnerApp> learner(run.config(), *learner_side);
  auto first = weights.WaitFor(10s);
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(first->updates(), 5u) << "resumed from the newest valid checkpoint";
  EXPECT_EQ(first->resumed_updates(), 5u);
  EXPECT_EQ(learner.Join(), 0);
}

}  // namespace
}  // namespace softarm::services
