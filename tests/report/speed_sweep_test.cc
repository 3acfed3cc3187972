#include "libs/report/speed_sweep.h"

#include <gtest/gtest.h>

#include "tests/report/test_support.h"

namespace softarm::report {
namespace {

TEST(SpeedSweepTest, SpeedSweepErrorGrowsWithSpeed) {
  const env::EnvSettings env;
  const std::vector<NamedController> cs = {{"IK baseline", Ik(env), env}};
  const std::vector<SweepRow> rows = SpeedSweep(env, cs, {0.5, 8});
  ASSERT_EQ(rows.size(), 2u);
  ASSERT_EQ(rows[0].mean_mm.size(), 1u);
  // Past the arm's rate limit no controller keeps up.
  EXPECT_GT(rows[1].peak_rate, rows[0].peak_rate);
  EXPECT_GT(rows[1].peak_rate, env.max_increment_mm);
  EXPECT_GT(rows[1].mean_mm[0], rows[0].mean_mm[0]);
  EXPECT_GE(rows[1].max_mm[0], rows[1].mean_mm[0]);
}

TEST(SpeedSweepTest, FigureAndSectionHaveAColumnPerController) {
  const env::EnvSettings env;
  const std::vector<NamedController> cs = {{"a", Ik(env), env}, {"IK baseline", Ik(env), env}};
  const std::vector<SweepRow> rows = SpeedSweep(env, cs, {1});
  const plot::Figure fig = SpeedSweepFigure(cs, rows, env.max_increment_mm);
  ASSERT_EQ(fig.panels.size(), 3u);
  EXPECT_EQ(fig.panels[0].series.size(), 2u);
  EXPECT_EQ(fig.panels[2].series[1].y[0], env.max_increment_mm);
  std::string kv;
  const std::string md = SpeedSweepSection(cs, rows, env.max_increment_mm, &kv);
  EXPECT_NE(
      md.find("| speed (mm/step) | needed rate (mm/step) | a | IK baseline |\n|---:|---:|---|---|"),
      std::string::npos)
      << md;
  EXPECT_NE(kv.find("sweep.speed_1.00.IK_baseline.mean_mm="), std::string::npos) << kv;
  EXPECT_NE(kv.find("sweep.speed_1.00.needed_rate="), std::string::npos) << kv;
}

}  // namespace
}  // namespace softarm::report
