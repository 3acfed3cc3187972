// `softarm calibrate` as a user runs it: plan, simulate a true arm, fit, check; bad
// input exits 2 naming the line and column, and writes nothing.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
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
  // The static true arm plus the actuation of issue 27 (docs/calibration.md).
  void WriteHidden() {
    std::ifstream in(dir_ / "true.conf");
    std::string arm((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::ofstream(dir_ / "hidden.conf")
        << arm
        << "actuation.dead_time_steps = 2\n"
           "actuation.lag_steps = 4.5,5,5.5,6,6.5,5.2\n"
           "actuation.hysteresis_mm = 0.8,1,1.2,1.5,0.9,1.3\n"
           "actuation.map_gain = 0.96,1.03,0.98,1.05,1,0.97\n"
           "actuation.map_quadratic_per_mm = 0.0004,-0.0003,0.0002,0.0005,-0.0002,0.0003\n";
  }
  std::string Read(const std::string& name) const {
    std::ifstream in(dir_ / name);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }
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

TEST_F(CalibrateCliTest, DynamicPlanSimulateFitAndCheck) {
  WriteHidden();
  const Result plan = Sh("calibrate --dynamic --plan 120 --seed 4 --out " + P("plan.csv"));
  ASSERT_EQ(plan.code, 0) << plan.out;
  const std::string text = Read("plan.csv");
  EXPECT_EQ(text.rfind("step,c1,c2,c3,c4,c5,c6\n0,160.00,", 0), 0u) << text.substr(0, 80);
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 12001);
  ASSERT_EQ(Sh("calibrate --dynamic --plan 120 --seed 4 --out " + P("again.csv")).code, 0);
  EXPECT_EQ(Read("again.csv"), text);
  EXPECT_EQ(Sh("calibrate --dynamic --plan 1201 --out " + P("long.csv")).code, 2);
  EXPECT_FALSE(fs::exists(P("long.csv")));

  const Result sim = Sh("calibrate --simulate --plant " + P("hidden.conf") + " --poses " +
                        P("plan.csv") + " --noise 0.2 --seed 9 --out " + P("log.csv"));
  ASSERT_EQ(sim.code, 0) << sim.out;
  EXPECT_NE(Read("log.csv").find("step,c1,c2,c3,c4,c5,c6,x,y,z\n"), std::string::npos);
  const Result fit = Sh("calibrate --measurements " + P("log.csv") + " --out " + P("arm.conf"));
  ASSERT_EQ(fit.code, 0) << fit.out;
  EXPECT_NEAR(Value(fit.out, "residual_rms_mm"), 0.2, 0.03) << fit.out;
  EXPECT_NE(fit.out.find("rank=51/51"), std::string::npos) << fit.out;
  const std::string conf = Read("arm.conf");
  for (const char* key :
       {"arm.chamber_radius_mm = ", "actuation.dead_time_steps = ", "actuation.lag_steps = ",
        "actuation.hysteresis_mm = ", "actuation.map_gain = ", "actuation.map_quadratic_per_mm = ",
        "actuation.max_command_step_mm = 4\n"}) {
    EXPECT_NE(conf.find(key), std::string::npos) << key << "\n" << conf;
  }
  EXPECT_EQ(conf.find("\nactuation.rate_limit_mm"), std::string::npos) << conf;

  // Held out: another plan on the same arm; the fitted model (read back from arm.conf,
  // actuation and all) is at the noise, the nominal one far off.
  ASSERT_EQ(Sh("calibrate --dynamic --plan 60 --seed 5 --out " + P("plan2.csv")).code, 0);
  ASSERT_EQ(Sh("calibrate --simulate --plant " + P("hidden.conf") + " --poses " + P("plan2.csv") +
               " --seed 10 --out " + P("held.csv"))
                .code,
            0);
  const Result check =
      Sh("calibrate --check --measurements " + P("held.csv") + " --config " + P("arm.conf"));
  ASSERT_EQ(check.code, 0) << check.out;
  EXPECT_LE(Value(check.out, "residual_rms_mm"), 0.25) << check.out;
  const Result nominal = Sh("calibrate --check --measurements " + P("held.csv"));
  EXPECT_GT(Value(nominal.out, "residual_rms_mm"), 5.0) << nominal.out;
  // The static path still runs on a plant with actuation (each pose at rest).
  ASSERT_EQ(Sh("calibrate --simulate --plant " + P("hidden.conf") + " --random 20 --out " +
               P("static.csv"))
                .code,
            0);
  EXPECT_NE(Read("static.csv").find("l1,l2,l3,l4,l5,l6,x,y,z\n"), std::string::npos);
}

TEST_F(CalibrateCliTest, DynamicBadInputExitsTwoNamingTheLineAndWritesNothing) {
  WriteHidden();
  ASSERT_EQ(Sh("calibrate --dynamic --plan 60 --out " + P("plan.csv")).code, 0);
  ASSERT_EQ(Sh("calibrate --simulate --plant " + P("hidden.conf") + " --poses " + P("plan.csv") +
               " --out " + P("log.csv"))
                .code,
            0);
  const std::string log = Read("log.csv");
  const std::string body = log.substr(log.find("step,"));
  const std::string header = body.substr(0, body.find('\n') + 1);
  // Rows of steps 0..2 (file lines 2..4 after the header on line 1).
  std::string rows = body.substr(header.size());
  std::istringstream in(rows);
  std::string r0, r1, r2;
  std::getline(in, r0);
  std::getline(in, r1);
  std::getline(in, r2);
  const auto with = [](std::string row, int field, const std::string& value) {
    size_t b = 0;
    for (int i = 0; i < field; ++i) b = row.find(',', b) + 1;
    const size_t e = row.find(',', b);
    return row.replace(b, e == std::string::npos ? std::string::npos : e - b, value);
  };
  const struct {
    std::string name;
    std::string text;
    std::string expect;
  } cases[] = {
      {"nan", header + r0 + "\n" + r1 + "\n" + with(r2, 8, "nan") + "\n", ":4: column y"},
      {"missing", header + r0 + "\n" + r1 + "\n" + with(r2, 0, "5") + "\n",
       ":4: column step: 5 after step 1: steps 2..4 missing"},
      {"monotone", header + r0 + "\n" + r1 + "\n" + with(r2, 0, "0") + "\n",
       ":4: column step: 0 after step 1"},
      {"range", header + r0 + "\n" + with(r1, 3, "250") + "\n", ":3: column c3: command 250"},
      {"column", "step,c1,c2,c3,c4,c5,c6,x,z\n" + r0 + "\n", ":1: column y missing"},
      {"field", header + r0 + "\n" + r1.substr(0, r1.rfind(',')) + "\n",
       ":3: expected 10 fields, got 9 (column z missing)"},
      {"tipless", "step,c1,c2,c3,c4,c5,c6\n0,160,160,160,160,160,160\n", "no x,y,z columns"},
  };
  for (const auto& c : cases) {
    std::ofstream(dir_ / (c.name + ".csv")) << c.text;
    const Result r =
        Sh("calibrate --measurements " + P(c.name + ".csv") + " --out " + P(c.name + ".conf"));
    EXPECT_EQ(r.code, 2) << c.name << ": " << r.out;
    EXPECT_NE(r.out.find(c.expect), std::string::npos) << c.name << ": " << r.out;
    EXPECT_FALSE(fs::exists(P(c.name + ".conf"))) << c.name;
  }
  // The same refusals for a plan given to --simulate.
  std::ofstream(dir_ / "badplan.csv") << "step,c1,c2,c3,c4,c5,c6\n0,160,160,160,160,160,160\n"
                                         "2,160,160,160,160,160,160\n";
  const Result sim = Sh("calibrate --simulate --plant " + P("hidden.conf") + " --poses " +
                        P("badplan.csv") + " --out " + P("bad.csv"));
  EXPECT_EQ(sim.code, 2) << sim.out;
  EXPECT_NE(sim.out.find("badplan.csv:3: column step"), std::string::npos) << sim.out;
  EXPECT_FALSE(fs::exists(P("bad.csv")));
  // An arm file with a bad actuation key names it.
  std::ofstream(dir_ / "badplant.conf") << "actuation.lag_steps = -1\n";
  const Result plant = Sh("calibrate --simulate --plant " + P("badplant.conf") + " --poses " +
                          P("plan.csv") + " --out " + P("bad2.csv"));
  EXPECT_EQ(plant.code, 2) << plant.out;
  EXPECT_NE(plant.out.find("actuation.lag_steps"), std::string::npos) << plant.out;
  std::ofstream(dir_ / "otherkey.conf") << "env.max_increment_mm = 2\n";
  const Result other = Sh("calibrate --simulate --plant " + P("otherkey.conf") + " --poses " +
                          P("plan.csv") + " --out " + P("bad3.csv"));
  EXPECT_EQ(other.code, 2) << other.out;
  EXPECT_NE(other.out.find("only arm.* and actuation.* keys"), std::string::npos) << other.out;
}

}  // namespace
