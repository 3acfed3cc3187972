// `softarm calibrate` as a user runs it: plan, simulate a true arm, fit, check; bad
// input exits 2 naming the line and column, and writes nothing.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "tests/support/shell.h"

namespace {

namespace fs = std::filesystem;

using Result = softarm::testing_support::ShellResult;

Result Sh(const std::string& args) {
  return softarm::testing_support::RunShell(std::string(SOFTARM_BIN) + " " + args);
}

double Value(const std::string& out, const std::string& key) {
  const size_t at = out.find(key + "=");
  if (at == std::string::npos) return -1;
  return std::stod(out.substr(at + key.size() + 1));
}

class CalibrateCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("softarm_calibrate_cli_" + std::to_string(getpid()));
    fs::create_directories(dir_);
    std::ofstream(dir_ / "true.conf") << "arm.chamber_radius_mm = 21\n"
                                         "arm.chamber_radius2_mm = 19.4\n"
                                         "arm.connector_mm = 19\n"
                                         "arm.length_offset_mm = 0.4,-0.3,0.5,-0.5,0.2,-0.1\n"
                                         "arm.base_position_mm = 3,-2.5,4\n"
                                         "arm.base_rotation_deg = 2,-1.5,3\n";
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string P(const std::string& name) const { return (dir_ / name).string(); }
  void WriteMeasurements(const std::string& name, const std::string& rows) {
    std::ofstream(dir_ / name) << "l1,l2,l3,l4,l5,l6,x,y,z\n" << rows;
  }
  fs::path dir_;
};

TEST_F(CalibrateCliTest, PlanSimulateFitCheckAndUseTheConfig) {
  const Result plan = Sh("calibrate --plan 30 --out " + P("poses.csv"));
  ASSERT_EQ(plan.code, 0) << plan.out;
  const Result sim = Sh("calibrate --simulate --plant " + P("true.conf") + " --poses " +
                        P("poses.csv") + " --seed 11 --out " + P("m.csv"));
  ASSERT_EQ(sim.code, 0) << sim.out;
  const Result fit = Sh("calibrate --measurements " + P("m.csv") + " --out " + P("arm.conf"));
  ASSERT_EQ(fit.code, 0) << fit.out;
  EXPECT_EQ(fit.out.find("warning"), std::string::npos) << fit.out;
  EXPECT_LT(Value(fit.out, "residual_rms_mm"), 0.25) << fit.out;
  const Result held = Sh("calibrate --simulate --plant " + P("true.conf") +
                         " --random 100 --seed 12 --out " + P("h.csv"));
  ASSERT_EQ(held.code, 0) << held.out;
  const Result check = Sh("calibrate --check --measurements " + P("h.csv") + " --config " +
                          P("arm.conf") + " --out " + P("r.csv"));
  ASSERT_EQ(check.code, 0) << check.out;
  EXPECT_LE(Value(check.out, "residual_rms_mm"), 0.3) << check.out;
  EXPECT_TRUE(fs::exists(P("r.csv")));
  const Result nominal = Sh("calibrate --check --measurements " + P("h.csv"));
  EXPECT_GT(Value(nominal.out, "residual_rms_mm"), 5.0) << nominal.out;
  // fk on the fitted arm lands within a fraction of a mm of the true arm's tip.
  const Result a = Sh("fk 150 190 160 185 170 150 --config " + P("arm.conf"));
  const Result b = Sh("fk 150 190 160 185 170 150 --config " + P("true.conf"));
  ASSERT_EQ(a.code, 0) << a.out;
  ASSERT_EQ(b.code, 0) << b.out;
  std::istringstream sa(a.out.substr(7)), sb(b.out.substr(7));
  for (int k = 0; k < 3; ++k) {
    double x, y;
    sa >> x;
    sb >> y;
    EXPECT_NEAR(x, y, 0.5) << a.out << b.out;
  }
}

TEST_F(CalibrateCliTest, BadInputExitsTwoNamingLineAndColumnAndWritesNothing) {
  ASSERT_EQ(Sh("calibrate --plan 30 --out " + P("poses.csv")).code, 0);
  ASSERT_EQ(Sh("calibrate --simulate --plant " + P("true.conf") + " --poses " + P("poses.csv") +
               " --out " + P("m.csv"))
                .code,
            0);
  std::ifstream in(P("m.csv"));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string body = text.substr(text.find("l1,l2"));
  const std::string rows = body.substr(body.find('\n') + 1);
  const std::string first = rows.substr(0, rows.find('\n') + 1);
  const struct {
    std::string name;
    std::string rows;
    std::string expect;
  } cases[] = {
      {"nan", rows + "160,160,160,160,160,160,nan,0,340\n", ":32: column x"},
      {"text", "160,160,abc,160,160,160,0,0,340\n" + rows, ":2: column l3"},
      {"bounds", rows + "160,160,160,160,119,160,0,0,340\n", ":32: column l5"},
      {"duplicate", rows + first, ":32: columns l1..l6: the same pose as line 2"},
      {"few", first, "too few measurements"},
  };
  for (const auto& c : cases) {
    WriteMeasurements(c.name + ".csv", c.rows);
    const Result r =
        Sh("calibrate --measurements " + P(c.name + ".csv") + " --out " + P(c.name + ".conf"));
    EXPECT_EQ(r.code, 2) << c.name << ": " << r.out;
    EXPECT_NE(r.out.find(c.expect), std::string::npos) << c.name << ": " << r.out;
    EXPECT_FALSE(fs::exists(P(c.name + ".conf"))) << c.name;
  }
  const Result stuck =
      Sh("calibrate --measurements " + P("m.csv") + " --max-iterations 1 --out " + P("stuck.conf"));
  EXPECT_EQ(stuck.code, 2) << stuck.out;
  EXPECT_NE(stuck.out.find("did not converge"), std::string::npos) << stuck.out;
  EXPECT_FALSE(fs::exists(P("stuck.conf")));
  EXPECT_EQ(Sh("calibrate --plan 5 --out " + P("p5.csv")).code, 2);
  EXPECT_FALSE(fs::exists(P("p5.csv")));
  EXPECT_EQ(Sh("calibrate --plan 30 --check --out " + P("p6.csv")).code, 2);
  const Result bad_arm =
      Sh("calibrate --check --measurements " + P("m.csv") + " --arm.length_offset_mm 1,2,3");
  EXPECT_EQ(bad_arm.code, 2) << bad_arm.out;
  EXPECT_NE(bad_arm.out.find("arm.length_offset_mm"), std::string::npos) << bad_arm.out;
}

}  // namespace
