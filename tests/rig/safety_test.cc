// The envelope: bounds clamp, the rate limit holds per step, non-finite never passes;
// and the settings resolve against the arm, naming the key of a bad bound.
#include "libs/rig/safety.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "libs/calib/excitation.h"

namespace softarm::rig {
namespace {

Envelope Default(double max_step) {
  RigSettings s;
  s.max_step_mm = max_step;
  auto e = ResolveEnvelope(s, arm::ArmParams());
  EXPECT_TRUE(e.ok());
  return *e;
}

TEST(SafetyTest, RigStepIsTheCalibrationControlStep) {
  EXPECT_EQ(kControlStepSeconds, calib::kControlStepSeconds);
}

TEST(SafetyTest, DefaultBoundsAreTheArmsLengthRange) {
  const Envelope e = Default(0);
  for (int k = 0; k < kChambers; ++k) {
    EXPECT_EQ(e.min_mm[k], 120.0);
    EXPECT_EQ(e.max_mm[k], 200.0);
    EXPECT_EQ(e.initial_mm[k], 160.0);
    EXPECT_EQ(e.safe_mm[k], 160.0);
  }
}

TEST(SafetyTest, OutOfBoundsCommandIsClampedAndSaid) {
  const Envelope e = Default(0);
  const Commands prev = e.initial_mm;
  const Enveloped r = ApplyEnvelope(e, {250, 100, 160, 200, 120, 170}, prev);
  EXPECT_TRUE(r.clamped);
  EXPECT_FALSE(r.rate_limited);
  EXPECT_EQ(r.applied, (Commands{200, 120, 160, 200, 120, 170}));
  const Enveloped in = ApplyEnvelope(e, {161, 159, 160, 200, 120, 170}, prev);
  EXPECT_FALSE(in.clamped);
}

TEST(SafetyTest, RateLimitMovesAtMostMaxStepPerCall) {
  const Envelope e = Default(2.0);
  Commands prev = e.initial_mm;
  Commands target = {170, 150, 160, 160.5, 160, 160};
  for (int step = 0; step < 4; ++step) {
    const Enveloped r = ApplyEnvelope(e, target, prev);
    EXPECT_TRUE(r.rate_limited);
    for (int k = 0; k < kChambers; ++k) EXPECT_LE(std::fabs(r.applied[k] - prev[k]), 2.0 + 1e-12);
    prev = r.applied;
  }
  EXPECT_EQ(prev[0], 168.0);
  EXPECT_EQ(prev[1], 152.0);
  EXPECT_EQ(prev[3], 160.5);
}

TEST(SafetyTest, NonFiniteNeverReachesTheDriver) {
  const Envelope e = Default(5.0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const Enveloped r = ApplyEnvelope(e, {nan, inf, -inf, 160, 160, 160}, e.initial_mm);
  EXPECT_TRUE(r.clamped);
  for (double v : r.applied) {
    EXPECT_TRUE(std::isfinite(v));
    EXPECT_GE(v, 120.0);
    EXPECT_LE(v, 200.0);
  }
  EXPECT_EQ(r.applied[0], 160.0);
}

TEST(SafetyTest, ReversedBoundsAndOutsideSafeCommandNameTheirKeys) {
  RigSettings s;
  s.command_min_mm = {150};
  s.command_max_mm = {140};
  auto r = ResolveEnvelope(s, arm::ArmParams());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message().find("rig.command_min_mm"), std::string::npos);
  EXPECT_EQ(r.error().exit_code(), 2);

  RigSettings t;
  t.safe_command_mm = {130, 140, 150, 160, 170, 210};
  auto u = ResolveEnvelope(t, arm::ArmParams());
  ASSERT_FALSE(u.ok());
  EXPECT_NE(u.error().message().find("rig.safe_command_mm: chamber 6"), std::string::npos);

  RigSettings per;
  per.command_min_mm = {121, 122, 123, 124, 125, 126};
  auto p = ResolveEnvelope(per, arm::ArmParams());
  ASSERT_TRUE(p.ok());
  EXPECT_EQ(p->min_mm[5], 126.0);
  EXPECT_EQ(p->max_mm[5], 200.0);
}

}  // namespace
}  // namespace softarm::rig
