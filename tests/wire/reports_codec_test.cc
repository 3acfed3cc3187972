// eval::EvalReport -> proto::EvaluationReport: every field lands, and the result passes
// the report validator that receivers run.
#include "libs/wire/reports_codec.h"

#include <gtest/gtest.h>

#include "libs/wire/reports.h"

namespace softarm::wire {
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
  EXPECT_TRUE(ValidateEvaluationReport(p, Limits{}).ok);
  EXPECT_EQ(p.schema_version(), kSchemaVersion);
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

}  // namespace
}  // namespace softarm::wire
