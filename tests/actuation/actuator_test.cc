#include "libs/actuation/actuator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "libs/config/keys.h"

namespace softarm::actuation {
namespace {

constexpr double kRef = 160.0, kLo = 120.0, kHi = 200.0;

ArmActuator::Chambers All(double v) {
  ArmActuator::Chambers c;
  c.fill(v);
  return c;
}

TEST(ActuatorTest, IdealActuationIsTheIdentityAtOnce) {
  ArmActuator a(ActuationParams{}, kRef, kLo, kHi);
  EXPECT_TRUE(a.ideal());
  const ArmActuator::Chambers commands = {150.25, 171.5, 199.0, 120.0, 160.0, 133.125};
  const ArmActuator::Chambers& l = a.Step(commands);
  for (int k = 0; k < kChambers; ++k) EXPECT_EQ(l[k], commands[k]);
}

TEST(ActuatorTest, LagStepResponseIsTheFirstOrderClosedForm) {
  ActuationParams p;
  p.lag_steps = Uniform(5.0);
  ArmActuator a(p, kRef, kLo, kHi);
  for (int n = 1; n <= 30; ++n) {
    const double l = a.Step(All(170.0))[0];
    EXPECT_NEAR(l, 160.0 + 10.0 * (1 - std::exp(-n / 5.0)), 1e-9) << "step " << n;
  }
}

TEST(ActuatorTest, DeadTimeDelaysByWholeStepsAndInterpolatesFractions) {
  ActuationParams p;
  p.dead_time_steps = {2.0, 0.5, 0.0, 0.0, 0.0, 0.0};
  ArmActuator a(p, kRef, kLo, kHi);
  ArmActuator::Chambers l = a.Step(All(170.0));  // step 1
  EXPECT_EQ(l[0], 160.0);
  EXPECT_DOUBLE_EQ(l[1], 165.0);  // half of the new command
  EXPECT_EQ(l[2], 170.0);
  l = a.Step(All(170.0));  // step 2
  EXPECT_EQ(l[0], 160.0);
  EXPECT_EQ(l[1], 170.0);
  l = a.Step(All(170.0));  // step 3: the first command arrives
  EXPECT_EQ(l[0], 170.0);
  EXPECT_EQ(a.horizon_steps(), 3);
}

TEST(ActuatorTest, RateLimitBoundsTheChangePerStep) {
  ActuationParams p;
  p.rate_limit_mm = Uniform(0.5);
  ArmActuator a(p, kRef, kLo, kHi);
  for (int n = 1; n <= 4; ++n) EXPECT_DOUBLE_EQ(a.Step(All(170.0))[0], 160.0 + 0.5 * n);
}

// A triangle sweep through one play: rising, the length trails the command by half the
// width; falling, it leads by it; the loop is hysteresis_mm wide at every command inside.
TEST(ActuatorTest, PlayOperatorTracesALoopOfTheConfiguredWidth) {
  ActuationParams p;
  p.hysteresis_mm = Uniform(1.2);
  ArmActuator a(p, kRef, kLo, kHi);
  a.Rest(All(150.0));
  double rising_at_160 = 0, falling_at_160 = 0;
  for (int i = 0; i <= 200; ++i) {
    const double c = 150.0 + 0.1 * i;
    const double l = a.Step(All(c))[0];
    if (i == 100) rising_at_160 = l;
    if (i > 10) {
      EXPECT_NEAR(l, c - 0.6, 1e-9);
    }
  }
  for (int i = 1; i <= 200; ++i) {
    const double c = 170.0 - 0.1 * i;
    const double l = a.Step(All(c))[0];
    if (i == 100) falling_at_160 = l;
    if (i > 12) {
      EXPECT_NEAR(l, c + 0.6, 1e-9);
    }
  }
  EXPECT_NEAR(falling_at_160 - rising_at_160, 1.2, 1e-9);
  EXPECT_EQ(a.state(0).direction, -1.0);
}

TEST(ActuatorTest, PrandtlIshlinskiiSumRoundsTheCornersAtTheSameWidth) {
  ActuationParams p;
  p.hysteresis_mm = Uniform(1.0);
  p.hysteresis_operators = 4;
  ArmActuator a(p, kRef, kLo, kHi);
  a.Rest(All(150.0));
  for (int i = 0; i <= 100; ++i) a.Step(All(150.0 + 0.2 * i));  // up to 170
  const double top = a.lengths()[0];
  EXPECT_NEAR(top, 170.0 - 0.5, 1e-9);
  // 0.6 mm after the reversal only the narrowest play (0.4 mm wide) has moved, by
  // 0.2 mm: the output falls by a quarter of that, where one play would not move at all.
  for (double c : {169.8, 169.6, 169.4}) a.Step(All(c));
  EXPECT_NEAR(a.lengths()[0], top - 0.05, 1e-9);
  for (int i = 1; i <= 100; ++i) a.Step(All(169.4 - 0.2 * i));
  EXPECT_NEAR(a.lengths()[0], 149.4 + 0.5, 1e-9);
}

TEST(ActuatorTest, StaticMapInverseRoundTrips) {
  ActuationParams p;
  p.map_gain = Uniform(1.04);
  p.map_quadratic_per_mm = Uniform(0.002);
  p.map_cubic_per_mm2 = Uniform(-0.00002);
  ArmActuator a(p, kRef, kLo, kHi);
  for (double l = 121.0; l < 200.0; l += 3.7) {
    const double c = a.StaticCommand(0, l);
    EXPECT_NEAR(a.chamber(0).Map(c), l, 1e-9);
  }
  a.RestAt(All(180.0));
  EXPECT_NEAR(a.lengths()[3], 180.0, 1e-9);
}

TEST(ActuatorTest, RefusesAMapThatFallsInsideTheArmsRange) {
  ActuationParams p;
  p.map_quadratic_per_mm = Uniform(0.02);  // slope 1 + 0.04 x: zero at x = -25 mm
  try {
    ArmActuator a(p, kRef, kLo, kHi);
    FAIL() << "accepted a falling map";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("actuation.map_quadratic_per_mm"), std::string::npos)
        << e.what();
  }
}

TEST(ActuatorTest, KeysNameTheChamberAndRefuseOutOfRange) {
  ActuationParams p;
  p.dead_time_steps[4] = 9.0;
  const auto problem = p.Validate();
  ASSERT_TRUE(problem.has_value());
  EXPECT_NE(problem->find("actuation.dead_time_steps"), std::string::npos) << *problem;
  EXPECT_NE(problem->find("chamber 5"), std::string::npos) << *problem;

  const config::Keys<ActuationParams> keys = ActuationParamsKeys();
  ActuationParams q;
  keys.Find("lag_steps")->set(q, "5.5");
  EXPECT_EQ(q.lag_steps[5], 5.5);
  EXPECT_EQ(keys.Find("lag_steps")->get(q), "5.5");
  keys.Find("map_gain")->set(q, "1,1.01,1.02,1.03,1.04,1.05");
  EXPECT_EQ(q.map_gain[3], 1.03);
  EXPECT_EQ(keys.Find("map_gain")->get(q), "1,1.01,1.02,1.03,1.04,1.05");
  EXPECT_THROW(keys.Find("map_gain")->set(q, "1,2"), std::invalid_argument);
  EXPECT_FALSE(q.IsIdeal());
}

// With the whole chain, the predictive inverse reaches and holds a length: dead time,
// lag and hysteresis compensated, within the controller's own step limit.
TEST(ActuatorTest, PredictiveCommandReachesAndHoldsADesiredLength) {
  ActuationParams p;
  p.dead_time_steps = Uniform(2.0);
  p.lag_steps = Uniform(5.5);
  p.hysteresis_mm = Uniform(1.2);
  p.map_gain = Uniform(1.05);
  ArmActuator a(p, kRef, kLo, kHi);
  const double step = 4.0;
  for (double desired : {171.0, 152.0, 165.0}) {
    double worst_late = 0;
    for (int t = 0; t < 120; ++t) {
      const ArmActuator::Chambers before = {a.state(0).command, 0, 0, 0, 0, 0};
      const double c = a.PredictiveCommand(0, desired, std::max(kLo, before[0] - step),
                                           std::min(kHi, before[0] + step));
      EXPECT_LE(std::abs(c - before[0]), step + 1e-12);
      a.Step(All(c));
      if (t >= 60) worst_late = std::max(worst_late, std::abs(a.lengths()[0] - desired));
    }
    EXPECT_LT(worst_late, 1e-3) << "desired " << desired;
  }
}

}  // namespace
}  // namespace softarm::actuation
