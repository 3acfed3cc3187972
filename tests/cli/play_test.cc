// `softarm play` and `softarm plot-eval` run as a user would: a small policy file written
// by the test, the IK baseline, trajectory files good and bad, --out and --plot.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "libs/agent/rollout.h"
#include "libs/env/env_settings.h"
#include "libs/nn/network_codec.h"
#include "libs/policy/policy_file.h"

namespace softarm {
namespace {

namespace fs = std::filesystem;

constexpr const char* kHeader =
    "step,l1,l2,l3,l4,l5,l6,x,y,z,target_x,target_y,target_z,error,c1,c2,c3,c4,c5,c6";

struct Result {
  int code;
  std::string out;  // stdout
  std::string err;  // stderr
};

std::string ReadAll(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void WriteAll(const fs::path& path, const std::string& contents) {
  std::ofstream(path, std::ios::binary) << contents;
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::stringstream s(text);
  std::string line;
  while (std::getline(s, line)) lines.push_back(line);
  return lines;
}

std::vector<double> Fields(const std::string& row) {
  std::vector<double> out;
  std::stringstream s(row);
  std::string f;
  while (std::getline(s, f, ',')) out.push_back(std::stod(f));
  return out;
}

class PlayTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("play_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
    policy_ = (dir_ / "policy.pb").string();
    // A small random actor in a valid policy file: play must run any valid file.
    nn::Mlp actor = agent::MakeActor(env::kObsDim, env::kActionDim, {16});
    std::mt19937_64 rng(7);
    actor.Initialize(rng, 0.003f);
    proto::PolicyFile file;
    file.set_format_version(wire::kPolicyFileFormatVersion);
    *file.mutable_actor() = nn::MlpToProto(actor);
    *file.mutable_environment() = policy::ToProto(env::EnvSettings{});
    file.set_run_id("play-test");
    const util::Status saved = policy::SavePolicyFile(policy_, file);
    ASSERT_TRUE(saved.ok()) << saved.error().message();
  }
  void TearDown() override { fs::remove_all(dir_); }

  Result Run(const std::string& args) {
    const fs::path err_path = dir_ / "stderr.txt";
    const std::string cmd = std::string(SOFTARM_BIN) + " " + args + " 2>" + err_path.string();
    FILE* pipe = popen(cmd.c_str(), "r");
    std::string out;
    std::array<char, 4096> buf;
    size_t n;
    while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) out.append(buf.data(), n);
    const int status = pclose(pipe);
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out, ReadAll(err_path)};
  }

  fs::path dir_;
  std::string policy_;
};

TEST_F(PlayTest, PrintsTheExactHeaderAndOneRowPerStep) {
  const Result r = Run("play --policy " + policy_ + " --target 162 72 307 --steps 7");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::vector<std::string> lines = Lines(r.out);
  ASSERT_EQ(lines.size(), 8u) << r.out;
  EXPECT_EQ(lines[0], kHeader);
  for (int s = 1; s <= 7; ++s) {
    const std::vector<double> f = Fields(lines[s]);
    ASSERT_EQ(f.size(), 20u) << lines[s];
    EXPECT_EQ(f[0], s);
    // Ideal actuation: the commands are the lengths.
    for (int k = 1; k <= 6; ++k) EXPECT_EQ(f[13 + k], f[k]);
    EXPECT_EQ(f[10], 162);
    EXPECT_EQ(f[11], 72);
    EXPECT_EQ(f[12], 307);
    for (int k = 1; k <= 6; ++k) {
      EXPECT_GE(f[k], 120);
      EXPECT_LE(f[k], 200);
    }
  }
  EXPECT_NE(r.err.find("final_error_mm="), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("steady_state_error_mm="), std::string::npos) << r.err;
}

TEST_F(PlayTest, DefaultsToTwoHundredStepsAndWritesOutFile) {
  const fs::path csv = dir_ / "schedule.csv";
  const Result r = Run("play --policy " + policy_ + " --target -91 147 311 --out " + csv.string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out, "");
  const std::vector<std::string> lines = Lines(ReadAll(csv));
  ASSERT_EQ(lines.size(), 201u);
  EXPECT_EQ(lines[0], kHeader);
  EXPECT_EQ(lines.back().rfind("200,", 0), 0u);
}

TEST_F(PlayTest, RejectsMissingOrGarbagePolicyFilesWithExitOne) {
  const std::string missing = (dir_ / "nope.pb").string();
  const Result a = Run("play --policy " + missing + " --target 162 72 307");
  EXPECT_EQ(a.code, 1);
  EXPECT_NE(a.err.find("--policy"), std::string::npos) << a.err;
  EXPECT_NE(a.err.find(missing), std::string::npos) << a.err;
  EXPECT_EQ(a.out, "");

  const fs::path garbage = dir_ / "garbage.pb";
  WriteAll(garbage, "this is not a policy file\n");
  const Result b = Run("play --policy " + garbage.string() + " --target 162 72 307");
  EXPECT_EQ(b.code, 1);
  EXPECT_NE(b.err.find("policy file"), std::string::npos) << b.err;
  EXPECT_EQ(b.out, "");
}

// The probe: `play --policy /dev/zero` read until bad_alloc. Devices, folders
// and FIFOs are refused before any read, and so is a policy with a 1e308 mm connector.
TEST_F(PlayTest, RejectsDevicesAndAbsurdGeometryWithAClearError) {
  for (const std::string& path : {std::string("/dev/zero"), dir_.string()}) {
    const Result r = Run("play --policy " + path + " --target 162 72 307");
    EXPECT_EQ(r.code, 1) << path;
    EXPECT_NE(r.err.find("not a regular file"), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("bad_alloc"), std::string::npos) << r.err;
  }
  const Result traj = Run("play --policy " + policy_ + " --trajectory-file /dev/zero");
  EXPECT_EQ(traj.code, 2) << traj.err;
  EXPECT_NE(traj.err.find("not a regular file"), std::string::npos) << traj.err;

  auto loaded = policy::LoadPolicyFile(policy_);
  ASSERT_TRUE(loaded.ok()) << loaded.error().message();
  proto::PolicyFile file = loaded->file;
  file.mutable_environment()->mutable_arm()->set_connector_mm(1e308);
  const std::string huge = (dir_ / "huge_connector.pb").string();
  const util::Status saved = policy::SavePolicyFile(huge, file);
  ASSERT_TRUE(saved.ok()) << saved.error().message();
  const Result g = Run("play --policy " + huge + " --target 162 72 307");
  EXPECT_EQ(g.code, 1);
  EXPECT_NE(g.err.find("arm.connector_mm"), std::string::npos) << g.err;
}

TEST_F(PlayTest, RejectsBadTrajectoryFilesNamingTheLine) {
  struct Case {
    std::string contents;
    std::string expect;  // in the message
  };
  const std::vector<Case> cases = {
      {"step,x,y,z\n0,60,60,325\n10,70,60\n", ":3: expected 4 comma-separated values"},
      {"step,x,y,z\n0,60,60,325\n10,70,60,325\n10,80,60,325\n", ":4: steps must increase"},
      {"step,x,y,z\n0,60,60,325\n# comment\n\n5,abc,60,325\n", ":5: x 'abc' is not a finite"},
      {"step,x,y,z\n3,60,60,325\n", ":2: the first point must be at step 0"},
      {"time,x,y,z\n0,60,60,325\n", ":1: expected the header 'step,x,y,z'"},
      {"step,x,y,z\n0.5,60,60,325\n", ":2: step '0.5' is not an integer"},
      {"step,x,y,z\n", ":1: no points after the header"},
      {"", ":1: empty file"},
  };
  for (size_t i = 0; i < cases.size(); ++i) {
    const fs::path file = dir_ / ("bad" + std::to_string(i) + ".csv");
    WriteAll(file, cases[i].contents);
    const Result r = Run("play --policy " + policy_ + " --trajectory-file " + file.string());
    EXPECT_EQ(r.code, 2) << "case " << i << ": " << r.err;
    EXPECT_NE(r.err.find(file.string() + cases[i].expect), std::string::npos)
        << "case " << i << ": " << r.err;
    EXPECT_EQ(r.out, "") << "case " << i;
  }
  const Result missing =
      Run("play --policy " + policy_ + " --trajectory-file " + (dir_ / "none.csv").string());
  EXPECT_EQ(missing.code, 2);
  EXPECT_NE(missing.err.find("--trajectory-file"), std::string::npos) << missing.err;
}

TEST_F(PlayTest, TracksAGoodTrajectoryFileWithTheSettlePeriod) {
  const fs::path file = dir_ / "points.csv";
  WriteAll(file, "step,x,y,z\r\n0,60,60,325\r\n10,70,60,325\r\n20, 70, 70, 320\r\n");
  const Result r = Run("play --baseline --trajectory-file " + file.string() + " --settle 40");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::vector<std::string> lines = Lines(r.out);
  ASSERT_EQ(lines.size(), 1u + 40 + 21);
  EXPECT_EQ(lines[0], kHeader);
  const std::vector<double> last = Fields(lines.back());
  EXPECT_EQ(last[10], 70);
  EXPECT_EQ(last[11], 70);
  EXPECT_EQ(last[12], 320);
  EXPECT_NE(r.err.find("mean_tracking_error_mm="), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("max_tracking_error_mm="), std::string::npos) << r.err;
}

TEST_F(PlayTest, StartsFromGivenLengthsAndRepeatedPointsHoldATarget) {
  const fs::path file = dir_ / "sequence.csv";
  WriteAll(file, "step,x,y,z\n0,162,72,307\n100,162,72,307\n101,-91,147,311\n200,-91,147,311\n");
  const Result r = Run("play --baseline --trajectory-file " + file.string() +
                       " --settle 0 --start 150 170 160 165 160 155");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::vector<std::string> lines = Lines(r.out);
  ASSERT_EQ(lines.size(), 1u + 201);
  // Step 1 is one action (at most 1 mm per chamber) from the start, not from 160 mm.
  const std::vector<double> first = Fields(lines[1]);
  const double start[6] = {150, 170, 160, 165, 160, 155};
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(first[1 + k], start[k], 1.0 + 1e-9) << k;
  // Held: the first target is reached and held through step 100, then the second.
  EXPECT_LT(Fields(lines[100])[13], 1e-3);
  EXPECT_EQ(Fields(lines[100])[10], 162);
  EXPECT_EQ(Fields(lines[102])[10], -91);
  EXPECT_LT(Fields(lines.back())[13], 1e-3);
  const Result bad = Run("play --baseline --target 0 0 340 --start 150 170 160 165 160 250");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("--start: length 6"), std::string::npos) << bad.err;
}

// On an arm with actuation dynamics the schedule's commands differ from the lengths the
// model predicts, and the compensator holds the target far closer than the quasi-static
// baseline.
TEST_F(PlayTest, OnAnActuatedArmTheCompensatorBeatsTheQuasiStaticBaseline) {
  const std::string arm =
      " --actuation.dead_time_steps 2 --actuation.lag_steps 5.5 --actuation.hysteresis_mm 1.2"
      " --actuation.map_gain 1.04 --actuation.max_command_step_mm 4 --target 162 72 307";
  double final_error[2];
  for (int which = 0; which < 2; ++which) {
    const Result r =
        Run(std::string("play ") + (which == 0 ? "--baseline" : "--compensator") + arm);
    ASSERT_EQ(r.code, 0) << r.err;
    const std::vector<std::string> lines = Lines(r.out);
    ASSERT_EQ(lines.size(), 201u);
    const std::vector<double> last = Fields(lines.back());
    ASSERT_EQ(last.size(), 20u);
    final_error[which] = last[13];
    double largest_gap = 0;
    for (int k = 1; k <= 6; ++k)
      largest_gap = std::max(largest_gap, std::abs(last[13 + k] - last[k]));
    EXPECT_GT(largest_gap, 0.1) << "commands equal lengths on an actuated arm";
    EXPECT_NE(r.err.find(which == 0 ? "IK baseline" : "compensator"), std::string::npos) << r.err;
  }
  EXPECT_LT(final_error[1], 0.5);
  EXPECT_GT(final_error[0], 3 * final_error[1]) << final_error[0] << " vs " << final_error[1];
}

TEST_F(PlayTest, BaselineReachesThePaperTarget) {
  const Result r = Run("play --baseline --target 162 72 307");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::vector<std::string> lines = Lines(r.out);
  ASSERT_EQ(lines.size(), 201u);
  const std::vector<double> last = Fields(lines.back());
  ASSERT_EQ(last.size(), 20u);
  EXPECT_LT(last[13], 0.1);
  const double dx = last[7] - 162, dy = last[8] - 72, dz = last[9] - 307;
  EXPECT_LT(std::sqrt(dx * dx + dy * dy + dz * dz), 0.1);
  EXPECT_NE(r.err.find("IK baseline"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("success=yes"), std::string::npos) << r.err;
}

TEST_F(PlayTest, NamedTrajectoryAndPlotFile) {
  const fs::path svg = dir_ / "line.svg";
  const Result r = Run("play --policy " + policy_ +
                       " --trajectory paper_line_1 --speed 1 --settle 10 --plot " + svg.string());
  ASSERT_EQ(r.code, 0) << r.err;
  // The line (30,80,339) -> (100,170,310) is 117.8 mm long: 118 points at 1 mm/step plus
  // the start and the settle period.
  const std::vector<std::string> lines = Lines(r.out);
  EXPECT_GT(lines.size(), 120u);
  EXPECT_LT(lines.size(), 135u);
  ASSERT_TRUE(fs::exists(svg));
  const std::string contents = ReadAll(svg);
  EXPECT_EQ(contents.rfind("<?xml", 0), 0u);
  EXPECT_NE(contents.find("<svg xmlns=\"http://www.w3.org/2000/svg\""), std::string::npos);
  EXPECT_NE(contents.find("<polyline"), std::string::npos);
  EXPECT_NE(contents.find("Tip error"), std::string::npos);
  EXPECT_NE(contents.find("</svg>"), std::string::npos);
}

TEST_F(PlayTest, RowsAreASchedulePhysicalArmCanReplay) {
  // The lengths of a row put the model's tip where the row says (fk agrees).
  const Result r = Run("play --policy " + policy_ + " --target 100 50 320 --steps 30");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::vector<std::string> lines = Lines(r.out);
  ASSERT_EQ(lines.size(), 31u);
  const std::vector<double> last = Fields(lines.back());
  std::string lengths;
  for (int k = 1; k <= 6; ++k) {
    lengths += ' ';  // two appends: GCC 12 warns (-Wrestrict) falsely on " " + x
    lengths += std::to_string(last[k]);
  }
  const Result fk = Run("fk" + lengths);
  ASSERT_EQ(fk.code, 0) << fk.err;
  double x = 0, y = 0, z = 0;
  ASSERT_EQ(std::sscanf(fk.out.c_str(), "tip_mm=%lf %lf %lf", &x, &y, &z), 3) << fk.out;
  EXPECT_NEAR(x, last[7], 0.01);
  EXPECT_NEAR(y, last[8], 0.01);
  EXPECT_NEAR(z, last[9], 0.01);
  const double dx = last[7] - last[10], dy = last[8] - last[11], dz = last[9] - last[12];
  EXPECT_NEAR(std::sqrt(dx * dx + dy * dy + dz * dz), last[13], 1e-3);
}

TEST_F(PlayTest, UnwritableOutputsExitOne) {
  const std::string nowhere = (dir_ / "missing" / "x").string();
  EXPECT_EQ(Run("play --baseline --target 162 72 307 --steps 3 --out " + nowhere).code, 1);
  const Result plot = Run("play --baseline --target 162 72 307 --steps 3 --plot " + nowhere);
  EXPECT_EQ(plot.code, 1);
  EXPECT_NE(plot.err.find("--plot"), std::string::npos) << plot.err;
}

TEST_F(PlayTest, UsageErrorsExitTwo) {
  EXPECT_EQ(Run("play --help").code, 0);
  EXPECT_EQ(Run("play --policy " + policy_).code, 2);  // no task
  EXPECT_EQ(Run("play --target 162 72 307").code, 2);  // neither policy nor baseline
  EXPECT_EQ(Run("play --baseline --target 162 72").code, 2);
  EXPECT_EQ(Run("play --baseline --target 162 72 307 --trajectory circle").code, 2);
  const Result unknown = Run("play --baseline --trajectory zigzag");
  EXPECT_EQ(unknown.code, 2);
  EXPECT_NE(unknown.err.find("paper_line_1"), std::string::npos) << unknown.err;
  EXPECT_EQ(Run("play --baseline --target 162 72 307 --steps 0").code, 2);
  EXPECT_EQ(Run("play --baseline --trajectory circle --speed 0").code, 2);
  EXPECT_EQ(Run("play --baseline --target 162 72 307 --frobnicate").code, 2);
}

// The last row's lengths as fk arguments, and its tip.
std::string LastLengths(const std::string& csv, std::vector<double>* tip) {
  const std::vector<double> last = Fields(Lines(csv).back());
  std::string lengths;
  for (int k = 1; k <= 6; ++k) {
    lengths += ' ';
    lengths += std::to_string(last[k]);
  }
  *tip = {last[7], last[8], last[9]};
  return lengths;
}

double Distance(const std::string& fk_out, const std::vector<double>& tip) {
  double x = 0, y = 0, z = 0;
  if (std::sscanf(fk_out.c_str(), "tip_mm=%lf %lf %lf", &x, &y, &z) != 3) return -1;
  return std::sqrt((x - tip[0]) * (x - tip[0]) + (y - tip[1]) * (y - tip[1]) +
                   (z - tip[2]) * (z - tip[2]));
}

// A calibrated arm (what `softarm calibrate --out` writes): the baseline runs on it, so
// its schedule differs from the default arm's and fk on the same arm reproduces its tips.
TEST_F(PlayTest, BaselineRunsOnTheConfiguredArm) {
  const fs::path conf = dir_ / "arm.conf";
  WriteAll(conf,
           "# fitted\n"
           "arm.chamber_radius_mm = 21\n"
           "arm.connector_mm = 19\n"
           "arm.length_offset_mm = 0.4,-0.3,0.5,-0.5,0.2,-0.1\n"
           "arm.base_position_mm = 3,-2.5,4\n");
  const std::string task = "play --baseline --target 162 72 307 --steps 40";
  const Result nominal = Run(task);
  ASSERT_EQ(nominal.code, 0) << nominal.err;
  const Result calibrated = Run(task + " --config " + conf.string());
  ASSERT_EQ(calibrated.code, 0) << calibrated.err;
  ASSERT_EQ(Lines(calibrated.out).size(), 41u);
  EXPECT_NE(calibrated.out, nominal.out);
  std::vector<double> tip;
  const std::string lengths = LastLengths(calibrated.out, &tip);
  const Result on_conf = Run("fk" + lengths + " --config " + conf.string());
  ASSERT_EQ(on_conf.code, 0) << on_conf.err;
  ASSERT_EQ(on_conf.out.rfind("tip_mm=", 0), 0u) << on_conf.out;
  EXPECT_LT(Distance(on_conf.out, tip), 0.01) << on_conf.out;
  // The same lengths on the default arm put the tip elsewhere: the rows are the config's.
  const Result on_default = Run("fk" + lengths);
  ASSERT_EQ(on_default.code, 0) << on_default.err;
  ASSERT_EQ(on_default.out.rfind("tip_mm=", 0), 0u) << on_default.out;
  EXPECT_GT(Distance(on_default.out, tip), 1.0) << on_default.out;
  // An arm.* flag is the same arm as the file's key.
  WriteAll(dir_ / "connector.conf", "arm.connector_mm = 19\n");
  const Result flag = Run(task + " --arm.connector_mm 19");
  ASSERT_EQ(flag.code, 0) << flag.err;
  EXPECT_NE(flag.out, nominal.out);
  EXPECT_EQ(flag.out, Run(task + " --config " + (dir_ / "connector.conf").string()).out);
}

TEST_F(PlayTest, BadConfigFilesAreUsageErrorsNamingTheKey) {
  const std::string task = "play --baseline --target 162 72 307 --steps 3 --config ";
  WriteAll(dir_ / "negative.conf", "arm.chamber_radius_mm = -1\n");
  const Result negative = Run(task + (dir_ / "negative.conf").string());
  EXPECT_EQ(negative.code, 2);
  EXPECT_NE(negative.err.find("arm.chamber_radius_mm"), std::string::npos) << negative.err;
  EXPECT_EQ(negative.out, "");
  WriteAll(dir_ / "typo.conf", "arm.conector_mm = 19\n");
  const Result typo = Run(task + (dir_ / "typo.conf").string());
  EXPECT_EQ(typo.code, 2);
  EXPECT_NE(typo.err.find("arm.conector_mm"), std::string::npos) << typo.err;
  const Result missing = Run(task + (dir_ / "none.conf").string());
  EXPECT_EQ(missing.code, 2);
  EXPECT_NE(missing.err.find("none.conf"), std::string::npos) << missing.err;
  EXPECT_EQ(Run("play --baseline --target 162 72 307 --steps 3 --arm.connector_mm -5").code, 2);
}

// A policy runs on the arm it was trained for: --config naming that arm is accepted,
// another arm is refused (exit 2, naming the key) by every command that runs a policy.
TEST_F(PlayTest, APolicyRunsOnlyOnItsOwnArm) {
  WriteAll(dir_ / "same.conf", "arm.connector_mm = 20\n");  // the policy's (default) arm
  const Result same = Run("play --policy " + policy_ + " --target 162 72 307 --steps 5 --config " +
                          (dir_ / "same.conf").string());
  EXPECT_EQ(same.code, 0) << same.err;
  EXPECT_EQ(same.out, Run("play --policy " + policy_ + " --target 162 72 307 --steps 5").out);

  const fs::path other = dir_ / "other.conf";
  WriteAll(other, "arm.connector_mm = 19\n");
  for (const std::string& args :
       {"play --policy " + policy_ + " --target 162 72 307 --steps 5 --config " + other.string(),
        "play --policy " + policy_ + " --baseline --target 162 72 307 --config " + other.string(),
        "play --policy " + policy_ + " --target 162 72 307 --arm.connector_mm 19",
        "plot-eval --policy " + policy_ + " --out-dir " + (dir_ / "eval").string() + " --config " +
            other.string(),
        "calibrate --evaluate --plant " + other.string() + " --policy " + policy_ + " --config " +
            other.string()}) {
    const Result r = Run(args);
    EXPECT_EQ(r.code, 2) << args << ": " << r.err;
    EXPECT_NE(r.err.find("arm.connector_mm = 19 vs 20"), std::string::npos)
        << args << ": " << r.err;
    EXPECT_EQ(r.out, "") << args;
  }
  EXPECT_FALSE(fs::exists(dir_ / "eval" / "summary.md"));
  const fs::path run = dir_ / "run";
  fs::create_directories(run);
  fs::copy_file(policy_, run / "best_policy.pb");
  const Result report = Run("report --run r=" + run.string() + " --out-dir " +
                            (dir_ / "report").string() + " --config " + other.string());
  EXPECT_EQ(report.code, 2) << report.err;
  EXPECT_NE(report.err.find("--run r: the arm given by --config " + other.string()),
            std::string::npos)
      << report.err;
  EXPECT_NE(report.err.find("arm.connector_mm = 19 vs 20"), std::string::npos) << report.err;
  EXPECT_FALSE(fs::exists(dir_ / "report" / "results.md"));
}

TEST_F(PlayTest, PlotEvalWritesFiguresAndSummary) {
  const fs::path out = dir_ / "eval";
  const Result r = Run("plot-eval --policy " + policy_ + " --out-dir " + out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* name :
       {"position_paper_a.svg", "position_paper_b.svg", "tracking_paper_line_1.svg",
        "tracking_paper_line_2.svg", "tracking_circle.svg", "tracking_helix.svg"}) {
    ASSERT_TRUE(fs::exists(out / name)) << name;
    EXPECT_EQ(ReadAll(out / name).rfind("<?xml", 0), 0u) << name;
  }
  const std::string summary = ReadAll(out / "summary.md");
  EXPECT_NE(summary.find("| controller | held-out success |"), std::string::npos) << summary;
  EXPECT_NE(summary.find("| policy |"), std::string::npos);
  EXPECT_NE(summary.find("| IK baseline | 100.0% |"), std::string::npos) << summary;
  EXPECT_NE(summary.find("softarm plot-eval --policy " + policy_), std::string::npos);
  EXPECT_FALSE(fs::exists(out / "robustness.md"));

  const Result robust =
      Run("plot-eval --policy " + policy_ + " --out-dir " + out.string() + " --robustness");
  ASSERT_EQ(robust.code, 0) << robust.err;
  const std::string table = ReadAll(out / "robustness.md");
  // The training model plus 4 parameters x 4 factors.
  size_t rows = 0;
  for (const std::string& line : Lines(table)) {
    rows += line.rfind("| chamber_radius_mm |", 0) == 0 || line.rfind("| connector_mm |", 0) == 0 ||
            line.rfind("| min_length_mm |", 0) == 0 || line.rfind("| max_length_mm |", 0) == 0;
  }
  EXPECT_EQ(rows, 16u) << table;
  EXPECT_NE(table.find("| (training arm) | 1.00 | - |"), std::string::npos) << table;
  EXPECT_NE(table.find("open loop"), std::string::npos) << table;
  EXPECT_NE(table.find("| chamber_radius_mm | 0.90 | 18.00 |"), std::string::npos) << table;
  EXPECT_NE(table.find("| max_length_mm | 1.10 | 220.00 |"), std::string::npos) << table;
  EXPECT_EQ(table.find("invalid arm"), std::string::npos) << table;

  const Result missing =
      Run("plot-eval --policy " + (dir_ / "nope.pb").string() + " --out-dir " + out.string());
  EXPECT_EQ(missing.code, 1);
  EXPECT_EQ(Run("plot-eval --policy " + policy_).code, 2);
}

// A finished run as `softarm train` leaves it: best policy, metrics log, configuration.
void WriteRunDir(const fs::path& run, const std::string& policy) {
  fs::create_directories(run);
  fs::copy_file(policy, run / "best_policy.pb", fs::copy_options::overwrite_existing);
  const long long t0 = 1'700'000'000'000'000'000LL;
  std::string log;
  auto at = [&](double s) { return std::to_string(t0 + static_cast<long long>(s * 1e9)); };
  for (const char* w : {"worker-0", "worker-1"}) {
    log += std::string("{\"type\":\"metrics\",\"source\":\"") + w +
           "\",\"role\":\"worker\",\"time_ns\":" + at(0) +
           ",\"seq\":1,\"counters\":{\"env_steps\":1000},\"gauges\":{}}\n";
    log += std::string("{\"type\":\"metrics\",\"source\":\"") + w +
           "\",\"role\":\"worker\",\"time_ns\":" + at(9) +
           ",\"seq\":2,\"counters\":{\"env_steps\":1234},\"gauges\":{}}\n";
  }
  log += "{\"type\":\"metrics\",\"source\":\"learner\",\"role\":\"learner\",\"time_ns\":" + at(10) +
         ",\"seq\":3,\"counters\":{\"updates\":777},\"gauges\":{}}\n";
  auto report = [&](double s, double success, double ss_max, double track_max, bool bars) {
    return "{\"type\":\"eval_report\",\"policy_version\":5,\"baseline\":false,\"time_ns\":" +
           at(s) + ",\"updates\":100,\"env_steps\":2000,\"score\":1,\"position_success_rate\":" +
           std::to_string(success) +
           ",\"steady_state_mean_mm\":0.5,\"steady_state_p95_mm\":0.5,\"steady_state_max_mm\":" +
           std::to_string(ss_max) +
           ",\"tracking_mean_mm\":1,\"tracking_max_mm\":" + std::to_string(track_max) +
           ",\"mean_steps_to_reach\":20,\"meets_paper_bars\":" + (bars ? "true" : "false") +
           ",\"is_best\":true}\n";
  };
  log +=
      report(2, 0.5, 9, 9, false) + report(4, 1.0, 2.5, 4, true) + report(6, 1.0, 0.8, 1.5, true);
  WriteAll(run / "metrics.jsonl", log);
  WriteAll(run / "config.txt", "preset = default\nenv.hold = true\n");
}

std::string Value(const std::string& key_values, const std::string& key) {
  for (const std::string& line : Lines(key_values)) {
    if (line.rfind(key + "=", 0) == 0) return line.substr(key.size() + 1);
  }
  return "(missing " + key + ")";
}

TEST_F(PlayTest, ReportComparesRunsWithTheBaseline) {
  const fs::path run = dir_ / "runs" / "tiny";
  WriteRunDir(run, policy_);
  const fs::path out = dir_ / "report";
  const Result r = Run("report --run tiny=" + run.string() + " --run copy=" + run.string() +
                       " --out-dir " + out.string() + " --speeds 0.5,8");
  ASSERT_EQ(r.code, 0) << r.err;
  // The run table, from the metrics log.
  EXPECT_EQ(Value(r.out, "tiny.wall_s"), "10") << r.out;
  EXPECT_EQ(Value(r.out, "tiny.env_steps"), "2468");
  EXPECT_EQ(Value(r.out, "tiny.updates"), "777");
  EXPECT_EQ(Value(r.out, "tiny.time_to_paper_bars_s"), "4");
  EXPECT_EQ(Value(r.out, "tiny.time_to_precision_goal_s"), "6");
  // The baseline holds every held-out target; a barely initialised actor holds none.
  EXPECT_EQ(Value(r.out, "IK_baseline.heldout_success"), "1.000");
  EXPECT_EQ(Value(r.out, "IK_baseline.meets_paper_bars"), "true");
  EXPECT_EQ(Value(r.out, "tiny.heldout_success"), "0.000");
  EXPECT_EQ(Value(r.out, "tiny.steady_mean_mm"), Value(r.out, "copy.steady_mean_mm"));
  // A faster target needs faster chambers, and the baseline falls behind.
  EXPECT_GT(std::stod(Value(r.out, "sweep.speed_8.00.needed_rate")),
            std::stod(Value(r.out, "sweep.speed_0.50.needed_rate")));
  EXPECT_GT(std::stod(Value(r.out, "sweep.speed_8.00.IK_baseline.mean_mm")),
            std::stod(Value(r.out, "sweep.speed_0.50.IK_baseline.mean_mm")));
  // Open loop, a wrong connector moves the baseline's tip off the targets it holds.
  EXPECT_EQ(Value(r.out, "robustness.training_x1.00.ik_open_steady_mean_mm"), "0.000");
  EXPECT_GT(std::stod(Value(r.out, "robustness.connector_mm_x1.10.ik_open_steady_mean_mm")), 0.5);

  const std::string md = ReadAll(out / "results.md");
  EXPECT_NE(md.find("| IK baseline | 100.0% | 100.0% |"), std::string::npos) << md;
  EXPECT_NE(md.find("| tiny | default | true | 10 | 2468 | 777 | 3 | 4 | 6 |"), std::string::npos)
      << md;
  EXPECT_NE(md.find("## Tracking speed sweep"), std::string::npos);
  EXPECT_NE(md.find("## Robustness to model mismatch"), std::string::npos);
  for (const char* name :
       {"position_paper_a.svg", "position_paper_b.svg", "tracking_paper_line_1.svg",
        "tracking_paper_line_2.svg", "training_curves.svg", "speed_sweep.svg"}) {
    ASSERT_TRUE(fs::exists(out / name)) << name;
    EXPECT_EQ(ReadAll(out / name).rfind("<?xml", 0), 0u) << name;
  }
}

TEST_F(PlayTest, ReportRejectsBadRunsWithTheRightExitCode) {
  const fs::path out = dir_ / "report";
  EXPECT_EQ(Run("report --out-dir " + out.string()).code, 2);
  EXPECT_EQ(Run("report --run nodir --out-dir " + out.string()).code, 2);
  EXPECT_EQ(
      Run("report --run a=" + dir_.string() + " --out-dir " + out.string() + " --speeds 1,-2").code,
      2);
  const Result missing =
      Run("report --run gone=" + (dir_ / "gone").string() + " --out-dir " + out.string());
  EXPECT_EQ(missing.code, 1);
  EXPECT_NE(missing.err.find("--run gone"), std::string::npos) << missing.err;
}

}  // namespace
}  // namespace softarm
