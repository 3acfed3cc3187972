// eval::EvalReport -> proto::EvaluationReport: every field lands, the result passes the
// report validator that receivers run, and it ranks as the EvalReport does.
#include "libs/eval/reports_codec.h"

#include <gtest/gtest.h>

#include "libs/eval/ranking.h"
#include "libs/wire/reports.h"

namespace softarm::eval {
namespace {

TEST(ReportsCodecTest, ConvertedReportIsValidAndComplete) {
  eval::EvalReport e;
  eval::TaskResult position;
  position.name = "reach";
  position.success = true;
  position.steps_to_reach = 12;
  position.steady_state_error_mm = 0.4;
  eval::TaskResult tracking;
  tracking.name = "circle";
  tracking.tracking = true;
  tracking.mean_error_mm = 1.1;
  tracking.max_error_mm = 2.5;
  tracking.trace.resize(30);
  e.tasks = {position, tracking};
  e.position_success_rate = 1.0;
  e.steady_state_max_mm = 0.4;
  e.tracking_max_mm = 2.5;
  e.score = 0.75;
  e.meets_paper_bars = true;

  const proto::EvaluationReport p = ToProto(e);
  EXPECT_TRUE(wire::ValidateEvaluationReport(p, wire::Limits{}).ok);
  EXPECT_EQ(p.schema_version(), wire::kSchemaVersion);
  ASSERT_EQ(p.tasks_size(), 2);
  EXPECT_EQ(p.tasks(0).kind(), proto::TASK_KIND_POSITION);
  EXPECT_EQ(p.tasks(0).steps_to_reach(), 12);
  EXPECT_EQ(p.tasks(1).kind(), proto::TASK_KIND_TRACKING);
  EXPECT_EQ(p.tasks(1).max_tracking_error_mm(), 2.5);
  EXPECT_EQ(p.tasks(1).steps(), 30u);
  EXPECT_EQ(p.success_rate(), 1.0);
  EXPECT_EQ(p.score(), 0.75);
  EXPECT_TRUE(p.meets_paper_bars());
}

// A report ranks as its wire form does (eval::GoalTier()/Outranks() on both forms).
TEST(ReportsCodecTest, ConvertedReportsRankAsTheEvalReports) {
  eval::EvalReport spiky, steady;
  spiky.score = 99.5;
  spiky.position_success_rate = 1.0;
  spiky.tracking_max_mm = 6.0;
  steady.score = 99.0;
  steady.position_success_rate = 1.0;
  steady.meets_paper_bars = true;
  steady.steady_state_max_mm = 2.0;
  steady.tracking_max_mm = 3.0;
  eval::EvalReport precise = steady;
  precise.score = 98.0;
  precise.steady_state_max_mm = 0.9;
  precise.tracking_max_mm = 1.9;
  eval::EvalReport better = steady;
  better.score = 99.2;
  const eval::EvalReport reports[] = {spiky, steady, precise, better};
  for (const eval::EvalReport& a : reports) {
    EXPECT_EQ(eval::GoalTier(a), eval::GoalTier(ToProto(a)));
    for (const eval::EvalReport& b : reports) {
      EXPECT_EQ(eval::Outranks(a, b), eval::Outranks(ToProto(a), ToProto(b)));
    }
  }
  EXPECT_EQ(eval::GoalTier(spiky), 0);
  EXPECT_EQ(eval::GoalTier(steady), 1);
  EXPECT_EQ(eval::GoalTier(precise), 2);
  EXPECT_TRUE(eval::Outranks(steady, spiky));
  EXPECT_FALSE(eval::Outranks(spiky, steady));
  EXPECT_TRUE(eval::Outranks(precise, better));
  EXPECT_TRUE(eval::Outranks(better, steady));
  EXPECT_FALSE(eval::Outranks(steady, steady));
}

}  // namespace
}  // namespace softarm::eval
