// SimDriver is the environment's model: for the same commands its tip is the one the
// actuator and the PCC model give (as env::BatchedReachEnv composes them), with a hidden
// arm's geometry and actuation; and its noise, latency and injected faults behave.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "libs/env/env_settings.h"
#include "libs/env/reach_env.h"
#include "libs/rig/driver.h"

namespace softarm::rig {
namespace {

using namespace std::chrono_literals;
using Clock = Driver::Clock;

// A hidden arm: geometry mismatch and actuation effects.
arm::ArmParams HiddenArm() {
  arm::ArmParams a;
  a.chamber_radius_mm = 21.0;
  a.length_offset_mm = {1.0, -0.5, 0.3, 0.0, 0.7, -1.2};
  a.base_position_mm = {2.0, -1.0, 0.5};
  a.base_rotation_deg = {0.5, -1.0, 2.0};
  return a;
}
actuation::ActuationParams HiddenActuation() {
  actuation::ActuationParams p;
  p.dead_time_steps = actuation::Uniform(2.0);
  p.lag_steps = actuation::Uniform(3.0);
  p.hysteresis_mm = actuation::Uniform(2.0);
  p.map_gain = actuation::Uniform(0.95);
  return p;
}

Commands Wave(int step) {
  Commands c;
  for (int k = 0; k < kChambers; ++k) c[k] = 160.0 + 30.0 * std::sin(0.05 * step + k);
  return c;
}

std::array<double, 3> TipOf(SimDriver& d, std::uint64_t seq) {
  auto r = d.Receive(seq, Clock::now() + 1s);
  EXPECT_TRUE(r.ok());
  return std::get<Measurement>(*r).tip_mm;
}

TEST(SimDriverTest, TipIsTheEnvironmentModelsForTheSameCommands) {
  const arm::ArmParams a = HiddenArm();
  const actuation::ActuationParams act = HiddenActuation();
  const Commands initial = actuation::Uniform(a.initial_length_mm);
  SimDriver d(a, act, SimSettings{}, initial);
  // The environment's composition, step by step (reach_env.cc ApplyActuation).
  actuation::ArmActuator reference(act, a.initial_length_mm, a.min_length_mm, a.max_length_mm);
  reference.Rest(initial);
  const arm::PccModel model(a);
  for (int step = 0; step < 200; ++step) {
    const Commands c = Wave(step);
    ASSERT_TRUE(d.Send(step, c).ok());
    const auto l = reference.Step(c);
    arm::Lengths lengths;
    for (int k = 0; k < kChambers; ++k)
      lengths[k] = std::clamp(l[k], a.min_length_mm, a.max_length_mm);
    const Eigen::Vector3d want = model.Tip(lengths);
    const auto got = TipOf(d, step);
    for (int i = 0; i < 3; ++i) EXPECT_EQ(got[i], want[i]) << "step " << step << " axis " << i;
  }
}

TEST(SimDriverTest, TipIsTheEnvironmentsOwnWhenTheEnvsCommandsAreSent) {
  // The env itself stepping a hidden arm with random actions; the sim is sent the
  // commands the env sent its actuation, and must report the env's tip.
  env::EnvSettings s;
  s.arm = HiddenArm();
  s.actuation = HiddenActuation();
  env::BatchedReachEnv e(s, 1, 7);
  e.Reset(0, Eigen::Vector3d(0, 0, 300));
  SimDriver d(s.arm, s.actuation, SimSettings{}, actuation::Uniform(s.arm.initial_length_mm));
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> action(-1.0f, 1.0f);
  for (int step = 0; step < 60; ++step) {
    std::array<float, env::kActionDim> a;
    for (float& x : a) x = action(rng);
    e.Step(a);
    const arm::Lengths c = e.commands(0);
    Commands cmd;
    for (int k = 0; k < kChambers; ++k) cmd[k] = c[k];
    ASSERT_TRUE(d.Send(step, cmd).ok());
    const auto got = TipOf(d, step);
    const Eigen::Vector3d want = e.tip(0);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(got[i], want[i], 1e-9) << "step " << step;
  }
}

TEST(SimDriverTest, NoiseIsSeededAndOfTheGivenSize) {
  SimSettings sim;
  sim.tip_noise_mm = 0.5;
  sim.seed = 11;
  const arm::ArmParams a;
  SimDriver d1(a, {}, sim, actuation::Uniform(160.0));
  SimDriver d2(a, {}, sim, actuation::Uniform(160.0));
  double sum2 = 0;
  constexpr int kN = 2000;
  for (int i = 0; i < kN; ++i) {
    ASSERT_TRUE(d1.Send(i, actuation::Uniform(160.0)).ok());
    ASSERT_TRUE(d2.Send(i, actuation::Uniform(160.0)).ok());
    const auto t1 = TipOf(d1, i), t2 = TipOf(d2, i);
    EXPECT_EQ(t1, t2) << "same seed, same noise";
    for (int k = 0; k < 3; ++k) sum2 += std::pow(t1[k] - d1.true_tip()[k], 2);
  }
  EXPECT_NEAR(std::sqrt(sum2 / (3 * kN)), 0.5, 0.03);
}

TEST(SimDriverTest, LatencyDelaysTheMeasurementBySteps) {
  SimSettings sim;
  sim.latency_steps = 3;
  sim.report_lengths = true;
  SimDriver d(arm::ArmParams(), {}, sim, actuation::Uniform(160.0));
  std::vector<Commands> sent;
  for (int i = 0; i < 10; ++i) {
    sent.push_back(Wave(i * 10));
    ASSERT_TRUE(d.Send(i, sent.back()).ok());
    auto r = d.Receive(i, Clock::now() + 1s);
    ASSERT_TRUE(r.ok());
    const auto& m = std::get<Measurement>(*r);
    EXPECT_EQ(m.seq, static_cast<std::uint64_t>(i));
    ASSERT_TRUE(m.lengths_mm);
    EXPECT_EQ(*m.lengths_mm, sent[std::max(0, i - 3)]) << i;
  }
}

TEST(SimDriverTest, InjectedFaultsAreTheProcessDriversErrors) {
  const arm::ArmParams a;
  auto run = [&](SimSettings sim, int steps) {
    SimDriver d(a, {}, sim, actuation::Uniform(160.0));
    for (int i = 0; i < steps; ++i) {
      util::Status s = d.Send(i, actuation::Uniform(160.0));
      if (!s.ok()) return util::Result<DriverReply>(s.error());
      auto r = d.Receive(i, Clock::now() + 20ms);
      if (!r.ok() || std::holds_alternative<DriverFault>(*r)) return r;
    }
    return util::Result<DriverReply>(util::Internal("no fault"));
  };
  SimSettings f;
  f.fault_at_step = 3;
  auto rf = run(f, 10);
  ASSERT_TRUE(rf.ok());
  EXPECT_EQ(std::get<DriverFault>(*rf).seq, 3u);
  SimSettings x;
  x.exit_at_step = 2;
  EXPECT_EQ(run(x, 10).error().code(), util::ErrorCode::kIo);
  SimSettings st;
  st.stall_at_step = 2;
  EXPECT_EQ(run(st, 10).error().code(), util::ErrorCode::kUnavailable);
  SimSettings g;
  g.garbage_at_step = 4;
  EXPECT_EQ(run(g, 10).error().code(), util::ErrorCode::kBadInput);
}

}  // namespace
}  // namespace softarm::rig
