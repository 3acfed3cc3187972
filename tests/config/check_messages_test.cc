// Every validation message names keys a user can type: each check of the run's registry
// (services/common/run_config.h) and each settings struct's Validate() is made to fire,
// and every key-looking token of its message must be a registered key.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "libs/agent/trainer_settings.h"
#include "libs/config/loader.h"
#include "libs/env/env_settings.h"
#include "libs/rl/learner_settings.h"
#include "services/common/run_config.h"

namespace softarm::services {
namespace {

const std::set<std::string>& RegisteredKeys() {
  static const std::set<std::string> names = [] {
    std::set<std::string> n;
    for (const auto& key : RunConfigKeys().keys()) n.insert(key.name);
    return n;
  }();
  return names;
}

// Dotted lower-case words ("env.task.min_length_mm"); a first part of two or more
// characters, so that "e.g." is prose, not a key.
std::vector<std::string> KeyTokens(const std::string& message) {
  static const std::regex kToken("[a-z_][a-z0-9_]+(\\.[a-z0-9_]+)+");
  std::vector<std::string> tokens;
  for (auto it = std::sregex_iterator(message.begin(), message.end(), kToken);
       it != std::sregex_iterator(); ++it) {
    tokens.push_back(it->str());
  }
  return tokens;
}

// The tokens of `message` that are not registered keys.
std::vector<std::string> UnknownKeys(const std::string& message) {
  std::vector<std::string> unknown;
  for (const std::string& token : KeyTokens(message)) {
    if (!RegisteredKeys().contains(token)) unknown.push_back(token);
  }
  return unknown;
}

TEST(CheckMessagesTest, TheTokenPatternFindsKeysAndWrongNames) {
  EXPECT_EQ(KeyTokens("env.task.min_length_mm must be >= arm.min_length_mm (got 1.5), e.g. 2"),
            (std::vector<std::string>{"env.task.min_length_mm", "arm.min_length_mm"}));
  EXPECT_TRUE(UnknownKeys("env.task.min_length_mm must be >= arm.min_length_mm").empty());
  EXPECT_EQ(UnknownKeys("env.task_region.min_length_mm must be > 0"),
            (std::vector<std::string>{"env.task_region.min_length_mm"}));
}

struct Case {
  const char* name;
  std::function<void(RunConfig&)> spoil;
};

// Settings that break each cross-field rule (and a few per-field ones that only code can
// break: NaN, fields without a key). Applied to a preset, without Derive() afterwards.
std::vector<Case> Cases() {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  return {
      {"arm bends too far", [](RunConfig& c) { c.trainer.env.arm.chamber_radius_mm = 1; }},
      {"arm max <= min",
       [](RunConfig& c) { c.trainer.env.arm.max_length_mm = c.trainer.env.arm.min_length_mm; }},
      {"arm start outside", [](RunConfig& c) { c.trainer.env.arm.initial_length_mm = 1e4; }},
      {"arm offset", [](RunConfig& c) { c.trainer.env.arm.length_offset_mm[0] = 100; }},
      {"line + circle > 1",
       [](RunConfig& c) {
         c.trainer.env.motion.line_fraction = 0.8;
         c.trainer.env.motion.circle_fraction = 0.8;
       }},
      {"task min below arm",
       [](RunConfig& c) {
         c.trainer.env.task_region.whole_arm = false;
         c.trainer.env.task_region.min_length_mm = c.trainer.env.arm.min_length_mm - 10;
       }},
      {"task max above arm",
       [](RunConfig& c) {
         c.trainer.env.task_region.whole_arm = false;
         c.trainer.env.task_region.max_length_mm = c.trainer.env.arm.max_length_mm + 10;
       }},
      {"task max <= min",
       [](RunConfig& c) {
         c.trainer.env.task_region.whole_arm = false;
         c.trainer.env.task_region.min_length_mm = 170;
         c.trainer.env.task_region.max_length_mm = 170;
       }},
      {"layout without error",
       [](RunConfig& c) { c.trainer.env.observation.blocks = {env::ObsBlock::kPreviousAction}; }},
      {"layout repeated",
       [](RunConfig& c) {
         c.trainer.env.observation.blocks = {env::ObsBlock::kError, env::ObsBlock::kError};
       }},
      {"threshold NaN", [nan](RunConfig& c) { c.trainer.env.reward.success_threshold_mm = nan; }},
      {"success reward NaN", [nan](RunConfig& c) { c.trainer.env.reward.success_reward = nan; }},
      {"distance inf", [inf](RunConfig& c) { c.trainer.env.reward.distance_coeff = inf; }},
      {"start distance",
       [](RunConfig& c) { c.trainer.env.task_region.min_start_distance_mm = -1; }},
      {"error scale", [](RunConfig& c) { c.trainer.env.observation.error_scale = -1; }},
      {"max increment inf", [inf](RunConfig& c) { c.trainer.env.max_increment_mm = inf; }},
      {"obs_dim 0", [](RunConfig& c) { c.trainer.learner.obs_dim = 0; }},
      {"obs_dim stale", [](RunConfig& c) { c.trainer.learner.obs_dim = 5; }},
      {"anchor without mask",
       [](RunConfig& c) {
         c.trainer.learner.actor_anchor = true;
         c.trainer.learner.actor_anchor_keep.clear();
       }},
      {"action scale", [](RunConfig& c) { c.trainer.learner.action_scale = 0; }},
      {"noise clip", [](RunConfig& c) { c.trainer.learner.target_noise_clip = -1; }},
      {"ddpg with td3's fixes",
       [](RunConfig& c) {
         c.trainer.learner.algorithm = "ddpg";
         c.trainer.learner.twin_critics = true;
       }},
      {"unknown algorithm", [](RunConfig& c) { c.trainer.learner.algorithm = "sac"; }},
      {"replay too large",
       [](RunConfig& c) {
         c.trainer.learner.fit_replay_to_memory = false;
         c.trainer.learner.replay.capacity = 4'000'000'000;
       }},
      {"learner gamma", [](RunConfig& c) { c.trainer.learner.gamma = 2; }},
      {"learner gemm", [](RunConfig& c) { c.trainer.learner.gemm = "fast"; }},
      {"teacher without labels",
       [](RunConfig& c) {
         c.trainer.learner.teacher_coeff = 1;
         c.trainer.rollout.teacher_actions = false;
       }},
      {"rollout n_step", [](RunConfig& c) { c.trainer.rollout.n_step = 0; }},
      {"rollout gamma", [](RunConfig& c) { c.trainer.rollout.gamma = 0; }},
      {"noise sample time", [](RunConfig& c) { c.trainer.rollout.noise.sample_time = 0; }},
      {"rollout envs", [](RunConfig& c) { c.trainer.rollout.num_envs = 0; }},
      {"rollout her", [](RunConfig& c) { c.trainer.rollout.hindsight.relabels_per_step = 99; }},
      {"noise std", [](RunConfig& c) { c.trainer.rollout.noise.standard_deviation = -1; }},
      {"rate ratio", [](RunConfig& c) { c.trainer.rate_limiter.samples_per_insert = 0; }},
      {"rate min", [](RunConfig& c) { c.trainer.rate_limiter.min_size_to_sample = 0; }},
      {"rate buffer", [](RunConfig& c) { c.trainer.rate_limiter.error_buffer = 0; }},
      {"policy sync", [](RunConfig& c) { c.trainer.policy_sync_updates = 0; }},
      {"local budget", [](RunConfig& c) { c.trainer.env_step_budget = 0; }},
      {"local eval period", [](RunConfig& c) { c.trainer.eval_every_env_steps = -1; }},
      {"discovery server on cyclone",
       [](RunConfig& c) {
         c.transport.backend = transport::Backend::kCycloneDds;
         c.transport.discovery_servers = {"10.0.0.1:11811"};
       }},
      {"discovery server and peers",
       [](RunConfig& c) {
         c.transport.backend = transport::Backend::kFastDds;
         c.transport.discovery_servers = {"10.0.0.1:11811"};
         c.transport.peers = {"10.0.0.2"};
       }},
      {"mixed run with a discovery server",
       [](RunConfig& c) {
         c.transport.backend = transport::Backend::kFastDds;
         c.transport.discovery_servers = {"10.0.0.1:11811"};
         c.train.worker_dds = "cyclonedds";
       }},
      {"interface not IPv4", [](RunConfig& c) { c.transport.interface_address = "eth0"; }},
      {"interface absent", [](RunConfig& c) { c.transport.interface_address = "192.0.2.77"; }},
      {"security without files", [](RunConfig& c) { c.security.enabled = true; }},
      {"security identity", [](RunConfig& c) { c.security.identity = "a b"; }},
      {"security in process",
       [](RunConfig& c) {
         c.security.enabled = true;
         c.security.dir = "keys";
         c.transport.backend = transport::Backend::kInProcess;
       }},
  };
}

// The messages of every check that fires on `c`: each key's, each cross-field check's
// (marking it in `fired`), and the structs' own Validate().
std::vector<std::string> Messages(const RunConfig& c, std::vector<bool>& fired) {
  const config::Keys<RunConfig>& keys = RunConfigKeys();
  std::vector<std::string> messages;
  for (const auto& key : keys.keys()) {
    if (!key.check) continue;
    if (auto problem = key.check(c)) messages.push_back(key.name + ": " + *problem);
  }
  for (size_t i = 0; i < keys.checks().size(); ++i) {
    if (auto problem = keys.checks()[i](c)) {
      messages.push_back(*problem);
      fired[i] = true;
    }
  }
  if (auto problem = c.trainer.Validate()) messages.push_back(*problem);
  if (auto problem = c.trainer.env.Validate()) messages.push_back(*problem);
  if (auto problem = c.trainer.rollout.Validate()) messages.push_back(*problem);
  if (auto problem = c.trainer.rate_limiter.Validate()) messages.push_back(*problem);
  if (std::string problem = rl::Validate(c.trainer.learner); !problem.empty()) {
    messages.push_back(problem);
  }
  return messages;
}

TEST(CheckMessagesTest, EveryCheckNamesRegisteredKeys) {
  std::vector<bool> fired(RunConfigKeys().checks().size(), false);
  for (const std::string& preset : PresetNames()) {
    for (const Case& test : Cases()) {
      RunConfig c = PresetConfig(preset);
      test.spoil(c);
      const std::vector<std::string> messages = Messages(c, fired);
      EXPECT_FALSE(messages.empty()) << preset << ", " << test.name << ": nothing refused it";
      for (const std::string& message : messages) {
        for (const std::string& token : UnknownKeys(message)) {
          ADD_FAILURE() << preset << ", " << test.name << ": '" << token
                        << "' is not a key, in: " << message;
        }
      }
    }
  }
  for (size_t i = 0; i < fired.size(); ++i) {
    EXPECT_TRUE(fired[i]) << "cross-field check #" << i << " never fired: add a case";
  }
}

// Every key's own check, fed values that break the usual ranges.
TEST(CheckMessagesTest, EveryKeyCheckNamesRegisteredKeys) {
  const RunConfig base = PresetConfig("default");
  int refused = 0;
  for (const auto& key : RunConfigKeys().keys()) {
    if (!key.check) continue;
    for (const char* text : {"-1", "0", "1e30", "", "x y", "70000", "4294967296"}) {
      RunConfig c = base;
      try {
        key.set(c, text);
      } catch (const std::invalid_argument&) {
        continue;  // refused while parsing, a message Apply() prefixes with the key
      }
      const std::optional<std::string> problem = key.check(c);
      if (!problem) continue;
      ++refused;
      for (const std::string& token : UnknownKeys(*problem)) {
        ADD_FAILURE() << key.name << " = '" << text << "': '" << token
                      << "' is not a key, in: " << *problem;
      }
    }
  }
  EXPECT_GT(refused, 50);
}

// A configuration loaded from keys has its derived fields set by agent::Derive(), so a
// layout or n-step change reaches the learner and the rollout.
TEST(CheckMessagesTest, LoadingDerivesTheDependentFields) {
  const RunConfig c = LoadRunConfig("", FlagAssignments({{"env.observation", "error"},
                                                         {"learner.actor_anchor", "true"},
                                                         {"learner.n_step", "4"},
                                                         {"learner.gamma", "0.9"}}));
  EXPECT_EQ(c.trainer.learner.obs_dim, 3);
  EXPECT_EQ(c.trainer.learner.actor_anchor_keep.size(), 3u);
  EXPECT_EQ(c.trainer.rollout.n_step, 4);
  EXPECT_FLOAT_EQ(c.trainer.rollout.gamma, 0.9f);
  agent::TrainerSettings t = c.trainer;
  t.env.observation.blocks = {env::ObsBlock::kError, env::ObsBlock::kPreviousAction};
  ASSERT_TRUE(t.Validate().has_value());
  EXPECT_NE(t.Validate()->find("env.observation"), std::string::npos) << *t.Validate();
  agent::Derive(t);
  EXPECT_EQ(t.learner.obs_dim, 9);
  EXPECT_EQ(t.Validate(), std::nullopt);
}

}  // namespace
}  // namespace softarm::services
