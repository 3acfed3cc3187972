// Dynamic identification (libs/calib identification.h, excitation.h): the plan's
// properties, the log's refusals, and the fit recovering a known hidden arm (geometry and
// actuation) from tip-only measurements with 0.2 mm noise.
#include "libs/calib/identification.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>

#include "libs/actuation/actuator.h"

namespace softarm::calib {
namespace {

// The hidden arm of docs/calibration.md: the static study's true geometry plus actuation
// of the size issue 27 names.
arm::ArmParams TrueArm() {
  arm::ArmParams a;
  a.chamber_radius_mm = 21.0;
  a.chamber_radius2_mm = 19.4;
  a.connector_mm = 19.0;
  a.length_offset_mm = {0.4, -0.3, 0.5, -0.5, 0.2, -0.1};
  a.base_position_mm = {3.0, -2.5, 4.0};
  a.base_rotation_deg = {2.0, -1.5, 3.0};
  return a;
}

actuation::ActuationParams TrueActuation() {
  actuation::ActuationParams p;
  p.dead_time_steps = actuation::Uniform(2.0);
  p.lag_steps = {4.5, 5.0, 5.5, 6.0, 6.5, 5.2};
  p.hysteresis_mm = {0.8, 1.0, 1.2, 1.5, 0.9, 1.3};
  p.map_gain = {0.96, 1.03, 0.98, 1.05, 1.0, 0.97};
  p.map_quadratic_per_mm = {0.0004, -0.0003, 0.0002, 0.0005, -0.0002, 0.0003};
  return p;
}

TEST(CalibExcitationTest, PlanIsBoundedDeterministicAndOfTheAskedLength) {
  const arm::ArmParams a;
  const ExcitationPlan plan = PlanExcitation(a, 240, 7);
  ASSERT_EQ(plan.commands.size(), 24000u);
  for (const arm::Lengths& c : plan.commands) {
    EXPECT_GE(c.minCoeff(), a.min_length_mm);
    EXPECT_LE(c.maxCoeff(), a.max_length_mm);
  }
  EXPECT_LE(plan.largest_jump_mm, kMaxJumpMm + 1e-9);
  EXPECT_LE(plan.largest_ramp_mm_per_step, kMaxRampMmPerStep + 1e-9);
  EXPECT_GE(plan.holds, kNumParams);
  // Starts and ends at rest at the initial length; every chamber reaches both bounds.
  EXPECT_EQ(plan.commands.front(), arm::Lengths::Constant(a.initial_length_mm));
  EXPECT_EQ(plan.commands.back(), arm::Lengths::Constant(a.initial_length_mm));
  for (int k = 0; k < 6; ++k) {
    double lo = 1e9, hi = -1e9;
    for (const arm::Lengths& c : plan.commands) {
      lo = std::min(lo, c[k]);
      hi = std::max(hi, c[k]);
    }
    EXPECT_EQ(lo, a.min_length_mm) << k;
    EXPECT_GE(hi, a.max_length_mm - 5) << k;
  }
  EXPECT_EQ(PlanExcitation(a, 240, 7).commands, plan.commands);
  EXPECT_NE(PlanExcitation(a, 240, 8).commands, plan.commands);
  const ExcitationPlan full = PlanExcitation(a, kMaxPlanSeconds, 1);
  EXPECT_EQ(full.commands.size(), 120000u);
  EXPECT_THROW(PlanExcitation(a, kMaxPlanSeconds + 1, 1), InputError);
  EXPECT_THROW(PlanExcitation(a, kMinPlanSeconds - 1, 1), InputError);
}

TEST(CalibExcitationTest, PlanCsvRoundTrips) {
  const arm::ArmParams a;
  const ExcitationPlan plan = PlanExcitation(a, 60, 3);
  const std::string csv = FormatPlanCsv(plan.commands);
  EXPECT_TRUE(IsDynamicCsv(csv));
  EXPECT_FALSE(IsDynamicCsv("l1,l2,l3,l4,l5,l6\n160,160,160,160,160,160\n"));
  const DynamicLog log = ParseDynamicLog(csv, "plan.csv", a);
  ASSERT_EQ(log.rows.size(), plan.commands.size());
  EXPECT_FALSE(log.has_position);
  for (size_t t = 0; t < log.rows.size(); ++t) {
    EXPECT_EQ(log.rows[t].step, static_cast<int>(t));
    EXPECT_TRUE((log.rows[t].command - plan.commands[t]).cwiseAbs().maxCoeff() < 1e-9);
  }
}

TEST(CalibExcitationTest, LogRefusalsNameTheLine) {
  const arm::ArmParams a;
  const std::string header = "step,c1,c2,c3,c4,c5,c6,x,y,z\n";
  const std::string ok = "0,160,160,160,160,160,160,0,0,340\n1,160,160,160,160,160,160,0,0,340\n";
  const struct {
    std::string text;
    std::string expect;
  } cases[] = {
      {header + ok + "2,160,160,160,160,160,160,nan,0,340\n", "log.csv:4: column x"},
      {header + ok + "4,160,160,160,160,160,160,0,0,340\n",
       "log.csv:4: column step: 4 after step 1: steps 2..3 missing"},
      {header + ok + "1,160,160,160,160,160,160,0,0,340\n",
       "log.csv:4: column step: 1 after step 1"},
      {header + ok + "2,160,160,160,160,210,160,0,0,340\n", "log.csv:4: column c5: command 210"},
      {header + ok + "2,160,160,160,160,160,160,0,0\n",
       "log.csv:4: expected 10 fields, got 9 (column z missing)"},
      {header + ok + "2.5,160,160,160,160,160,160,0,0,340\n", "log.csv:4: column step"},
      {"step,c1,c2,c3,c4,c6,x,y,z\n" + ok, "log.csv:1: column c5 missing"},
      {"step,c1,c2,c3,c4,c5,c6,x,y,z,l1,l2,l3,l4,l5,l6\n"
       "0,160,160,160,160,160,160,0,0,340,160,160,160,-1,160,160\n",
       "log.csv:2: column l4"},
  };
  for (const auto& c : cases) {
    try {
      ParseDynamicLog(c.text, "log.csv", a);
      ADD_FAILURE() << "accepted: " << c.text;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(c.expect), std::string::npos) << e.what();
    }
  }
}

// The whole loop on a short plan: the fit recovers every parameter within a few standard
// errors, with the residual at the noise.
TEST(CalibIdentificationTest, RecoversTheHiddenArmFromTipsWithinFewStandardErrors) {
  const arm::ArmParams truth = TrueArm();
  const actuation::ActuationParams act = TrueActuation();
  const arm::ArmParams nominal;
  const ExcitationPlan plan = PlanExcitation(nominal, 180, 5);
  const DynamicLog log = SimulateDynamic(truth, act, plan.commands, 0.2, 21);
  const auto t0 = std::chrono::steady_clock::now();
  const IdentifyResult fit = Identify(log, nominal, actuation::ActuationParams());
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto expected = DynamicParamVector(truth, act);
  int beyond2 = 0;
  for (int p = 0; p < kNumDynamicParams; ++p) {
    if (!fit.fitted[p]) continue;
    const double z = (fit.value[p] - expected[p]) / fit.standard_error[p];
    EXPECT_LT(std::abs(z), 4.5) << DynamicParamName(p) << " true " << expected[p] << " fitted "
                                << fit.value[p] << " +- " << fit.standard_error[p];
    beyond2 += std::abs(z) > 2;
  }
  // About 5 % of the 51 beyond 2 standard errors if the errors are honest.
  EXPECT_LE(beyond2, 8);
  // Everything but the rate limits (none in the start): 15 + 6 x 6.
  EXPECT_EQ(fit.fitted_count, kNumParams + 6 * (kChamberParams - 1));
  EXPECT_NEAR(fit.residuals.rms_mm, 0.2, 0.03);
  EXPECT_EQ(fit.rank, fit.fitted_count);
  EXPECT_GT(fit.holds, kNumParams);
  std::printf("identify: %zu rows, %d iterations, %.2f s, residual %.4f mm, condition %.0f\n",
              log.rows.size(), fit.iterations, seconds, fit.residuals.rms_mm, fit.condition);
}

TEST(CalibIdentificationTest, UsesMeasuredLengthsWherePresent) {
  const arm::ArmParams truth = TrueArm();
  const actuation::ActuationParams act = TrueActuation();
  const arm::ArmParams nominal;
  const ExcitationPlan plan = PlanExcitation(nominal, 120, 6);
  const DynamicLog tips = SimulateDynamic(truth, act, plan.commands, 0.2, 22);
  const DynamicLog both = SimulateDynamic(truth, act, plan.commands, 0.2, 22, true);
  ASSERT_TRUE(both.has_lengths);
  const IdentifyResult a = Identify(tips, nominal, actuation::ActuationParams());
  const IdentifyResult b = Identify(both, nominal, actuation::ActuationParams());
  EXPECT_GT(b.length_rms_mm, 0);
  EXPECT_NEAR(b.length_rms_mm, 0.2 / std::sqrt(3.0), 0.02);
  // The lengths add information: every actuation parameter's error shrinks or stays.
  int smaller = 0;
  int fitted = 0;
  for (int p = kNumParams; p < kNumDynamicParams; ++p) {
    if (!b.fitted[p]) continue;
    smaller += b.standard_error[p] < a.standard_error[p];
    ++fitted;
  }
  EXPECT_GE(smaller, fitted - 2);
}

// Hysteresis has memory: an arm that did something else before the log starts is not at
// rest with its plays centred. The plan's return to a known state (and the fit skipping
// the rows before it) makes that history irrelevant.
TEST(CalibIdentificationTest, AnUnknownHistoryBeforeTheLogDoesNotBiasTheFit) {
  const arm::ArmParams nominal;
  const ExcitationPlan plan = PlanExcitation(nominal, 120, 9);
  std::vector<arm::Lengths> with_history;
  for (int t = 0; t < 300; ++t) {
    arm::Lengths c = arm::Lengths::Constant(160);
    c[t % 6] = 160 + 35 * std::sin(t * 0.02);  // whatever the lab did before
    c[(t + 3) % 6] = 160 - 25 * std::sin(t * 0.015);
    with_history.push_back(c);
  }
  for (int t = 0; t < 100; ++t) with_history.push_back(with_history.back());
  const size_t skip = with_history.size();
  // Back to the plan's first command, then the plan.
  for (int t = 1; t <= 40; ++t) {
    with_history.push_back(with_history[skip - 1] +
                           (plan.commands[0] - with_history[skip - 1]) * (t / 40.0));
  }
  const size_t prefix = with_history.size();
  with_history.insert(with_history.end(), plan.commands.begin(), plan.commands.end());
  const DynamicLog full = SimulateDynamic(TrueArm(), TrueActuation(), with_history, 0.2, 24);
  DynamicLog log = full;
  log.rows.erase(log.rows.begin(), log.rows.begin() + prefix);
  for (size_t t = 0; t < log.rows.size(); ++t) log.rows[t].step = static_cast<int>(t);
  const IdentifyResult fit = Identify(log, nominal, actuation::ActuationParams());
  EXPECT_GT(fit.first_fitted_row, 0);
  const auto expected = DynamicParamVector(TrueArm(), TrueActuation());
  for (int p = 0; p < kNumDynamicParams; ++p) {
    if (!fit.fitted[p]) continue;
    EXPECT_LT(std::abs(fit.value[p] - expected[p]), 4.5 * fit.standard_error[p])
        << DynamicParamName(p);
  }
  EXPECT_NEAR(fit.residuals.rms_mm, 0.2, 0.03);
}

// A rate limit: 0 (none) is no start for a fit, so without one the fit says the step
// response is missed; started at 1 mm/step (below the truth, so it binds and has a
// derivative) it recovers 1.5.
TEST(CalibIdentificationTest, FitsARateLimitFromAStartAndWarnsWithoutOne) {
  actuation::ActuationParams act = TrueActuation();
  act.rate_limit_mm = actuation::Uniform(1.5);
  const arm::ArmParams nominal;
  const ExcitationPlan plan = PlanExcitation(nominal, 120, 8);
  const DynamicLog log = SimulateDynamic(TrueArm(), act, plan.commands, 0.2, 23);
  const IdentifyResult without = Identify(log, nominal, actuation::ActuationParams());
  bool warned = false;
  for (const std::string& w : without.warnings) {
    warned = warned || w.find("just after the step inputs") != std::string::npos;
  }
  EXPECT_TRUE(warned);
  actuation::ActuationParams start;
  start.rate_limit_mm = actuation::Uniform(1.0);
  const IdentifyResult with = Identify(log, nominal, start);
  EXPECT_EQ(with.fitted_count, kNumDynamicParams);
  EXPECT_NEAR(with.residuals.rms_mm, 0.2, 0.03);
  EXPECT_GT(without.residuals.rms_mm, 1.2 * with.residuals.rms_mm);
  for (int k = 0; k < 6; ++k) {
    const int p = kNumParams + k * kChamberParams + kChamberParams - 1;
    EXPECT_EQ(DynamicParamName(p), "actuation.rate_limit_mm[" + std::to_string(k + 1) + "]");
    EXPECT_NEAR(with.value[p], 1.5, 4 * with.standard_error[p]) << k;
  }
}

TEST(CalibIdentificationTest, RefusesLogsItCannotFit) {
  const arm::ArmParams nominal;
  const ExcitationPlan plan = PlanExcitation(nominal, 60, 1);
  DynamicLog no_tip;
  no_tip.rows.resize(1000);
  EXPECT_THROW(Identify(no_tip, nominal, actuation::ActuationParams()), InputError);
  // A log of slow ramps only: no holds for the geometry.
  std::vector<arm::Lengths> ramps;
  for (int t = 0; t < 3000; ++t)
    ramps.push_back(arm::Lengths::Constant(160 + 30 * std::sin(t * 0.01)));
  const DynamicLog log = SimulateDynamic(TrueArm(), TrueActuation(), ramps, 0.2, 1);
  try {
    Identify(log, nominal, actuation::ActuationParams());
    ADD_FAILURE() << "fitted a log without holds";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("hold points"), std::string::npos) << e.what();
  }
}

TEST(CalibIdentificationTest, ConfigTextHasOnlyChangedActuationKeysAndTheCommandStep) {
  actuation::ActuationParams act;
  act.lag_steps = {4.5, 5, 5.5, 6, 6.5, 5.2};
  const std::string text = DynamicConfigText(arm::ArmParams(), act, "x");
  EXPECT_NE(text.find("actuation.lag_steps = 4.5,5,5.5,6,6.5,5.2\n"), std::string::npos) << text;
  EXPECT_NE(text.find("actuation.max_command_step_mm = 4\n"), std::string::npos) << text;
  EXPECT_EQ(text.find("actuation.dead_time_steps"), std::string::npos) << text;
  const std::string ideal = DynamicConfigText(arm::ArmParams(), actuation::ActuationParams(), "x");
  EXPECT_EQ(ideal.find("actuation."), std::string::npos) << ideal;
}

}  // namespace
}  // namespace softarm::calib
