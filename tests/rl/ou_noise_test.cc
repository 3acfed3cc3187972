#include "libs/rl/ou_noise.h"

#include <gtest/gtest.h>

#include <cmath>

#include "proto/checkpoint.pb.h"

namespace softarm::rl {
namespace {

TEST(OuNoiseTest, FollowsMatlabUpdateAndDecay) {
  OuNoiseSettings s{.mean = 0.2f,
                    .mean_attraction_constant = 0.15f,
                    .standard_deviation = 0.3f,
                    .standard_deviation_decay_rate = 0.1f,
                    .standard_deviation_min = 0.25f,
                    .sample_time = 0.04f,
                    .initial_value = 0.0f};
  OuNoise noise(s, 3, 2, 42);
  Rng rng(42);  // the same stream, drawn in the documented order
  double x[2][3] = {};
  double sd = 0.3;
  for (int step = 0; step < 4; ++step) {
    const Eigen::MatrixXf& out = noise.Sample();
    for (int e = 0; e < 3; ++e) {
      for (int d = 0; d < 2; ++d) {
        x[d][e] += 0.15 * (0.2 - x[d][e]) * 0.04 + sd * rng.Normal() * std::sqrt(0.04);
        EXPECT_NEAR(out(d, e), x[d][e], 1e-6) << "step " << step;
      }
    }
    sd = std::max(sd * 0.9, 0.25);
    EXPECT_NEAR(noise.standard_deviation(), sd, 1e-7);
  }
  EXPECT_DOUBLE_EQ(noise.standard_deviation(), 0.25);  // reached the floor
}

TEST(OuNoiseTest, ResetReturnsOneEnvToInitialValue) {
  OuNoise noise({.initial_value = 0.5f}, 2, 3, 1);
  noise.Sample();
  noise.Reset(1);
  EXPECT_TRUE((noise.value().col(1).array() == 0.5f).all());
  EXPECT_FALSE((noise.value().col(0).array() == 0.5f).all());
}

TEST(OuNoiseTest, SameSeedSameSequenceAndStateRoundTrips) {
  OuNoise a({}, 4, 6, 9), b({}, 4, 6, 9);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(a.Sample(), b.Sample());
  proto::OuNoiseState state;
  a.SaveState(&state);
  const Eigen::MatrixXf next = a.Sample();
  OuNoise c({}, 4, 6, 123);
  const util::Status loaded = c.LoadState(state);
  ASSERT_TRUE(loaded.ok()) << loaded.error().message();
  EXPECT_EQ(c.Sample(), next);
  OuNoise wrong({}, 3, 6, 1);
  EXPECT_FALSE(wrong.LoadState(state).ok());
}

}  // namespace
}  // namespace softarm::rl
