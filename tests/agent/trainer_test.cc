#include "libs/agent/trainer.h"

#include <gtest/gtest.h>

#include <cstring>

namespace softarm::agent {
namespace {

TrainerSettings Small() {
  TrainerSettings s = *TrainerPreset("default");
  s.learner.actor_hidden = {32, 32};
  s.learner.critic_hidden = {32, 32};
  s.learner.replay.capacity = 20000;
  s.rollout.num_envs = 8;
  s.rate_limiter.min_size_to_sample = 500;
  s.rate_limiter.samples_per_insert = 4;
  s.rate_limiter.error_buffer = 1024;
  s.env_step_budget = 4000;
  s.eval_every_env_steps = 0;
  s.eval.heldout_count = 2;
  s.eval.include_curves = false;
  s.eval.keep_traces = false;
  return s;
}

TEST(TrainerTest, SameSeedGivesBitIdenticalWeights) {
  Trainer a(Small());
  Trainer b(Small());
  a.Train();
  b.Train();
  ASSERT_GT(a.learner().stats().updates, 10);
  EXPECT_EQ(a.learner().stats().updates, b.learner().stats().updates);
  const auto pa = a.learner().actor().params();
  const auto pb = b.learner().actor().params();
  ASSERT_EQ(pa.size(), pb.size());
  EXPECT_EQ(std::memcmp(pa.data(), pb.data(), pa.size() * sizeof(float)), 0);
  TrainerSettings other = Small();
  other.learner.seed = 2;
  Trainer c(other);
  c.Train();
  EXPECT_NE(std::memcmp(pa.data(), c.learner().actor().params().data(), pa.size() * sizeof(float)),
            0);
}

TEST(TrainerTest, RespectsTheSamplesPerInsertRatio) {
  Trainer t(Small());
  t.Train();
  EXPECT_NEAR(t.rate_limiter().achieved_ratio(), 4.0 * (1 - 500.0 / t.rate_limiter().inserts()),
              0.5);
}

TEST(TrainerTest, InvalidSettingsAreRefused) {
  TrainerSettings s = Small();
  s.rollout.num_envs = 0;
  EXPECT_THROW(Trainer{s}, std::invalid_argument);
}

}  // namespace
}  // namespace softarm::agent
