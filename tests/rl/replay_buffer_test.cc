#include "libs/rl/replay_buffer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>

#include "libs/rl/sum_tree.h"

namespace softarm::rl {
namespace {

ReplaySettings Small(std::int64_t capacity, bool prioritized = false) {
  ReplaySettings s;
  s.capacity = capacity;
  s.obs_dim = 2;
  s.action_dim = 1;
  s.prioritized = prioritized;
  return s;
}

void AddNumbered(ReplayBuffer* buffer, int i) {
  const float obs[2] = {static_cast<float>(i), 0.5f};
  const float next[2] = {static_cast<float>(i) + 1, 0.5f};
  const float action[1] = {-static_cast<float>(i)};
  buffer->Add({obs, action, static_cast<float>(10 * i), next, i % 3 == 0, 1 + i % 4});
}

TEST(ReplayBufferTest, PaperCapacityNeedsAboutNinePointFiveGiB) {
  ReplaySettings s;  // obs 9, action 6
  s.capacity = 100'000'000;
  EXPECT_EQ(ReplayBytesPerTransition(s), 102u);  // (2*9 + 6 + 1) floats + 2 flag bytes
  EXPECT_EQ(ReplayBytesNeeded(s), 10'200'000'000u);
  EXPECT_NEAR(static_cast<double>(ReplayBytesNeeded(s)) / (1 << 30), 9.50, 0.01);
  s.prioritized = true;  // + a 2^27-leaf double sum tree: 2 GiB
  EXPECT_NEAR(static_cast<double>(ReplayBytesNeeded(s)) / (1 << 30), 11.50, 0.01);
}

TEST(ReplayBufferTest, RefusesCapacityThatDoesNotFitInMemory) {
  ReplaySettings s;
  s.capacity = 1'000'000'000'000;  // ~93 TiB
  try {
    ReplayBuffer buffer(s, 1);
    FAIL() << "expected a refusal";
  } catch (const std::runtime_error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("needs 102000000000000 bytes"), std::string::npos) << message;
    EXPECT_NE(message.find("MemAvailable"), std::string::npos) << message;
  }
  const std::optional<std::uint64_t> available = MemAvailableBytes();
  ASSERT_TRUE(available.has_value());
  const std::int64_t fitting = LargestFittingCapacity(s, *available);
  EXPECT_GT(fitting, 0);
  s.capacity = fitting;
  EXPECT_TRUE(CheckReplayFits(s).empty());
  s.capacity = fitting + 1000;
  EXPECT_FALSE(CheckReplayFits(s).empty());
}

TEST(ReplayBufferTest, RingOverwritesOldestAndSamplesStoredFields) {
  ReplayBuffer buffer(Small(4), 7);
  for (int i = 0; i < 6; ++i) AddNumbered(&buffer, i);
  EXPECT_EQ(buffer.size(), 4);
  EXPECT_EQ(buffer.total_added(), 6);
  Batch batch(64, 2, 1);
  ASSERT_TRUE(buffer.Sample(64, &batch));
  std::set<int> seen;
  for (int j = 0; j < 64; ++j) {
    const int i = static_cast<int>(batch.obs(0, j));
    seen.insert(i);
    EXPECT_GE(i, 2);  // 0 and 1 were overwritten
    EXPECT_EQ(batch.next_obs(0, j), i + 1.0f);
    EXPECT_EQ(batch.action(0, j), -i);
    EXPECT_EQ(batch.reward[j], 10.0f * i);
    EXPECT_EQ(batch.terminal[j], i % 3 == 0 ? 1.0f : 0.0f);
    EXPECT_EQ(batch.steps[j], 1.0f + i % 4);
    EXPECT_EQ(batch.weight[j], 1.0f);
  }
  EXPECT_EQ(seen, (std::set<int>{2, 3, 4, 5}));
}

TEST(ReplayBufferTest, SameSeedSamplesSameBatches) {
  ReplayBuffer a(Small(100), 11), b(Small(100), 11), c(Small(100), 12);
  for (int i = 0; i < 100; ++i) {
    AddNumbered(&a, i);
    AddNumbered(&b, i);
    AddNumbered(&c, i);
  }
  Batch ba(32, 2, 1), bb(32, 2, 1), bc(32, 2, 1);
  a.Sample(32, &ba);
  b.Sample(32, &bb);
  c.Sample(32, &bc);
  EXPECT_EQ(ba.index, bb.index);
  EXPECT_NE(ba.index, bc.index);
}

TEST(ReplayBufferTest, EmptyBufferDoesNotSample) {
  ReplayBuffer buffer(Small(4), 1);
  Batch batch(8, 2, 1);
  EXPECT_FALSE(buffer.Sample(8, &batch));
}

TEST(ReplayBufferTest, PrioritizedSamplingFollowsPriorities) {
  ReplaySettings s = Small(4, true);
  s.alpha = 1.0;
  s.beta0 = 0.5;
  s.beta_anneal_samples = 0;  // beta = 1
  ReplayBuffer buffer(s, 3);
  for (int i = 0; i < 4; ++i) AddNumbered(&buffer, i);
  const std::int64_t index[4] = {0, 1, 2, 3};
  const float td[4] = {1.0f, 2.0f, 3.0f, 4.0f};
  buffer.UpdatePriorities(index, td);
  Batch batch(100, 2, 1);
  std::map<std::int64_t, int> counts;
  for (int round = 0; round < 200; ++round) {
    ASSERT_TRUE(buffer.Sample(100, &batch));
    for (int j = 0; j < 100; ++j) {
      ++counts[batch.index[static_cast<std::size_t>(j)]];
      // w = (N P)^-1 / max: slot 0 (lowest priority) has weight 1, slot 3 has 1/4.
      const double p = (batch.index[static_cast<std::size_t>(j)] + 1) / 10.0;
      EXPECT_NEAR(batch.weight[j], (1.0 / (4 * p)) / 2.5, 1e-4);
    }
  }
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(counts[i] / 20000.0, (i + 1) / 10.0, 0.01) << i;
}

TEST(ReplayBufferTest, BetaAnnealsLinearlyToOne) {
  ReplaySettings s = Small(8, true);
  s.beta0 = 0.4;
  s.beta_anneal_samples = 10;
  ReplayBuffer buffer(s, 1);
  AddNumbered(&buffer, 1);
  Batch batch(1, 2, 1);
  EXPECT_DOUBLE_EQ(buffer.beta(), 0.4);
  for (int i = 0; i < 5; ++i) buffer.Sample(1, &batch);
  EXPECT_NEAR(buffer.beta(), 0.7, 1e-12);
  for (int i = 0; i < 10; ++i) buffer.Sample(1, &batch);
  EXPECT_DOUBLE_EQ(buffer.beta(), 1.0);
}

TEST(ReplayBufferTest, NewTransitionsGetMaxPriority) {
  ReplayBuffer buffer(Small(8, true), 1);
  AddNumbered(&buffer, 0);
  const std::int64_t index[1] = {0};
  const float td[1] = {9.0f};
  buffer.UpdatePriorities(index, td);
  AddNumbered(&buffer, 1);
  EXPECT_DOUBLE_EQ(buffer.priority(1), buffer.priority(0));
  const float bad[1] = {NAN};
  buffer.UpdatePriorities(index, bad);  // ignored
  EXPECT_DOUBLE_EQ(buffer.priority(1), buffer.priority(0));
}

TEST(SumTreeTest, FindsLeafByPrefixSum) {
  SumTree tree(5);
  const double p[5] = {1, 0, 2, 3, 0};
  for (int i = 0; i < 5; ++i) tree.Set(static_cast<std::size_t>(i), p[i]);
  EXPECT_DOUBLE_EQ(tree.Total(), 6.0);
  EXPECT_EQ(tree.Find(0.0), 0u);
  EXPECT_EQ(tree.Find(0.999), 0u);
  EXPECT_EQ(tree.Find(1.0), 2u);
  EXPECT_EQ(tree.Find(2.999), 2u);
  EXPECT_EQ(tree.Find(3.0), 3u);
  EXPECT_EQ(tree.Find(5.9999999), 3u);
  EXPECT_EQ(tree.Find(6.0), 3u);  // rounding past the end never lands on an empty leaf
}

}  // namespace
}  // namespace softarm::rl
