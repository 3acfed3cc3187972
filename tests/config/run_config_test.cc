// The run configuration as every process loads it (services/common/run_config.h): each
// key declared once, presets that dump and load back, checks at load time.
#include "services/common/run_config.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <set>

namespace softarm::services {
namespace {

std::string LoadError(const std::vector<std::pair<std::string, std::string>>& flags) {
  try {
    LoadRunConfig("", FlagAssignments(flags));
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(RunConfigTest, EveryKeyIsDeclaredOnce) {
  std::set<std::string> names;
  for (const auto& key : RunConfigKeys().keys()) {
    EXPECT_TRUE(names.insert(key.name).second) << "declared twice: " << key.name;
    EXPECT_FALSE(key.help.empty()) << key.name;
  }
  EXPECT_GT(names.size(), 80u);
}

TEST(RunConfigTest, EveryPresetDumpsAndLoadsBackIdentically) {
  for (const std::string& preset : PresetNames()) {
    const std::string dump =
        DumpRunConfig(LoadRunConfig("", FlagAssignments({{"preset", preset}})));
    const std::string path =
        testing::TempDir() + "/preset_" + preset + std::to_string(::getpid()) + ".conf";
    std::ofstream(path) << dump;
    EXPECT_EQ(DumpRunConfig(LoadRunConfig(path, std::vector<config::Assignment>())), dump)
        << preset;
    std::remove(path.c_str());
  }
}

TEST(RunConfigTest, EveryKeyAcceptsTheTextItPrints) {
  const RunConfig base = LoadRunConfig("", std::vector<config::Assignment>());
  for (const auto& key : RunConfigKeys().keys()) {
    const std::string text = key.get(base);
    const RunConfig c = LoadRunConfig("", FlagAssignments({{key.name, text}}));
    EXPECT_EQ(key.get(c), text) << key.name;
  }
}

TEST(RunConfigTest, OneKeyIsOneValueInEveryProcess) {
  // The rollout's discount and n-step are the learner's, not values of their own.
  const RunConfig c =
      LoadRunConfig("", FlagAssignments({{"learner.gamma", "0.9"}, {"learner.n_step", "5"}}));
  EXPECT_FLOAT_EQ(c.trainer.rollout.gamma, 0.9f);
  EXPECT_EQ(c.trainer.rollout.n_step, 5);
  EXPECT_EQ(RunConfigKeys().Find("rollout.gamma"), nullptr);
}

TEST(RunConfigTest, RunIdIsCheckedWhenTheConfigurationLoads) {
  for (const char* id : {"..", "../x", "", "a-b", "a/b"}) {
    const std::string e = LoadError({{"run.id", id}});
    EXPECT_EQ(e.rfind("run.id: ", 0), 0u) << id << ": " << e;
  }
  EXPECT_EQ(LoadError({{"run.id", "good_id_1"}}), "");
}

TEST(RunConfigTest, ValuesThatCannotRunAreRefusedWithTheKey) {
  EXPECT_EQ(LoadError({{"learner.batch_size", "4294967552"}}).rfind("learner.batch_size: ", 0), 0u);
  EXPECT_EQ(LoadError({{"learner.batch_size", "100000000"}}).rfind("learner.batch_size: ", 0), 0u);
  EXPECT_EQ(LoadError({{"learner.lr_actor", "1e300"}}).rfind("learner.lr_actor: ", 0), 0u);
  EXPECT_EQ(LoadError({{"learner.actor_hidden", "65536,65537"}}).rfind("learner.actor_hidden", 0),
            0u);
  EXPECT_EQ(LoadError({{"train.budget_seconds", "-1"}}).rfind("train.budget_seconds: ", 0), 0u);
  EXPECT_EQ(LoadError({{"transport.dds", "zeromq"}}).rfind("transport.dds: ", 0), 0u);
  EXPECT_EQ(LoadError({{"log.level", "loud"}}).rfind("log.level: ", 0), 0u);
  const std::string cross =
      LoadError({{"env.task.whole_arm", "false"}, {"env.task.min_length_mm", "100"}});
  EXPECT_NE(cross.find("env.task.min_length_mm"), std::string::npos) << cross;
}

// Fast DDS Discovery Server (docs/operations.md "Several hosts"): Fast DDS only, so a
// Cyclone process or a mixed run given one is a configuration error naming the key.
TEST(RunConfigTest, DiscoveryServerIsFastDdsOnly) {
  const std::string server = "10.0.0.1:11811";
  EXPECT_EQ(LoadError({{"transport.dds", "fastdds"}, {"transport.discovery_server", server}}), "");
  const std::string cyclone =
      LoadError({{"transport.dds", "cyclonedds"}, {"transport.discovery_server", server}});
  EXPECT_EQ(cyclone.rfind("transport.discovery_server: ", 0), 0u) << cyclone;
  EXPECT_NE(cyclone.find("Cyclone DDS does not speak"), std::string::npos) << cyclone;
  const std::string mixed = LoadError({{"transport.dds", "fastdds"},
                                       {"train.worker_dds", "cyclonedds"},
                                       {"transport.discovery_server", server}});
  EXPECT_EQ(mixed.rfind("transport.discovery_server: ", 0), 0u) << mixed;
  EXPECT_NE(mixed.find("train.worker_dds"), std::string::npos) << mixed;
  for (const char* bad : {"10.0.0.1", "10.0.0.1:0", "10.0.0.1:65536", "host:11811", ":11811"}) {
    const std::string e =
        LoadError({{"transport.dds", "fastdds"}, {"transport.discovery_server", bad}});
    EXPECT_EQ(e.rfind("transport.discovery_server: ", 0), 0u) << bad << ": " << e;
  }
  const std::string both = LoadError({{"transport.dds", "fastdds"},
                                      {"transport.discovery_server", server},
                                      {"transport.peers", "10.0.0.2"}});
  EXPECT_EQ(both.rfind("transport.discovery_server: ", 0), 0u) << both;
}

TEST(RunConfigTest, UnknownKeysNameAKeyThatExists) {
  const std::string e = LoadError({{"learner.batchsize", "4"}});
  EXPECT_NE(e.find("did you mean 'learner.batch_size'"), std::string::npos) << e;
}

TEST(RunConfigTest, ADirectoryGivenAsConfigIsAnError) {
  EXPECT_THROW(LoadRunConfig(testing::TempDir(), std::vector<config::Assignment>()), ConfigError);
}

TEST(RunConfigTest, PresetAppliesFirstWhereverItStands) {
  const std::string path = testing::TempDir() + "/late_preset" + std::to_string(::getpid());
  std::ofstream(path) << "learner.batch_size = 64\npreset = paper\n";
  const RunConfig c = LoadRunConfig(path, std::vector<config::Assignment>());
  EXPECT_EQ(c.preset, "paper");
  EXPECT_EQ(c.trainer.learner.batch_size, 64);
  EXPECT_EQ(c.trainer.learner.actor_hidden, (std::vector<int>{400, 400, 400, 400}));
  std::remove(path.c_str());
}

TEST(RunConfigTest, SpdlogLevelIsTheDefaultAndFlagsOverrideIt) {
  ::setenv("SPDLOG_LEVEL", "debug", 1);
  EXPECT_EQ(LoadRunConfig("", std::vector<config::Assignment>()).log_level, "debug");
  EXPECT_EQ(LoadRunConfig("", FlagAssignments({{"log.level", "warn"}})).log_level, "warn");
  ::setenv("SPDLOG_LEVEL", "chatty", 1);
  EXPECT_NE(LoadError({}).find("log.level"), std::string::npos);
  ::unsetenv("SPDLOG_LEVEL");
}

TEST(RunConfigTest, HelpShowsEachPresetsDefault) {
  const std::string help = ConfigHelp();
  // The default preset's batch size and the paper's actor where it differs.
  EXPECT_NE(help.find("--learner.actor_hidden"), std::string::npos);
  EXPECT_NE(help.find("paper: 400,400,400,400"), std::string::npos) << help;
}

}  // namespace
}  // namespace softarm::services
