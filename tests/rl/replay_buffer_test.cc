#include "libs/rl/replay_buffer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <map>
#include <set>
#include <string>

#include "libs/rl/sum_tree.h"
#include "proto/checkpoint.pb.h"
#include "tests/support/result_testing.h"

namespace softarm::rl {
namespace {

using testing_support::Keep;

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

ReplaySettings WithTeacher(std::int64_t capacity) {
  ReplaySettings s = Small(capacity);
  s.teacher_actions = true;
  return s;
}

// Transition i has teacher action -i / 10 when i is even, none when odd.
void AddTaught(ReplayBuffer* buffer, int i) {
  const float obs[2] = {static_cast<float>(i), 0.5f};
  const float action[1] = {0.0f};
  const float teacher[1] = {-0.1f * static_cast<float>(i)};
  TransitionView t{obs, action, 0.0f, obs, false, 1};
  if (i % 2 == 0) t.teacher_action = teacher;
  buffer->Add(t);
}

void ExpectTeacherOf(const Batch& batch) {
  for (int j = 0; j < batch.size; ++j) {
    const int i = static_cast<int>(batch.obs(0, j));
    EXPECT_EQ(batch.has_teacher[j], i % 2 == 0 ? 1.0f : 0.0f) << "transition " << i;
    EXPECT_FLOAT_EQ(batch.teacher_action(0, j), i % 2 == 0 ? -0.1f * i : 0.0f) << i;
  }
}

TEST(ReplayBufferTest, SamplesTheTeacherActionStoredWithEachTransition) {
  ReplayBuffer buffer(WithTeacher(8), 3);
  for (int i = 0; i < 11; ++i) AddTaught(&buffer, i);
  Batch batch(32, 2, 1);
  ASSERT_TRUE(buffer.Sample(32, &batch));
  ExpectTeacherOf(batch);
  // Without the setting nothing is stored, and the batch says so.
  ReplayBuffer plain(Small(8), 3);
  for (int i = 0; i < 4; ++i) AddTaught(&plain, i);
  Batch other(8, 2, 1);
  ASSERT_TRUE(plain.Sample(8, &other));
  EXPECT_EQ(other.has_teacher.head(8).sum(), 0.0f);
  EXPECT_GT(ReplayBytesPerTransition(WithTeacher(8)), ReplayBytesPerTransition(Small(8)));
}

// Saves `from` and loads it into `to` (CheckState first), as a checkpoint does.
bool RoundTrip(const ReplayBuffer& from, ReplayBuffer* to, std::string* error) {
  proto::ReplayState state;
  from.SaveState(&state);
  std::string raw;
  from.AppendRaw(&raw);
  if (const util::Status checked = to->CheckState(state, raw); !checked.ok()) {
    *error = checked.error().message();
    return false;
  }
  to->ApplyState(state, raw);
  return true;
}

TEST(ReplayBufferTest, CheckpointKeepsTeacherActionsAcrossCapacitiesAndLayouts) {
  ReplayBuffer saved(WithTeacher(8), 3);
  for (int i = 0; i < 11; ++i) AddTaught(&saved, i);  // wrapped: holds 3..10
  std::string error;
  for (std::int64_t capacity : {8, 5}) {
    ReplayBuffer loaded(WithTeacher(capacity), 4);
    ASSERT_TRUE(RoundTrip(saved, &loaded, &error)) << error;
    Batch batch(64, 2, 1);
    ASSERT_TRUE(loaded.Sample(64, &batch));
    ExpectTeacherOf(batch);
  }
  // A ring saved without teacher actions loads into one that stores them: none has one.
  ReplayBuffer old_layout(Small(8), 3);
  for (int i = 0; i < 6; ++i) AddTaught(&old_layout, i);
  ReplayBuffer taught(WithTeacher(8), 4);
  ASSERT_TRUE(RoundTrip(old_layout, &taught, &error)) << error;
  Batch batch(16, 2, 1);
  ASSERT_TRUE(taught.Sample(16, &batch));
  EXPECT_EQ(batch.has_teacher.head(16).sum(), 0.0f);
  // And the other way: the teacher arrays are dropped, the transitions kept.
  ReplayBuffer plain(Small(8), 4);
  ASSERT_TRUE(RoundTrip(saved, &plain, &error)) << error;
  EXPECT_EQ(plain.size(), 8);
}

TEST(ReplayBufferTest, RefusesACraftedCheckpointWithATeacherActionOutOfRange) {
  ReplayBuffer saved(WithTeacher(4), 3);
  for (int i = 0; i < 4; ++i) AddTaught(&saved, i);
  proto::ReplayState state;
  saved.SaveState(&state);
  std::string raw;
  saved.AppendRaw(&raw);
  // The teacher floats sit after obs, next_obs, action, reward (4 * 6 floats) and the
  // two flag bytes per slot.
  const std::size_t teacher_at = 4 * (2 + 2 + 1 + 1) * sizeof(float) + 4 * 2;
  const float bad = 7.0f;
  std::string crafted = raw;
  std::memcpy(crafted.data() + teacher_at, &bad, sizeof(bad));
  ReplayBuffer target(WithTeacher(4), 4);
  std::string error;
  EXPECT_FALSE(Keep(target.CheckState(state, crafted), &error));
  EXPECT_NE(error.find("teacher action"), std::string::npos) << error;
  crafted = raw;
  crafted[teacher_at + 4 * sizeof(float)] = 2;  // the first flag byte
  EXPECT_FALSE(Keep(target.CheckState(state, crafted), &error));
  EXPECT_NE(error.find("teacher flag"), std::string::npos) << error;
  // A state that claims teacher arrays its raw section lacks is refused too.
  proto::ReplayState claims = state;
  ReplayBuffer plain(Small(4), 3);
  for (int i = 0; i < 4; ++i) AddTaught(&plain, i);
  std::string plain_raw;
  plain.AppendRaw(&plain_raw);
  claims.set_raw_bytes(plain_raw.size());
  EXPECT_FALSE(Keep(target.CheckState(claims, plain_raw), &error));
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
