#include "libs/agent/rollout.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "libs/arm/ik.h"
#include "libs/arm/pcc_model.h"
#include "libs/env/reward.h"

namespace softarm::agent {
namespace {

struct Collected {
  std::vector<float> obs, action, next_obs;
  float reward;
  bool terminal;
  int steps;
  std::vector<float> teacher;
};

class CollectingSink : public rl::TransitionSink {
 public:
  void Add(const rl::TransitionView& t) override {
    all.push_back({{t.obs.begin(), t.obs.end()},
                   {t.action.begin(), t.action.end()},
                   {t.next_obs.begin(), t.next_obs.end()},
                   t.reward,
                   t.terminal,
                   t.steps,
                   {t.teacher_action.begin(), t.teacher_action.end()}});
  }
  std::vector<Collected> all;
};

nn::Mlp RandomActor(uint64_t seed, int obs_dim = 9) {
  nn::Mlp actor = MakeActor(obs_dim, 6, {16});
  std::mt19937_64 rng(seed);
  actor.Initialize(rng, 0.5f);
  return actor;
}

TEST(RolloutTest, EmitsOneTransitionPerEnvStepWithPlainSettings) {
  RolloutSettings settings;
  settings.num_envs = 4;
  RolloutActor actor(env::EnvSettings(), RandomActor(1), settings);
  CollectingSink sink;
  int emitted = 0;
  for (int i = 0; i < 50; ++i) emitted += actor.Step(&sink);
  EXPECT_EQ(emitted, 200);
  EXPECT_EQ(sink.all.size(), 200u);
  for (const Collected& c : sink.all) {
    for (float a : c.action) {
      EXPECT_GE(a, -1.0f);
      EXPECT_LE(a, 1.0f);
    }
    // The next observation's previous-action part is the action taken.
    for (int k = 0; k < 6; ++k) EXPECT_EQ(c.next_obs[3 + k], c.action[k]);
    EXPECT_EQ(c.steps, 1);
  }
}

TEST(RolloutTest, HindsightCopiesCarryRewardsOfTheEnvironmentsRewardFunction) {
  env::EnvSettings env_settings;
  env_settings.max_steps = 20;
  RolloutSettings settings;
  settings.stagger_episodes = false;  // the counts below: every episode lasts max_steps
  settings.num_envs = 3;
  settings.hindsight.relabels_per_step = 2;
  RolloutActor actor(env_settings, RandomActor(2), settings);
  CollectingSink sink;
  for (int i = 0; i < 20; ++i) actor.Step(&sink);  // every episode truncates at step 20
  // 3 envs x 20 steps, plus 2 relabelled copies of each.
  ASSERT_EQ(sink.all.size(), 3u * 20u * 3u);
  int relabelled_successes = 0;
  for (const Collected& c : sink.all) {
    const double scale = env_settings.observation.error_scale;
    double action_mm[6];
    for (int k = 0; k < 6; ++k) action_mm[k] = c.action[k];
    const env::RewardResult r =
        env::ComputeReward(env_settings.reward, c.next_obs[0] / scale, c.next_obs[1] / scale,
                           c.next_obs[2] / scale, action_mm);
    EXPECT_NEAR(c.reward, r.reward, 1e-3);
    EXPECT_EQ(c.terminal, r.success);
    relabelled_successes += r.success;
  }
  // The "future" strategy picks the step's own outcome sometimes: successes must appear.
  EXPECT_GT(relabelled_successes, 0);
}

TEST(RolloutTest, HindsightCopiesKeepTheBoundPenaltyOfTheLengthsTheStepReached) {
  env::EnvSettings env_settings;
  env_settings.max_steps = 60;
  env_settings.terminate_on_success = false;
  env_settings.reward.bound_coeff = 0.5;
  env_settings.reward.bound_margin_mm = 10.0;
  env_settings.start = env::StartMode::kRandom;  // some chambers start near a bound
  // The lengths block (normalised to [-1, 1] over the arm's range) follows error and
  // previous action, so the test can read the lengths each step reached.
  env_settings.observation.blocks = {env::ObsBlock::kError, env::ObsBlock::kPreviousAction,
                                     env::ObsBlock::kLengths};
  RolloutSettings settings;
  settings.stagger_episodes = false;  // the counts below: every episode lasts max_steps
  settings.num_envs = 2;
  settings.hindsight.relabels_per_step = 2;
  RolloutActor actor(env_settings, RandomActor(7, 15), settings);
  CollectingSink sink;
  for (int i = 0; i < 60; ++i) actor.Step(&sink);
  ASSERT_EQ(sink.all.size(), 2u * 60u * 3u);
  const double lo = env_settings.arm.min_length_mm, hi = env_settings.arm.max_length_mm;
  int penalised = 0;
  for (const Collected& c : sink.all) {
    const double scale = env_settings.observation.error_scale;
    double lengths[6];
    for (int k = 0; k < 6; ++k) lengths[k] = lo + (c.next_obs[9 + k] + 1.0) * 0.5 * (hi - lo);
    const double bound = env::BoundPenalty(env_settings.reward, lengths, lo, hi);
    const env::RewardResult r =
        env::ComputeReward(env_settings.reward, c.next_obs[0] / scale, c.next_obs[1] / scale,
                           c.next_obs[2] / scale, c.action.data());
    EXPECT_NEAR(c.reward, r.reward - bound, 2e-3);
    penalised += bound > 0.01;
  }
  EXPECT_GT(penalised, 0);
}

TEST(RolloutTest, HindsightRecomputesTheFineErrorBlockForTheNewGoal) {
  env::EnvSettings env_settings;
  env_settings.max_steps = 10;
  env_settings.observation.blocks = {env::ObsBlock::kError, env::ObsBlock::kErrorFine};
  RolloutSettings settings;
  settings.stagger_episodes = false;  // the counts below: every episode lasts max_steps
  settings.num_envs = 2;
  settings.hindsight.relabels_per_step = 2;
  nn::Mlp net = MakeActor(6, 6, {16});
  std::mt19937_64 rng(3);
  net.Initialize(rng, 0.5f);
  RolloutActor actor(env_settings, std::move(net), settings);
  CollectingSink sink;
  for (int i = 0; i < 10; ++i) actor.Step(&sink);
  ASSERT_EQ(sink.all.size(), 2u * 10u * 3u);
  const double scale = env_settings.observation.error_scale;
  const double fine = env_settings.observation.error_fine_mm;
  for (const Collected& c : sink.all) {
    for (int k = 0; k < 3; ++k) {
      // Both blocks describe one error, for the real goal and for a relabelled one.
      EXPECT_NEAR(c.obs[3 + k], std::tanh(c.obs[k] / scale / fine), 1e-5);
      EXPECT_NEAR(c.next_obs[3 + k], std::tanh(c.next_obs[k] / scale / fine), 1e-5);
    }
  }
}

TEST(RolloutTest, TeacherActionsAreTheIkBaselinesActionTowardsEachTransitionsGoal) {
  env::EnvSettings env_settings;
  env_settings.max_steps = 30;
  env_settings.start = env::StartMode::kRandom;
  env_settings.motion.moving_fraction = 0.5;
  // Error then lengths: each observation says where the arm is and where its goal is.
  env_settings.observation.blocks = {env::ObsBlock::kError, env::ObsBlock::kLengths};
  RolloutSettings settings;
  settings.stagger_episodes = false;  // the counts below: every episode lasts max_steps
  settings.num_envs = 3;
  settings.n_step = 3;
  settings.hindsight.relabels_per_step = 2;
  settings.teacher_actions = true;
  RolloutActor actor(env_settings, RandomActor(5, 9), settings);
  CollectingSink sink;
  for (int i = 0; i < 30; ++i) actor.Step(&sink);
  ASSERT_EQ(sink.all.size(), 3u * 30u * 3u);
  const arm::PccModel model(env_settings.arm);
  const double inc = env_settings.max_increment_mm;
  const arm::IkController ik(model, inc);
  const double lo = env_settings.arm.min_length_mm, hi = env_settings.arm.max_length_mm;
  const double scale = env_settings.observation.error_scale;
  int moving = 0;
  for (const Collected& c : sink.all) {
    ASSERT_EQ(c.teacher.size(), 6u);
    arm::Lengths lengths;
    for (int k = 0; k < 6; ++k) lengths[k] = lo + (c.obs[3 + k] + 1.0) * 0.5 * (hi - lo);
    const Eigen::Vector3d goal =
        model.Tip(lengths) + Eigen::Vector3d(c.obs[0], c.obs[1], c.obs[2]) / scale;
    const arm::Lengths want = ik.Act(lengths, goal) / inc;
    for (int k = 0; k < 6; ++k) {
      EXPECT_NEAR(c.teacher[k], want[k], 2e-3) << "chamber " << k;
      moving += std::abs(c.teacher[k]) > 0.5f;
    }
  }
  EXPECT_GT(moving, 0);  // not a trivially zero teacher
  // Without the setting no transition carries one.
  settings.teacher_actions = false;
  RolloutActor plain(env_settings, RandomActor(5, 9), settings);
  CollectingSink plain_sink;
  for (int i = 0; i < 30; ++i) plain.Step(&plain_sink);
  for (const Collected& c : plain_sink.all) EXPECT_TRUE(c.teacher.empty());
}

TEST(RolloutTest, SameSeedSameTransitionsBitForBit) {
  auto run = [](uint64_t seed) {
    RolloutSettings settings;
    settings.num_envs = 4;
    settings.seed = seed;
    settings.random_steps = 5;
    settings.hindsight.relabels_per_step = 1;
    settings.n_step = 3;
    RolloutActor actor(env::EnvSettings(), RandomActor(3), settings);
    CollectingSink sink;
    for (int i = 0; i < 300; ++i) actor.Step(&sink);
    std::vector<float> flat;
    for (const Collected& c : sink.all) {
      flat.insert(flat.end(), c.obs.begin(), c.obs.end());
      flat.insert(flat.end(), c.action.begin(), c.action.end());
      flat.push_back(c.reward);
    }
    return flat;
  };
  EXPECT_EQ(run(9), run(9));
  EXPECT_NE(run(9), run(10));
}

TEST(RolloutTest, SetPolicyRejectsAnotherArchitecture) {
  RolloutActor actor(env::EnvSettings(), RandomActor(1), RolloutSettings());
  EXPECT_THROW(actor.SetPolicy(MakeActor(9, 6, {8}), 1), std::invalid_argument);
  actor.SetPolicy(RandomActor(5), 7);
  EXPECT_EQ(actor.policy_version(), 7u);
}

// 64 envs whose episodes all last max_steps ended in one step each time, and the step
// emitted num_envs x max_steps x relabels copies at once (26 112 transitions): a worker
// then stood still for seconds while that burst drained through its credit window.
TEST(RolloutTest, StaggeredEpisodesEndAFewAtATimeSoNoStepEmitsABurst) {
  env::EnvSettings env_settings;
  env_settings.max_steps = 50;
  env_settings.terminate_on_success = false;
  RolloutSettings settings;
  settings.num_envs = 20;
  settings.hindsight.relabels_per_step = 2;
  for (bool stagger : {false, true}) {
    settings.stagger_episodes = stagger;
    RolloutActor actor(env_settings, RandomActor(3), settings);
    CollectingSink sink;
    int largest = 0;
    std::int64_t total = 0;
    for (int i = 0; i < 200; ++i) {
      const int n = actor.Step(&sink);
      largest = std::max(largest, n);
      total += n;
    }
    if (!stagger) {
      // All 20 envs end together: their 20 x 50 x 2 copies come in one step.
      EXPECT_EQ(largest, 20 + 20 * 50 * 2);
    } else {
      // At most one env ends per step (20 envs over 50 steps): one episode's copies.
      EXPECT_LE(largest, 20 + 50 * 2) << "stagger";
      // And nothing is lost: each staggered first episode relabels the steps it took.
      EXPECT_GT(total, 200 * 20 + 2 * 20 * 50 * 2) << "stagger";
    }
    // Every copy is a valid transition of the step it relabels.
    for (const Collected& c : sink.all) {
      for (float v : c.next_obs) ASSERT_TRUE(std::isfinite(v));
    }
  }
}

TEST(RolloutTest, AStaggeredFirstEpisodeRelabelsOnlyTheStepsItTook) {
  env::EnvSettings env_settings;
  env_settings.max_steps = 10;
  env_settings.terminate_on_success = false;
  RolloutSettings settings;
  settings.num_envs = 2;  // env 1 skips 5 steps of its first episode
  settings.hindsight.relabels_per_step = 3;
  settings.stagger_episodes = true;
  RolloutActor actor(env_settings, RandomActor(4), settings);
  CollectingSink sink;
  std::vector<int> emitted;
  for (int i = 0; i < 10; ++i) emitted.push_back(actor.Step(&sink));
  // Step 5: env 1's first episode (5 steps) ends: 2 transitions + 5 x 3 copies.
  EXPECT_EQ(emitted[4], 2 + 5 * 3);
  // Step 10: env 0's (10 steps) ends: 2 + 10 x 3.
  EXPECT_EQ(emitted[9], 2 + 10 * 3);
  EXPECT_EQ(actor.TakeStats().episodes, 2);
}

}  // namespace
}  // namespace softarm::agent
