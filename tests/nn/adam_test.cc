#include "libs/nn/adam.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

namespace softarm::nn {
namespace {

TEST(AdamTest, StepsMatchBiasCorrectedReference) {
  AdamSettings s{.learning_rate = 0.01f,
                 .beta1 = 0.9f,
                 .beta2 = 0.999f,
                 .epsilon = 1e-8f,
                 .weight_decay = 0.1f};
  Adam adam(2, s);
  std::vector<float> p = {1.0f, -2.0f}, next(2);
  double m[2] = {0, 0}, v[2] = {0, 0}, ref[2] = {1.0, -2.0};
  const std::vector<std::vector<float>> grads = {{0.5f, -1.0f}, {0.1f, 2.0f}, {-0.3f, 0.0f}};
  for (std::size_t t = 1; t <= grads.size(); ++t) {
    ASSERT_TRUE(adam.Stage(p, grads[t - 1], 0.5f, next));
    adam.Commit();
    p = next;
    for (int i = 0; i < 2; ++i) {
      const double g = 0.5 * grads[t - 1][static_cast<std::size_t>(i)] + 0.1 * ref[i];
      m[i] = 0.9 * m[i] + 0.1 * g;
      v[i] = 0.999 * v[i] + 0.001 * g * g;
      const double mh = m[i] / (1 - std::pow(0.9, t)), vh = v[i] / (1 - std::pow(0.999, t));
      ref[i] -= 0.01 * mh / (std::sqrt(vh) + 1e-8);
      EXPECT_NEAR(p[static_cast<std::size_t>(i)], ref[i], 1e-6) << "t=" << t << " i=" << i;
    }
  }
  EXPECT_EQ(adam.step(), 3);
}

TEST(AdamTest, NonFiniteGradientIsRefusedAndStateKept) {
  Adam adam(3, {});
  std::vector<float> p = {1, 2, 3}, next(3);
  ASSERT_TRUE(adam.Stage(p, std::vector<float>{1, 1, 1}, 1.0f, next));
  adam.Commit();
  const std::vector<float> m = adam.m(), v = adam.v();
  const float inf = std::numeric_limits<float>::infinity();
  EXPECT_FALSE(adam.Stage(p, std::vector<float>{1, inf, 1}, 1.0f, next));
  EXPECT_FALSE(adam.Stage(p, std::vector<float>{std::nanf(""), 0, 1}, 1.0f, next));
  EXPECT_EQ(adam.m(), m);
  EXPECT_EQ(adam.v(), v);
  EXPECT_EQ(adam.step(), 1);
}

TEST(AdamTest, RevertUndoesCommit) {
  Adam adam(2, {});
  std::vector<float> p = {1, 2}, next(2);
  ASSERT_TRUE(adam.Stage(p, std::vector<float>{1, -1}, 1.0f, next));
  adam.Commit();
  const std::vector<float> m = adam.m(), v = adam.v();
  ASSERT_TRUE(adam.Stage(next, std::vector<float>{3, 4}, 1.0f, p));
  adam.Commit();
  adam.Revert();
  EXPECT_EQ(adam.m(), m);
  EXPECT_EQ(adam.v(), v);
  EXPECT_EQ(adam.step(), 1);
}

TEST(AdamTest, SetStateValidates) {
  Adam adam(2, {});
  const std::vector<float> two = {0.1f, 0.2f}, one = {0.1f};
  EXPECT_FALSE(adam.SetState(1, one, two).ok());
  EXPECT_FALSE(adam.SetState(-1, two, two).ok());
  const std::vector<float> bad = {0.1f, std::nanf("")};
  EXPECT_FALSE(adam.SetState(1, two, bad).ok());
  EXPECT_EQ(adam.step(), 0);
  EXPECT_TRUE(adam.SetState(5, two, two).ok());
  EXPECT_EQ(adam.step(), 5);
}

}  // namespace
}  // namespace softarm::nn
