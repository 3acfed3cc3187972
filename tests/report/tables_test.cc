#include "libs/report/tables.h"

#include <gtest/gtest.h>

#include <cmath>

namespace softarm::report {
namespace {

eval::TaskResult Position(const std::string& name, bool success, int reach, double steady) {
  eval::TaskResult r;
  r.name = name;
  r.success = success;
  r.steps_to_reach = reach;
  r.steady_state_error_mm = steady;
  return r;
}

eval::TaskResult Tracking(const std::string& name, double mean, double max) {
  eval::TaskResult r;
  r.name = name;
  r.tracking = true;
  r.mean_error_mm = mean;
  r.max_error_mm = max;
  return r;
}

TEST(TablesTest, FixedPrintsDashForNonFiniteNumbers) {
  EXPECT_EQ(Fixed(1.005, 1), "1.0");
  EXPECT_EQ(Fixed(2.0), "2.00");
  EXPECT_EQ(Fixed(std::nan("")), "-");
  EXPECT_EQ(Fixed(INFINITY, 0), "-");
  EXPECT_EQ(Percent(0.125), "12.5%");
}

TEST(TablesTest, KeyNameKeepsOnlyLettersAndDigits) {
  EXPECT_EQ(KeyName("IK baseline"), "IK_baseline");
  EXPECT_EQ(KeyName("default_ends-2"), "default_ends_2");
}

TEST(TablesTest, SummaryCountsHeldOutTargetsOnlyAndEveryTrajectory) {
  eval::EvalReport report;
  report.tasks = {Position("paper_a", false, -1, 50),  // a paper target: not held out
                  Position("heldout_00", true, 10, 1.0), Position("heldout_01", false, -1, 3.0),
                  Tracking("paper_line_1", 1.0, 2.0), Tracking("circle", 3.0, 5.0)};
  report.position_success_rate = 1.0;
  report.steady_state_max_mm = 0.5;
  report.tracking_max_mm = 1.5;
  const HeldOutSummary s = Summarize(report);
  EXPECT_EQ(s.heldout_count, 2);
  EXPECT_EQ(s.success_rate, 0.5);
  EXPECT_EQ(s.reached, 1);
  EXPECT_EQ(s.steady_mean_mm, 2.0);
  EXPECT_EQ(s.steady_max_mm, 3.0);
  EXPECT_EQ(s.tracking_mean_mm, 2.0);
  EXPECT_EQ(s.tracking_max_mm, 5.0);
  EXPECT_EQ(s.mean_steps_to_reach, 10);
  EXPECT_TRUE(s.meets_precision_goal);  // judged over the suite, from the report
  EXPECT_EQ(FindTask(report, "circle"), &report.tasks[4]);
  EXPECT_EQ(FindTask(report, "helix"), nullptr);
  EXPECT_NE(SummaryRow("x", s).find("| x | 50.0% | 50.0% | 2.00 |"), std::string::npos);
}

}  // namespace
}  // namespace softarm::report
