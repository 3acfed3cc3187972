// EvaluatorApp over the in-process transport: the test plays the learner (weights) and
// `softarm pull` (policy requests), and restarts the evaluator on the same run folder.
#include "services/evaluator/evaluator_app.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "libs/policy/policy_file.h"
#include "libs/transport/request_reply.h"
#include "services/common/metric_names.h"
#include "tests/services/app_test_support.h"

namespace softarm::services {
namespace {

using namespace std::chrono_literals;
using testing::Eventually;
using testing::MetricValue;
using testing::RunningApp;
using testing::SmallRun;

TEST(EvaluatorAppTest, EvaluatorKeepsBestPolicyAndServesIt) {
  SmallRun run;
  auto side = run.Join();
  transport::Publisher<proto::ActorWeights> weights(*side);
  transport::PolicyClient client(*side, "test");
  double best_score = 0;
  {
    transport::Subscriber<proto::EvaluationReport> reports(*side);
    auto evaluator_side = run.Join();
    RunningApp<EvaluatorApp> evaluator(run.config(), *evaluator_side);

    auto reply = client.Call(proto::PolicyRequest(), 5s);
    ASSERT_TRUE(reply.has_value());
    EXPECT_FALSE(reply->found()) << "nothing evaluated yet";

    ASSERT_TRUE(weights.Publish(run.Weights(1, /*seed=*/7)));
    auto first = reports.WaitFor(20s);
    ASSERT_TRUE(first.has_value());
    EXPECT_EQ(first->policy_version(), 1u);
    EXPECT_TRUE(first->is_best());
    best_score = first->score();
    auto file = policy::LoadPolicyFile((run.dir() / "best_policy.pb").string());
    ASSERT_TRUE(file.ok()) << file.error().message();
    EXPECT_EQ(file->file.policy_version(), 1u);
    EXPECT_EQ(file->file.run_id(), run.config().run_id);
    EXPECT_TRUE(file->file.report().is_best());

    // The same actor again scores the same: it does not outrank the kept one.
    ASSERT_TRUE(weights.Publish(run.Weights(2, /*seed=*/7)));
    auto second = reports.WaitFor(20s);
    ASSERT_TRUE(second.has_value());
    EXPECT_EQ(second->policy_version(), 2u);
    EXPECT_FALSE(second->is_best());
    EXPECT_DOUBLE_EQ(second->score(), best_score);

    reply = client.Call(proto::PolicyRequest(), 5s);
    ASSERT_TRUE(reply.has_value());
    ASSERT_TRUE(reply->found());
    EXPECT_EQ(reply->policy().version(), 1u);
    EXPECT_DOUBLE_EQ(reply->report().score(), best_score);
    EXPECT_TRUE(reply->has_environment());
    EXPECT_EQ(evaluator.Join(), 0);
  }

  // A restarted evaluator keeps, re-announces and serves the persisted best.
  transport::Subscriber<proto::EvaluationReport> reports(*side);
  auto evaluator_side = run.Join();
  RunningApp<EvaluatorApp> evaluator(run.config(), *evaluator_side);
  auto announced = reports.WaitFor(10s);
  ASSERT_TRUE(announced.has_value());
  EXPECT_TRUE(announced->is_best());
  EXPECT_EQ(announced->policy_version(), 1u);
  auto reply = client.Call(proto::PolicyRequest(), 5s);
  ASSERT_TRUE(reply.has_value());
  ASSERT_TRUE(reply->found());
  EXPECT_EQ(reply->policy().version(), 1u);
  EXPECT_DOUBLE_EQ(reply->report().score(), best_score);
  EXPECT_EQ(evaluator.Join(), 0);
}

TEST(EvaluatorAppTest, EvaluatorCountsBadWeightsAndEvaluatesEveryKth) {
  SmallRun run;
  run.config().evaluator.every_kth = 2;
  auto side = run.Join();
  transport::Publisher<proto::ActorWeights> weights(*side);
  transport::Subscriber<proto::EvaluationReport> reports(*side);
  transport::Subscriber<proto::Metrics> metrics(*side);
  auto evaluator_side = run.Join();
  RunningApp<EvaluatorApp> evaluator(run.config(), *evaluator_side);

  // Published one at a time, so none replaces another in the mailbox.
  std::optional<proto::Metrics> last;
  const auto drain = [&] {
    for (auto& m : metrics.Take()) last = std::move(m);
    return last.has_value();
  };
  // The n-th weights arrived and were taken: a snapshot counts them, and a later one
  // comes after the loop's next mailbox take.
  const auto received = [&](double n) {
    if (!Eventually([&] { return drain() && MetricValue(*last, metric::kWeightsReceived) >= n; })) {
      return false;
    }
    const std::uint64_t seq = last->seq();
    return Eventually([&] { return drain() && last->seq() > seq; });
  };
  ASSERT_TRUE(weights.Publish(run.Weights(1)));  // 1st: not due
  ASSERT_TRUE(received(1));
  ASSERT_TRUE(weights.Publish(wire::SampleActorWeights(2, 1000)));  // 2nd: due, bad
  ASSERT_TRUE(received(2));
  ASSERT_TRUE(weights.Publish(run.Weights(3)));  // 3rd: not due
  ASSERT_TRUE(received(3));
  ASSERT_TRUE(weights.Publish(run.Weights(4)));  // 4th: evaluated
  auto report = reports.WaitFor(20s);
  ASSERT_TRUE(report.has_value());
  EXPECT_EQ(report->policy_version(), 4u);
  ASSERT_TRUE(Eventually([&] { return drain() && MetricValue(*last, metric::kEvaluated) == 1; }));
  EXPECT_EQ(MetricValue(*last, metric::kBadWeights), 1);
  EXPECT_EQ(last->role(), metric::kRoleEvaluator);
  EXPECT_EQ(evaluator.Join(), 0);
}

TEST(EvaluatorAppTest, EvaluatorRestsBetweenEvaluationsAtItsMaxDuty) {
  SmallRun run;
  // Rest 99 times as long as an evaluation: the weights published meanwhile wait.
  run.config().evaluator.max_duty = 0.01;
  auto side = run.Join();
  transport::Publisher<proto::ActorWeights> weights(*side);
  transport::Subscriber<proto::EvaluationReport> reports(*side);
  auto evaluator_side = run.Join();
  RunningApp<EvaluatorApp> evaluator(run.config(), *evaluator_side);
  ASSERT_TRUE(weights.Publish(run.Weights(1)));
  auto first = reports.WaitFor(20s);
  ASSERT_TRUE(first.has_value());
  ASSERT_EQ(first->policy_version(), 1u);
  // Both arrive while it rests; only the newest is scored when the rest ends.
  ASSERT_TRUE(weights.Publish(run.Weights(2)));
  ASSERT_TRUE(weights.Publish(run.Weights(3)));
  auto next = reports.WaitFor(60s);
  ASSERT_TRUE(next.has_value());
  EXPECT_EQ(next->policy_version(), 3u) << "v2 was scored: the evaluator did not rest";
  EXPECT_EQ(evaluator.Join(), 0);
}

}  // namespace
}  // namespace softarm::services
