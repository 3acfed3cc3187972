#include "libs/report/robustness.h"

#include <gtest/gtest.h>

#include "tests/report/test_support.h"

namespace softarm::report {
namespace {

std::vector<RobustnessVariant> ConnectorVariants(std::vector<double> factors) {
  std::vector<RobustnessVariant> out = {{"(training arm)", 1.0, {}}};
  for (double f : factors) {
    out.push_back({"connector_mm", f, [](arm::ArmParams& a) -> double& { return a.connector_mm; }});
  }
  return out;
}

TEST(RobustnessTest, StandardVariantsAreTheTrainingArmAndSixteenChanges) {
  const std::vector<RobustnessVariant> v = StandardRobustnessVariants();
  ASSERT_EQ(v.size(), 17u);
  EXPECT_FALSE(v[0].field);
  EXPECT_EQ(v[1].parameter, "chamber_radius_mm");
  EXPECT_EQ(v[16].parameter, "max_length_mm");
  EXPECT_EQ(v[16].factor, 1.10);
}

TEST(RobustnessTest, RobustnessStudyIsZeroOnExactPlant) {
  const env::EnvSettings env;
  const std::vector<RobustnessRow> rows =
      RobustnessStudy(env, Ik(env), SmallSuite(), ConnectorVariants({}));
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_TRUE(rows[0].reference);
  // The plant is the model: open loop and closed loop are the same exact controller.
  EXPECT_EQ(rows[0].ik_open.success_rate, 1.0);
  EXPECT_LT(rows[0].ik_open.steady_mean_mm, 1e-3);
  EXPECT_LT(rows[0].policy_open.steady_mean_mm, 1e-3);
  EXPECT_EQ(rows[0].policy_closed.steady_mean_mm, rows[0].policy_open.steady_mean_mm);
}

TEST(RobustnessTest, OpenLoopMissesOnAWrongArmAndClosedLoopRecovers) {
  const env::EnvSettings env;
  std::vector<std::string> progress;
  const std::vector<RobustnessRow> rows =
      RobustnessStudy(env, Ik(env), SmallSuite(), ConnectorVariants({1.10}),
                      [&](const std::string& line) { progress.push_back(line); });
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_DOUBLE_EQ(rows[1].value, env.arm.connector_mm * 1.10);
  EXPECT_GT(rows[1].ik_open.steady_mean_mm, 0.5);
  EXPECT_LT(rows[1].ik_told.steady_mean_mm, 1e-3);
  EXPECT_EQ(progress.back(), "robustness connector_mm x1.10");
}

TEST(RobustnessTest, InvalidArmIsReportedNotEvaluated) {
  const env::EnvSettings env;
  std::vector<RobustnessVariant> variants = {
      {"min_length_mm", 2.0, [](arm::ArmParams& a) -> double& { return a.min_length_mm; }}};
  const std::vector<RobustnessRow> rows = RobustnessStudy(env, Ik(env), SmallSuite(), variants);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_FALSE(rows[0].invalid.empty());
  std::string kv;
  const std::string md = RobustnessSection(env, rows, SmallSuite(), &kv);
  EXPECT_NE(md.find("| min_length_mm | 2.00 | 240.00 | invalid arm: "), std::string::npos) << md;
  EXPECT_TRUE(kv.empty());
}

TEST(RobustnessTest, SectionHasOneRowAndFiveKeysPerVariant) {
  const env::EnvSettings env;
  const eval::EvalSettings es = SmallSuite();
  const std::vector<RobustnessRow> rows =
      RobustnessStudy(env, Ik(env), es, ConnectorVariants({0.90}));
  std::string kv;
  const std::string md = RobustnessSection(env, rows, es, &kv);
  EXPECT_NE(md.find("## Robustness to model mismatch"), std::string::npos);
  EXPECT_NE(md.find("| (training arm) | 1.00 | - | 100.0% / 0.00 / "), std::string::npos) << md;
  EXPECT_NE(md.find("| connector_mm | 0.90 | 18.00 | "), std::string::npos) << md;
  EXPECT_NE(md.find("Success is over the 3 held-out targets"), std::string::npos);
  EXPECT_NE(kv.find("robustness.training_x1.00.ik_open_steady_mean_mm=0.000\n"), std::string::npos)
      << kv;
  EXPECT_NE(kv.find("robustness.connector_mm_x0.90.policy_closed_success="), std::string::npos);
  EXPECT_EQ(std::count(kv.begin(), kv.end(), '\n'), 10);
}

}  // namespace
}  // namespace softarm::report
