// BatchBuilder -> bytes -> wire::Decode -> InsertBatch reproduces the transitions exactly.
#include "libs/rl/transitions_codec.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "libs/wire/decode.h"
#include "libs/wire/sample_messages.h"
#include "libs/wire/transitions.h"

namespace softarm::rl {
namespace {

struct Recorded {
  std::vector<float> obs, action, next_obs;
  float reward;
  bool terminal;
  int steps;
};

class RecordingSink : public rl::TransitionSink {
 public:
  void Add(const rl::TransitionView& t) override {
    got.push_back({{t.obs.begin(), t.obs.end()},
                   {t.action.begin(), t.action.end()},
                   {t.next_obs.begin(), t.next_obs.end()},
                   t.reward,
                   t.terminal,
                   t.steps});
  }
  std::vector<Recorded> got;
};

TEST(TransitionsCodecTest, BuiltBatchValidatesAndRoundTrips) {
  BatchBuilder builder("worker-0", 2, 1);
  const float obs[2][2] = {{0.1f, 0.2f}, {0.3f, 0.4f}};
  const float next[2][2] = {{0.5f, 0.6f}, {0.7f, 0.8f}};
  const float act[2][1] = {{-0.5f}, {1.0f}};
  for (int i = 0; i < 2; ++i) {
    rl::TransitionView t;
    t.obs = std::span<const float>(obs[i], 2);
    t.action = std::span<const float>(act[i], 1);
    t.next_obs = std::span<const float>(next[i], 2);
    t.reward = -1.5f * static_cast<float>(i);
    t.terminal = i == 1;
    t.steps = 3 + i;
    builder.Add(t);
  }
  EXPECT_EQ(builder.size(), 2);
  const proto::TransitionBatch& batch = builder.Finish(7, 11);
  EXPECT_EQ(batch.schema_version(), wire::kSchemaVersion);
  EXPECT_EQ(batch.seq(), 7u);
  EXPECT_EQ(batch.policy_version(), 11u);

  const std::string bytes = batch.SerializeAsString();
  proto::TransitionBatch received;
  const wire::Verdict v =
      wire::Decode({reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()},
                   wire::Limits{}, &received);
  ASSERT_TRUE(v.ok) << v.detail;
  RecordingSink sink;
  InsertBatch(received, &sink);
  ASSERT_EQ(sink.got.size(), 2u);
  EXPECT_EQ(sink.got[1].obs, (std::vector<float>{0.3f, 0.4f}));
  EXPECT_EQ(sink.got[1].next_obs, (std::vector<float>{0.7f, 0.8f}));
  EXPECT_EQ(sink.got[1].action, (std::vector<float>{1.0f}));
  EXPECT_EQ(sink.got[1].reward, -1.5f);
  EXPECT_TRUE(sink.got[1].terminal);
  EXPECT_FALSE(sink.got[0].terminal);
  EXPECT_EQ(sink.got[0].steps, 3);
  EXPECT_EQ(sink.got[1].steps, 4);

  builder.Clear();
  EXPECT_EQ(builder.size(), 0);
}

TEST(TransitionsCodecTest, SlicesOfABatchHoldItsTransitionsInOrderAndValidate) {
  proto::TransitionBatch all = wire::SampleTransitionBatch("worker-0", 9, 10, 3, 2);
  all.set_worker_incarnation("abc");
  all.clear_episode_id();
  for (int i = 0; i < 10; ++i) all.add_episode_id(100 + i);
  RecordingSink whole;
  InsertBatch(all, &whole);
  RecordingSink parts;
  int total = 0;
  for (int begin = 0; begin < 10; begin += 4) {
    const int count = std::min(4, 10 - begin);
    proto::TransitionBatch part = SliceBatch(all, begin, count);
    EXPECT_EQ(part.count(), static_cast<std::uint32_t>(count));
    EXPECT_EQ(part.worker_incarnation(), "abc");
    EXPECT_EQ(part.episode_id(0), static_cast<std::uint64_t>(100 + begin));
    const wire::Verdict v = wire::ValidateTransitionBatch(part, wire::Limits{});
    EXPECT_TRUE(v.ok) << v.detail;
    InsertBatch(part, &parts);
    total += count;
  }
  EXPECT_EQ(total, 10);
  ASSERT_EQ(parts.got.size(), whole.got.size());
  for (std::size_t i = 0; i < whole.got.size(); ++i) {
    EXPECT_EQ(parts.got[i].obs, whole.got[i].obs) << i;
    EXPECT_EQ(parts.got[i].next_obs, whole.got[i].next_obs) << i;
    EXPECT_EQ(parts.got[i].action, whole.got[i].action) << i;
    EXPECT_EQ(parts.got[i].reward, whole.got[i].reward) << i;
    EXPECT_EQ(parts.got[i].terminal, whole.got[i].terminal) << i;
    EXPECT_EQ(parts.got[i].steps, whole.got[i].steps) << i;
  }
}

TEST(TransitionsCodecTest, BatchWithoutHorizonsHoldsOneStepTransitions) {
  BatchBuilder builder("w", 1, 1);
  const float x = 0.25f;
  rl::TransitionView t;
  t.obs = t.action = t.next_obs = std::span<const float>(&x, 1);
  t.steps = 5;
  builder.Add(t);
  proto::TransitionBatch batch = builder.Finish(1, 1);
  batch.clear_horizon();
  ASSERT_TRUE(wire::ValidateTransitionBatch(batch, wire::Limits{}).ok);
  RecordingSink sink;
  InsertBatch(batch, &sink);
  ASSERT_EQ(sink.got.size(), 1u);
  EXPECT_EQ(sink.got[0].steps, 1);
}

TEST(TransitionsCodecTest, TeacherActionsRoundTripAndAnUnlabelledBatchHasNone) {
  BatchBuilder builder("w", 1, 2);
  const float obs[1] = {0.5f}, act[2] = {0.1f, -0.2f},
              teacher[2][2] = {{0.3f, -1.0f}, {1.0f, 0.0f}};
  for (int i = 0; i < 2; ++i) {
    rl::TransitionView t;
    t.obs = obs;
    t.action = act;
    t.next_obs = obs;
    t.teacher_action = std::span<const float>(teacher[i], 2);
    builder.Add(t);
  }
  const proto::TransitionBatch& batch = builder.Finish(1, 1);
  ASSERT_EQ(batch.teacher_action_size(), 4);
  ASSERT_TRUE(wire::ValidateTransitionBatch(batch, wire::Limits{}).ok);
  std::vector<std::vector<float>> got;
  class TeacherSink : public rl::TransitionSink {
   public:
    explicit TeacherSink(std::vector<std::vector<float>>* out) : out_(out) {}
    void Add(const rl::TransitionView& t) override {
      out_->emplace_back(t.teacher_action.begin(), t.teacher_action.end());
    }

   private:
    std::vector<std::vector<float>>* out_;
  } sink(&got);
  InsertBatch(batch, &sink);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0], (std::vector<float>{0.3f, -1.0f}));
  EXPECT_EQ(got[1], (std::vector<float>{1.0f, 0.0f}));
  // Cleared for the next batch; transitions without labels leave the field empty.
  builder.Clear();
  rl::TransitionView plain;
  plain.obs = obs;
  plain.action = act;
  plain.next_obs = obs;
  builder.Add(plain);
  const proto::TransitionBatch& unlabelled = builder.Finish(2, 1);
  EXPECT_EQ(unlabelled.teacher_action_size(), 0);
  got.clear();
  InsertBatch(unlabelled, &sink);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_TRUE(got[0].empty());
}

}  // namespace
}  // namespace softarm::rl
