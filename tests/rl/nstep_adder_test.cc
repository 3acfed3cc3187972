#include "libs/rl/nstep_adder.h"

#include <gtest/gtest.h>

#include <cmath>
#include <span>
#include <stdexcept>
#include <vector>

namespace softarm::rl {
namespace {

struct Recorded {
  float obs, action, reward, next_obs;
  bool terminal;
  int steps;
};

class Recorder : public TransitionSink {
 public:
  void Add(const TransitionView& t) override {
    out.push_back({t.obs[0], t.action[0], t.reward, t.next_obs[0], t.terminal, t.steps});
  }
  std::vector<Recorded> out;
};

// Step i of an episode: obs i, action 10+i, reward r_i = i+1, next obs i+1.
void Step(NStepAdder* adder, int env, int i, bool terminal, bool truncated, Recorder* sink) {
  const float obs[1] = {static_cast<float>(i)}, action[1] = {10.0f + i},
              next[1] = {static_cast<float>(i + 1)};
  adder->Add(env, obs, action, static_cast<float>(i + 1), next, terminal, truncated, sink);
}

TEST(NStepAdderTest, EmitsDiscountedReturnsOverN) {
  NStepAdder adder(1, 3, 0.5f, 1, 1);
  Recorder sink;
  for (int i = 0; i < 5; ++i) Step(&adder, 0, i, false, false, &sink);
  ASSERT_EQ(sink.out.size(), 3u);
  // From s0: 1 + 0.5*2 + 0.25*3 = 2.75, bootstrapping from s3.
  EXPECT_FLOAT_EQ(sink.out[0].reward, 2.75f);
  EXPECT_EQ(sink.out[0].obs, 0.0f);
  EXPECT_EQ(sink.out[0].action, 10.0f);
  EXPECT_EQ(sink.out[0].next_obs, 3.0f);
  EXPECT_EQ(sink.out[0].steps, 3);
  EXPECT_FALSE(sink.out[0].terminal);
  EXPECT_FLOAT_EQ(sink.out[2].reward, 3 + 0.5f * 4 + 0.25f * 5);
}

TEST(NStepAdderTest, TerminationFlushesShorterHorizonsWithoutBootstrap) {
  NStepAdder adder(1, 3, 0.5f, 1, 1);
  Recorder sink;
  Step(&adder, 0, 0, false, false, &sink);
  Step(&adder, 0, 1, true, false, &sink);
  ASSERT_EQ(sink.out.size(), 2u);
  EXPECT_FLOAT_EQ(sink.out[0].reward, 1 + 0.5f * 2);
  EXPECT_EQ(sink.out[0].steps, 2);
  EXPECT_TRUE(sink.out[0].terminal);
  EXPECT_EQ(sink.out[0].next_obs, 2.0f);
  EXPECT_FLOAT_EQ(sink.out[1].reward, 2.0f);
  EXPECT_EQ(sink.out[1].steps, 1);
  EXPECT_TRUE(sink.out[1].terminal);
  EXPECT_EQ(adder.pending(0), 0);
}

TEST(NStepAdderTest, TruncationFlushesButStillBootstraps) {
  NStepAdder adder(1, 3, 0.5f, 1, 1);
  Recorder sink;
  for (int i = 0; i < 4; ++i) Step(&adder, 0, i, false, i == 3, &sink);
  ASSERT_EQ(sink.out.size(), 4u);
  for (const Recorded& r : sink.out) EXPECT_FALSE(r.terminal);
  EXPECT_EQ(sink.out[0].next_obs, 3.0f);  // a full 3-step transition, emitted early
  for (int i = 1; i < 4; ++i) EXPECT_EQ(sink.out[static_cast<std::size_t>(i)].next_obs, 4.0f);
  EXPECT_EQ(sink.out[1].steps, 3);
  EXPECT_EQ(sink.out[2].steps, 2);
  EXPECT_EQ(sink.out[3].steps, 1);
  // The next episode starts clean.
  Step(&adder, 0, 7, false, false, &sink);
  EXPECT_EQ(adder.pending(0), 1);
}

TEST(NStepAdderTest, StreamsAreIndependentAndOneStepPassesThrough) {
  NStepAdder adder(2, 1, 0.9f, 1, 1);
  Recorder sink;
  Step(&adder, 0, 0, false, false, &sink);
  Step(&adder, 1, 5, true, false, &sink);
  ASSERT_EQ(sink.out.size(), 2u);
  EXPECT_EQ(sink.out[0].steps, 1);
  EXPECT_FLOAT_EQ(sink.out[1].reward, 6.0f);
  EXPECT_TRUE(sink.out[1].terminal);
}

TEST(NStepAdderTest, TeacherActionTravelsWithTheStateItWasGivenFor) {
  NStepAdder adder(1, 3, 0.5f, 1, 1);
  struct Seen {
    float obs;
    float teacher;  // NaN when the transition has none
  };
  class TeacherRecorder : public TransitionSink {
   public:
    void Add(const TransitionView& t) override {
      out.push_back({t.obs[0], t.teacher_action.empty() ? std::nanf("") : t.teacher_action[0]});
    }
    std::vector<Seen> out;
  } sink;
  // Steps 0..4; step 2 has no teacher action. Step 4 ends the episode (flush).
  for (int i = 0; i < 5; ++i) {
    const float obs[1] = {static_cast<float>(i)}, action[1] = {0.0f},
                next[1] = {static_cast<float>(i + 1)}, teacher[1] = {-0.1f * i};
    adder.Add(0, obs, action, 1.0f, next, i == 4, false, &sink,
              i == 2 ? std::span<const float>() : std::span<const float>(teacher));
  }
  ASSERT_EQ(sink.out.size(), 5u);
  for (const Seen& s : sink.out) {
    const int i = static_cast<int>(s.obs);
    if (i == 2) {
      EXPECT_TRUE(std::isnan(s.teacher)) << "step 2 had no teacher action";
    } else {
      EXPECT_FLOAT_EQ(s.teacher, -0.1f * i) << "step " << i;
    }
  }
}

TEST(NStepAdderTest, RefusesATeacherActionOfTheWrongSize) {
  NStepAdder adder(1, 1, 0.5f, 1, 2);
  Recorder sink;
  const float obs[1] = {0}, action[2] = {0, 0}, teacher[3] = {0, 0, 0};
  EXPECT_THROW(adder.Add(0, obs, action, 0.0f, obs, false, false, &sink, teacher),
               std::invalid_argument);
}

}  // namespace
}  // namespace softarm::rl
