// Runs the real `softarm` binary as a user would and checks its output and exit codes.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace {

struct Result {
  int code;
  std::string out;
};

Result RunSoftarm(const std::string& args) {
  const std::string cmd = std::string(SOFTARM_BIN) + " " + args + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) out.append(buf.data(), n);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

TEST(CliTest, FkPrintsTheStraightTip) {
  const Result r = RunSoftarm("fk 160 160 160 160 160 160");
  EXPECT_EQ(r.code, 0);
  EXPECT_EQ(r.out, "tip_mm=0.000 0.000 340.000\n");
}

TEST(CliTest, FkRejectsBadInputWithUsageExitCode) {
  EXPECT_EQ(RunSoftarm("fk 160 160").code, 2);
  EXPECT_EQ(RunSoftarm("fk 160 160 160 160 160 abc").code, 2);
  EXPECT_EQ(RunSoftarm("fk 100 160 160 160 160 160").code, 2);  // below the chamber bound
  const Result bad = RunSoftarm("fk 160 160 160 160 160 160 --chamber-radius -1");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.out.find("arm.chamber_radius_mm"), std::string::npos);
}

TEST(CliTest, IkSolvesAPaperTargetAndFkConfirmsIt) {
  const Result r = RunSoftarm("ik 162 72 307");
  ASSERT_EQ(r.code, 0) << r.out;
  ASSERT_EQ(r.out.rfind("lengths_mm=", 0), 0u) << r.out;
  const std::string lengths = r.out.substr(11, r.out.find('\n') - 11);
  const Result fk = RunSoftarm("fk " + lengths);
  EXPECT_EQ(fk.code, 0);
  EXPECT_EQ(fk.out, "tip_mm=162.000 72.000 307.000\n");
}

TEST(CliTest, IkReportsUnreachableWithExitOne) {
  const Result r = RunSoftarm("ik 0 0 500");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("unreachable closest_distance_mm=80.000"), std::string::npos) << r.out;
}

TEST(CliTest, HelpAndUnknownCommands) {
  EXPECT_EQ(RunSoftarm("--help").code, 0);
  EXPECT_EQ(RunSoftarm("fk --help").code, 0);
  EXPECT_EQ(RunSoftarm("bench env --help").code, 0);
  EXPECT_EQ(RunSoftarm("frobnicate").code, 2);
  EXPECT_EQ(RunSoftarm("").code, 2);
}

TEST(CliTest, BenchEnvPrintsMachineReadableFigures) {
  const Result r = RunSoftarm("bench env --seconds 0.2 --envs 64");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("env_steps_per_s="), std::string::npos) << r.out;
}

}  // namespace
