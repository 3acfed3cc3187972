// Runs the real `softarm` binary as a user would and checks its output and exit codes.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "libs/agent/trainer_settings.h"
#include "libs/nn/cpu_features.h"
#include "services/cli/cli_app.h"
#include "tests/support/shell.h"

namespace {

using Result = softarm::testing_support::ShellResult;

Result RunProgram(const std::string& cmd_line) {
  return softarm::testing_support::RunShell(cmd_line);
}

Result RunSoftarm(const std::string& args) {
  return RunProgram(std::string(SOFTARM_BIN) + " " + args);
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
  const Result bad = RunSoftarm("fk 160 160 160 160 160 160 --arm.chamber_radius_mm -1");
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
  const Result unknown = RunSoftarm("frobnicate");
  EXPECT_EQ(unknown.code, 2);
  EXPECT_NE(unknown.out.find("unknown command 'frobnicate'"), std::string::npos) << unknown.out;
  EXPECT_NE(RunSoftarm("bench frob").out.find("unknown command 'frob'"), std::string::npos);
  EXPECT_EQ(RunSoftarm("").code, 2);
}

TEST(CliTest, BenchEnvPrintsMachineReadableFigures) {
  const Result r = RunSoftarm("bench env --seconds 0.2 --rollout.num_envs 64");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("env_steps_per_s="), std::string::npos) << r.out;
}

TEST(CliTest, BenchEnvStepsTheConfiguredArm) {
  const std::string conf = testing::TempDir() + "/bench_arm_" + std::to_string(::getpid());
  std::ofstream(conf) << "arm.base_rotation_deg = 2,-1.5,3\n";
  const Result r =
      RunSoftarm("bench env --seconds 0.05 --rollout.num_envs 16 --no-pin --config " + conf);
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("env_steps_per_s="), std::string::npos) << r.out;
  std::ofstream(conf) << "arm.base_rotation_deg = 2,-1.5\n";  // three values expected
  const Result bad = RunSoftarm("bench env --seconds 0.05 --config " + conf);
  EXPECT_EQ(bad.code, 2) << bad.out;
  EXPECT_NE(bad.out.find("arm.base_rotation_deg"), std::string::npos) << bad.out;
  EXPECT_EQ(bad.out.find("env_steps_per_s="), std::string::npos) << bad.out;
  std::filesystem::remove(conf);
}

// Every command answers -h and --help with its usage and exit 0, and does no work: the
// run root given to train must not appear. The commands are the CLI's own command tree,
// so a new command is covered without being listed here.
TEST(CliConventionTest, EveryCommandAnswersHelpWithoutStartingWork) {
  const std::string root = testing::TempDir() + "/help_root_" + std::to_string(::getpid());
  const std::vector<std::string> commands = softarm::cli::CliApp().CommandPaths();
  // The walk reaches nested commands and the ones the old hand-kept list missed.
  for (const char* expected : {"train", "calibrate", "export", "security init", "bench peak"}) {
    EXPECT_NE(std::find(commands.begin(), commands.end(), expected), commands.end()) << expected;
  }
  for (const std::string& command : commands) {
    for (const char* flag : {"-h", "--help"}) {
      const Result r = RunSoftarm(command + " " + flag);
      EXPECT_EQ(r.code, 0) << command << " " << flag << ": " << r.out;
      EXPECT_NE(r.out.find("Usage: softarm " + command + " "), std::string::npos)
          << command << " " << flag << ": " << r.out;
    }
  }
  EXPECT_EQ(RunSoftarm("train --train.budget_seconds 5 -h --run.root " + root).code, 0);
  EXPECT_EQ(RunSoftarm("train-local --local.budget_env_steps 10 --help").code, 0);
  EXPECT_FALSE(std::filesystem::exists(root));
}

TEST(CliConventionTest, VersionComesFromTheProjectAndTheCommit) {
  const Result r = RunSoftarm("--version");
  EXPECT_EQ(r.code, 0);
  EXPECT_EQ(r.out.rfind("softarm ", 0), 0u) << r.out;
  EXPECT_NE(r.out.find("(git "), std::string::npos) << r.out;
}

TEST(CliConventionTest, StrayArgumentsAndUnknownFlagsAreUsageErrors) {
  const Result stray = RunSoftarm("config extra");
  EXPECT_EQ(stray.code, 2);
  EXPECT_NE(stray.out.find("unexpected argument 'extra'"), std::string::npos) << stray.out;
  const Result unknown = RunSoftarm("config --learner.batch_sz 4");
  EXPECT_EQ(unknown.code, 2);
  EXPECT_NE(unknown.out.find("did you mean --learner.batch_size"), std::string::npos)
      << unknown.out;
  EXPECT_EQ(RunSoftarm("fk 160 160 160 160 160 160 160").code, 2);
  EXPECT_EQ(RunSoftarm("bench env --envs 64").code, 2);  // the old spelling is gone
}

TEST(CliConfigTest, PrintsTheEffectiveConfigurationLoadableAgain) {
  const Result r = RunSoftarm("config --preset paper --learner.batch_size 128");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("preset = paper\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("learner.batch_size = 128\n"), std::string::npos);
  EXPECT_NE(r.out.find("learner.actor_hidden = 400,400,400,400\n"), std::string::npos);
  const std::string path = testing::TempDir() + "/effective_" + std::to_string(::getpid());
  std::ofstream(path) << r.out;
  const Result again = RunSoftarm("config --config " + path);
  EXPECT_EQ(again.code, 0);
  EXPECT_EQ(again.out, r.out);
  // Flags override the file.
  const Result over = RunSoftarm("config --config " + path + " --learner.batch_size=64");
  EXPECT_NE(over.out.find("learner.batch_size = 64\n"), std::string::npos);
  std::remove(path.c_str());
}

TEST(CliConfigTest, BadValuesExitTwoNamingTheKey) {
  const Result r = RunSoftarm("config --learner.lr_actor 1e300");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("learner.lr_actor"), std::string::npos) << r.out;
  const Result dir = RunSoftarm("config --config /tmp");
  EXPECT_EQ(dir.code, 2);
  EXPECT_NE(dir.out.find("not a regular file"), std::string::npos) << dir.out;
}

TEST(CliConfigTest, TrainRefusesABadRunIdBeforeCreatingAnything) {
  const std::string root = testing::TempDir() + "/bad_id_root_" + std::to_string(::getpid());
  for (const char* id : {"..", "../x", "a-b", "''"}) {
    const Result r = RunSoftarm(std::string("train --run.root ") + root + " --run.id " + id);
    EXPECT_EQ(r.code, 2) << id << ": " << r.out;
    EXPECT_NE(r.out.find("run.id"), std::string::npos) << r.out;
  }
  EXPECT_FALSE(std::filesystem::exists(root));
  EXPECT_FALSE(std::filesystem::exists(testing::TempDir() + "/x"));
}

// The probes of configurations that cannot run: each is refused at load, exit 2
// naming the key, before anything is written or started.
TEST(CliConfigTest, ConfigurationsThatCannotRunAreRefusedBeforeAnythingStarts) {
  const std::string root = testing::TempDir() + "/cannot_run_root_" + std::to_string(::getpid());
  const struct {
    const char* flags;
    const char* key;
  } probes[] = {
      {"--learner.batch_size 100000000", "learner.batch_size"},
      {"--learner.batch_size 4294967552", "learner.batch_size"},
      {"--learner.replay_capacity 1e11", "learner.replay_capacity"},
      {"--learner.replay_capacity 4000000000", "learner.replay_capacity"},
      {"--learner.actor_hidden 65536,65536", "learner.actor_hidden"},
      {"--learner.lr_actor 1e300", "learner.lr_actor"},
      {"--learner.gemm mkl", "learner.gemm"},
      {"--train.budget_seconds -1", "train.budget_seconds"},
      {"--transport.interface not_an_ip", "transport.interface"},
      {"--transport.interface 203.0.113.77", "transport.interface"},
      {"--config /tmp", "--config"},
  };
  for (const auto& p : probes) {
    const Result r =
        RunSoftarm(std::string("train --quiet --run.id probe --run.root ") + root + " " + p.flags);
    EXPECT_EQ(r.code, 2) << p.flags << ": " << r.out;
    EXPECT_NE(r.out.find(p.key), std::string::npos) << p.flags << ": " << r.out;
  }
  EXPECT_FALSE(std::filesystem::exists(root)) << "nothing may be written";
  // The same checks serve the services (a child never crash-loops on them).
  const std::string dir = std::filesystem::path(SOFTARM_BIN).parent_path().string();
  const Result learner = RunProgram(dir + "/softarm-learner --learner.actor_hidden 65536,65536");
  EXPECT_EQ(learner.code, 2) << learner.out;
  EXPECT_NE(learner.out.find("available"), std::string::npos) << learner.out;
}

// learner.precision bf16 needs AVX512_BF16: on a CPU without it, `train`, the learner
// service and `bench update` refuse it at load (exit 2, naming the key) before anything
// joins DDS or is written; the benchmark refuses it before it times anything.
TEST(CliConfigTest, Bf16PrecisionIsRefusedWithoutAvx512Bf16) {
  if (softarm::nn::CpuFeatures().avx512bf16) GTEST_SKIP() << "this CPU has AVX512_BF16";
  const std::string root = testing::TempDir() + "/bf16_root_" + std::to_string(::getpid());
  const Result train =
      RunSoftarm("train --quiet --run.id bf16 --run.root " + root + " --learner.precision bf16");
  EXPECT_EQ(train.code, 2) << train.out;
  EXPECT_NE(train.out.find("learner.precision"), std::string::npos) << train.out;
  EXPECT_NE(train.out.find("AVX512_BF16"), std::string::npos) << train.out;
  EXPECT_FALSE(std::filesystem::exists(root)) << "nothing may be written";
  const std::string dir = std::filesystem::path(SOFTARM_BIN).parent_path().string();
  const Result learner = RunProgram(dir + "/softarm-learner --learner.precision bf16");
  EXPECT_EQ(learner.code, 2) << learner.out;
  EXPECT_NE(learner.out.find("learner.precision"), std::string::npos) << learner.out;
  const Result bench = RunSoftarm("bench update --seconds 0.01 --learner.precision bf16");
  EXPECT_EQ(bench.code, 2) << bench.out;
  EXPECT_NE(bench.out.find("AVX512_BF16"), std::string::npos) << bench.out;
  const Result fp32 = RunSoftarm("config --learner.precision fp32");
  EXPECT_EQ(fp32.code, 0) << fp32.out;
  EXPECT_NE(fp32.out.find("learner.precision = fp32"), std::string::npos) << fp32.out;
}

// The benchmark times the update `softarm train --preset default` runs: that preset's
// observation size and anchored actor, which the learner's own preset does not carry.
TEST(CliBenchTest, BenchUpdateTimesTheLearnerThatTrainBuilds) {
  const std::optional<softarm::agent::TrainerSettings> trainer =
      softarm::agent::TrainerPreset("default");
  ASSERT_TRUE(trainer.has_value());
  const Result bench = RunSoftarm(
      "bench update --preset default --seconds 0.05 --learner.batch_size 32 --peak-seconds 0");
  ASSERT_EQ(bench.code, 0) << bench.out;
  EXPECT_NE(bench.out.find("\nobs_dim=" + std::to_string(trainer->learner.obs_dim) + "\n"),
            std::string::npos)
      << bench.out;
  EXPECT_NE(bench.out.find("\nactor_anchor=1\n"), std::string::npos) << bench.out;
  EXPECT_NE(bench.out.find("\nbatch=32\n"), std::string::npos) << bench.out;
}

TEST(CliConfigTest, ServicesShareTheConventionAndExitTwoOnBadConfiguration) {
  const std::string dir = std::filesystem::path(SOFTARM_BIN).parent_path().string();
  for (const char* service : {"softarm-learner", "softarm-worker", "softarm-evaluator"}) {
    const std::string bin = dir + "/" + service;
    EXPECT_EQ(RunProgram(bin + " --help").code, 0) << service;
    const Result version = RunProgram(bin + " --version");
    EXPECT_EQ(version.code, 0) << service;
    EXPECT_EQ(version.out.rfind(std::string(service) + " ", 0), 0u) << version.out;
    const Result bad = RunProgram(bin + " --learner.batch_size 0");
    EXPECT_EQ(bad.code, 2) << service << ": " << bad.out;
    EXPECT_NE(bad.out.find("learner.batch_size"), std::string::npos) << bad.out;
    EXPECT_EQ(RunProgram(bin + " stray").code, 2) << service;
  }
}

TEST(CliConfigTest, LearnerThreadsAndEvaluatorDutyOutOfRangeExitTwoNamingTheKey) {
  const std::string dir = std::filesystem::path(SOFTARM_BIN).parent_path().string();
  const struct {
    const char* flag;
    const char* key;
  } bad[] = {{"--learner.threads 0", "learner.threads"},
             {"--learner.threads 17", "learner.threads"},
             {"--evaluator.max_duty 0", "evaluator.max_duty"},
             {"--evaluator.max_duty 1e-300", "evaluator.max_duty"},
             {"--evaluator.max_duty 1.5", "evaluator.max_duty"},
             {"--env.reward.bound_margin_mm -1", "env.reward.bound_margin_mm"}};
  for (const auto& b : bad) {
    const Result r = RunProgram(dir + "/softarm-learner " + b.flag);
    EXPECT_EQ(r.code, 2) << b.flag << ": " << r.out;
    EXPECT_NE(r.out.find(b.key), std::string::npos) << r.out;
  }
  // In range: the keys exist and print back.
  const Result ok =
      RunProgram(std::string(SOFTARM_BIN) + " config --learner.threads 2 --evaluator.max_duty 0.5");
  ASSERT_EQ(ok.code, 0) << ok.out;
  EXPECT_NE(ok.out.find("learner.threads = 2"), std::string::npos) << ok.out;
  EXPECT_NE(ok.out.find("evaluator.max_duty = 0.5"), std::string::npos) << ok.out;
}

// A careless operator: the teacher term without the workers' labels, or out of range.
// Every service refuses before it joins DDS; the default preset has both on.
TEST(CliConfigTest, TeacherCoeffWithoutTeacherActionsOrOutOfRangeExitsTwoNamingTheKey) {
  const std::string dir = std::filesystem::path(SOFTARM_BIN).parent_path().string();
  for (const char* program : {"/softarm-learner", "/softarm-worker", "/softarm-evaluator"}) {
    const Result r = RunProgram(dir + program + " --rollout.teacher_actions false");
    EXPECT_EQ(r.code, 2) << program << ": " << r.out;
    EXPECT_NE(r.out.find("learner.teacher_coeff"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("rollout.teacher_actions"), std::string::npos) << r.out;
  }
  for (const char* flag : {"--learner.teacher_coeff -1", "--learner.teacher_coeff 1e9",
                           "--learner.teacher_coeff nan"}) {
    const Result r = RunProgram(dir + "/softarm-learner " + flag);
    EXPECT_EQ(r.code, 2) << flag << ": " << r.out;
    EXPECT_NE(r.out.find("learner.teacher_coeff"), std::string::npos) << r.out;
  }
  const Result off =
      RunProgram(std::string(SOFTARM_BIN) +
                 " config --rollout.teacher_actions false --learner.teacher_coeff 0");
  ASSERT_EQ(off.code, 0) << off.out;
  EXPECT_NE(off.out.find("learner.teacher_coeff = 0"), std::string::npos) << off.out;
  const Result preset = RunProgram(std::string(SOFTARM_BIN) + " config");
  ASSERT_EQ(preset.code, 0) << preset.out;
  EXPECT_NE(preset.out.find("rollout.teacher_actions = true"), std::string::npos) << preset.out;
  EXPECT_NE(preset.out.find("learner.teacher_coeff = 1"), std::string::npos) << preset.out;
  const Result paper = RunProgram(std::string(SOFTARM_BIN) + " config --preset paper");
  ASSERT_EQ(paper.code, 0) << paper.out;
  EXPECT_NE(paper.out.find("rollout.teacher_actions = false"), std::string::npos) << paper.out;
}

}  // namespace
