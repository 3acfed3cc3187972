#include "libs/agent/rate_limiter.h"

#include <gtest/gtest.h>

namespace softarm::agent {
namespace {

TEST(RateLimiterTest, BlocksSamplesUntilMinInsertsReached) {
  RateLimiter limiter({4.0, 100, 50.0});
  EXPECT_FALSE(limiter.CanSample(1));
  limiter.Inserted(99);
  EXPECT_FALSE(limiter.CanSample(1));
  limiter.Inserted(1);
  EXPECT_TRUE(limiter.CanSample(1));
}

TEST(RateLimiterTest, KeepsSamplesPerInsertWithinTheErrorBuffer) {
  const RateLimiterSettings settings{4.0, 100, 64.0};
  RateLimiter limiter(settings);
  // A greedy loop on both sides, as the trainer runs it.
  for (int round = 0; round < 1000; ++round) {
    if (limiter.CanInsert(10)) limiter.Inserted(10);
    while (limiter.CanSample(32)) limiter.Sampled(32);
    const double expected = 4.0 * (limiter.inserts() - 100);
    if (limiter.inserts() >= 100) {
      EXPECT_LE(limiter.samples(), expected + 64.0 + 1e-9);
      EXPECT_GE(limiter.samples(), expected - 64.0 - 32.0 - 4.0 * 10 - 1e-9);
    }
  }
  EXPECT_NEAR(limiter.achieved_ratio(), 4.0, 0.1);
}

TEST(RateLimiterTest, BlocksInsertsWhenSamplingFallsBehind) {
  RateLimiter limiter({2.0, 10, 20.0});
  limiter.Inserted(10);
  // No sampling at all: inserts may run ahead only by error_buffer / spi = 10.
  int inserted = 0;
  while (limiter.CanInsert(1) && inserted < 1000) {
    limiter.Inserted(1);
    ++inserted;
  }
  EXPECT_EQ(inserted, 10);
  limiter.Sampled(20);
  EXPECT_TRUE(limiter.CanInsert(1));
}

TEST(RateLimiterTest, InvalidSettingsNameTheKey) {
  RateLimiterSettings s;
  s.samples_per_insert = 0;
  EXPECT_NE(s.Validate()->find("rate.samples_per_insert"), std::string::npos);
  s = RateLimiterSettings();
  s.min_size_to_sample = 0;
  EXPECT_NE(s.Validate()->find("rate.min_replay"), std::string::npos);
}

}  // namespace
}  // namespace softarm::agent
