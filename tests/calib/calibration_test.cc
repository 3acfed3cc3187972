#include "libs/calib/calibration.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "libs/arm/ik.h"
#include "libs/config/loader.h"
#include "libs/eval/evaluation.h"

namespace softarm::calib {
namespace {

// The synthetic "true" arm of docs/calibration.md, which no test trains on: d +5 % on
// segment 1 and -3 % on segment 2, connector -5 %, offsets up to 0.5 mm, the tracker
// frame shifted by a few mm and rotated by a few degrees.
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

// 0.2 mm RMS measurement noise (3-D), i.e. 0.2 / sqrt(3) per coordinate.
constexpr double kNoiseRmsMm = 0.2;

std::vector<Measurement> Measure(const arm::ArmParams& truth,
                                 const std::vector<arm::Lengths>& poses, std::uint64_t seed,
                                 double noise_rms = kNoiseRmsMm) {
  const arm::PccModel model(truth);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_rms / std::sqrt(3.0));
  std::vector<Measurement> out;
  int line = 2;
  for (const arm::Lengths& l : poses) {
    Measurement m;
    m.lengths = l;
    m.position = model.Tip(l) + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    m.line = line++;
    out.push_back(m);
  }
  return out;
}

std::vector<arm::Lengths> RandomPoses(int n, std::uint64_t seed, double lo = 120, double hi = 200) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(lo, hi);
  std::vector<arm::Lengths> out(n);
  for (auto& l : out) {
    for (int i = 0; i < 6; ++i) l[i] = u(rng);
  }
  return out;
}

TEST(CalibrationTest, ParamJacobianMatchesFiniteDifferences) {
  const arm::ArmParams a = TrueArm();
  arm::Lengths l;
  l << 150, 190, 160, 185, 170, 150;
  const auto j = ParamJacobian(a, l);
  const auto base = ParamVector(a);
  for (int p = 0; p < kNumParams; ++p) {
    if (p >= 12) continue;  // rotation columns are a tracker-frame perturbation, below
    auto plus = base;
    auto minus = base;
    const double h = 1e-5;
    plus[p] += h;
    minus[p] -= h;
    const Eigen::Vector3d fd =
        (arm::PccModel(WithParams(a, plus)).Tip(l) - arm::PccModel(WithParams(a, minus)).Tip(l)) /
        (2 * h);
    EXPECT_LT((fd - j.col(p)).norm(), 1e-6) << ParamName(p);
  }
  // Rotation columns: a small rotation (degrees) about each tracker axis.
  const arm::PccModel model(a);
  for (int k = 0; k < 3; ++k) {
    const double h = 1e-5;
    const Eigen::Matrix3d r =
        Eigen::AngleAxisd(h * M_PI / 180, Eigen::Vector3d::Unit(k)).toRotationMatrix();
    const Eigen::Vector3d t = model.base().translation();
    const Eigen::Vector3d tip = model.Tip(l);
    const Eigen::Vector3d fd = ((r * (tip - t) + t) - tip) / h;
    EXPECT_LT((fd - j.col(12 + k)).norm(), 1e-5) << k;
  }
}

TEST(CalibrationTest, DefaultArmIsTheNominalModelExactly) {
  const arm::PccModel nominal;
  arm::Lengths l;
  l << 150, 190, 160, 185, 170, 150;
  double raw[3];
  arm::kernel::Tip(l.data(), 20.0, 20.0, 20.0, raw);
  const Eigen::Vector3d tip = nominal.Tip(l);
  EXPECT_EQ(tip.x(), raw[0]);
  EXPECT_EQ(tip.y(), raw[1]);
  EXPECT_EQ(tip.z(), raw[2]);
}

TEST(CalibrationTest, IkAndFramesUseTheCalibratedArm) {
  const arm::PccModel model(TrueArm());
  arm::Lengths l;
  l << 150, 190, 160, 185, 170, 150;
  EXPECT_LT((model.Frames(l).tip.translation() - model.Tip(l)).norm(), 1e-9);
  EXPECT_LT((model.Backbone(l, 5).back() - model.Tip(l)).norm(), 1e-9);
  const arm::IkResult ik = arm::SolveIk(model, model.Tip(l), model.InitialLengths());
  ASSERT_TRUE(ik.reached);
  EXPECT_LT((model.Tip(ik.lengths) - model.Tip(l)).norm(), 1e-3);
}

struct Calibrated {
  FitResult fit;
  Plan plan;
};

Calibrated CalibrateTrueArm() {
  PlanSettings ps;
  ps.poses = 30;
  ps.seed = 7;
  Calibrated c;
  c.plan = PlanPoses(arm::ArmParams(), ps);
  c.fit = Fit(Measure(TrueArm(), c.plan.poses, 11), arm::ArmParams());
  return c;
}

TEST(CalibrationTest, ThirtyPlannedPosesRecoverTheTrueArm) {
  const Calibrated c = CalibrateTrueArm();
  const FitResult& fit = c.fit;
  EXPECT_TRUE(fit.warnings.empty()) << fit.warnings.front();
  EXPECT_EQ(fit.rank, kNumParams);
  // The fit's own residuals are the noise (0.2 mm RMS), less what 15 parameters absorb.
  EXPECT_LT(fit.residuals.rms_mm, 0.25);
  EXPECT_NEAR(fit.sigma_mm, kNoiseRmsMm / std::sqrt(3.0), 0.05);
  const auto truth = ParamVector(TrueArm());
  for (int p = 0; p < kNumParams; ++p) {
    EXPECT_TRUE(std::isfinite(fit.standard_error[p])) << ParamName(p);
    EXPECT_LT(std::abs(fit.value[p] - truth[p]), 4 * fit.standard_error[p] + 1e-9)
        << ParamName(p) << " fitted " << fit.value[p] << " +- " << fit.standard_error[p] << " true "
        << truth[p];
  }
  // Held-out poses anywhere in the length box, measured with the same noise: the issue's
  // goal is residual RMS <= 0.3 mm.
  const auto held_out = Measure(TrueArm(), RandomPoses(200, 99), 12);
  const Residuals check = CheckModel(arm::PccModel(fit.arm), held_out);
  EXPECT_LE(check.rms_mm, 0.3);
  // Against the noise-free truth the model error itself is well below the noise.
  const Residuals model_error =
      CheckModel(arm::PccModel(fit.arm), Measure(TrueArm(), RandomPoses(200, 99), 12, 0.0));
  EXPECT_LE(model_error.rms_mm, 0.15);
  // The uncalibrated model is an order of magnitude worse on the same poses.
  EXPECT_GT(CheckModel(arm::PccModel(), held_out).rms_mm, 5.0);
}

TEST(CalibrationTest, ConvergesFromATrackerFrameFarFromTheArm) {
  // Half a metre away and rotated 81 degrees: the rigid alignment starts LM close.
  arm::ArmParams far = TrueArm();
  far.base_position_mm = {500, -300, 100};
  far.base_rotation_deg = {30, 60, -45};
  const Calibrated c = CalibrateTrueArm();
  const FitResult fit = Fit(Measure(far, c.plan.poses, 3), arm::ArmParams());
  const auto truth = ParamVector(far);
  for (int p = 9; p < kNumParams; ++p) {
    EXPECT_LT(std::abs(fit.value[p] - truth[p]), 4 * fit.standard_error[p]) << ParamName(p);
  }
  EXPECT_LT(fit.residuals.rms_mm, 0.25);
}

TEST(CalibrationTest, PlanIsDeterministicDistinctAndBetterThanRandom) {
  PlanSettings ps;
  ps.poses = 30;
  const Plan a = PlanPoses(arm::ArmParams(), ps);
  const Plan b = PlanPoses(arm::ArmParams(), ps);
  ASSERT_EQ(a.poses.size(), 30u);
  for (size_t i = 0; i < a.poses.size(); ++i) {
    EXPECT_EQ(a.poses[i], b.poses[i]);
    for (int k = 0; k < 6; ++k) {
      EXPECT_GE(a.poses[i][k], 120.0);
      EXPECT_LE(a.poses[i][k], 200.0);
    }
    for (size_t j = 0; j < i; ++j) EXPECT_NE(a.poses[i], a.poses[j]);
  }
  // D-optimal beats 30 random poses on the expected standard errors (sum over params).
  const auto random = Measure(arm::ArmParams(), RandomPoses(30, 5), 1, 0.0);
  Eigen::Matrix<double, kNumParams, kNumParams> info =
      Eigen::Matrix<double, kNumParams, kNumParams>::Zero();
  for (int i = 0; i < 30; ++i) {
    const auto j = ParamJacobian(arm::ArmParams(), random[i].lengths);
    info += j.transpose() * j;
  }
  const Eigen::Matrix<double, kNumParams, kNumParams> cov = info.inverse();
  double planned = 0;
  double random_se = 0;
  for (int p = 0; p < kNumParams; ++p) {
    planned += a.expected_standard_error[p];
    random_se += 0.2 * std::sqrt(cov(p, p));
  }
  EXPECT_LT(planned, random_se);
  EXPECT_THROW(PlanPoses(arm::ArmParams(), PlanSettings{5, 100, 1}), InputError);
}

TEST(CalibrationTest, WarnsNamingAParameterThePosesCannotIdentify) {
  // Segment 2 always straight at the same lengths: its chamber distance has no effect.
  auto poses = RandomPoses(30, 3);
  for (auto& l : poses) l.tail<3>().setConstant(160);
  arm::ArmParams truth;  // nominal: no offsets, so segment 2 is exactly straight
  truth.base_position_mm = {1, 2, 3};
  const FitResult fit = Fit(Measure(truth, poses, 4), arm::ArmParams());
  ASSERT_FALSE(fit.warnings.empty());
  std::string all;
  for (const auto& w : fit.warnings) all += w + "\n";
  EXPECT_NE(all.find("arm.chamber_radius2_mm"), std::string::npos) << all;
  EXPECT_LT(fit.rank, kNumParams);
}

TEST(CalibrationTest, TooFewRowsAndNonConvergenceAreInputErrors) {
  const auto few = Measure(TrueArm(), RandomPoses(14, 1), 1);
  EXPECT_THROW(Fit(few, arm::ArmParams()), InputError);
  FitSettings one;
  one.max_iterations = 1;
  EXPECT_THROW(Fit(Measure(TrueArm(), RandomPoses(30, 1), 1), arm::ArmParams(), one), InputError);
}

std::string ParseError(const std::string& text) {
  try {
    ParseMeasurements(text, "m.csv", arm::ArmParams());
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(CalibrationTest, BadMeasurementFilesNameTheLineAndColumn) {
  const std::string h = std::string(kMeasurementHeader) + "\n";
  const std::string good = "160,160,160,160,160,160,0,0,340\n";
  EXPECT_EQ(ParseError(h + good), "");
  EXPECT_EQ(ParseError("# comment\n\n" + h + good + "\n"), "");
  EXPECT_NE(ParseError(h + good + "160,160,160,160,160,nan,0,0,340\n").find("m.csv:3: column l6"),
            std::string::npos);
  EXPECT_NE(ParseError(h + "160,160,abc,160,160,160,0,0,340\n").find("m.csv:2: column l3"),
            std::string::npos);
  EXPECT_NE(ParseError(h + "160,160,160,160,160,160,0,inf,340\n").find("m.csv:2: column y"),
            std::string::npos);
  EXPECT_NE(ParseError(h + "160,160,160,160,160,205,0,0,340\n").find("m.csv:2: column l6"),
            std::string::npos);
  EXPECT_NE(ParseError(h + good + good).find("m.csv:3: columns l1..l6: the same pose as line 2"),
            std::string::npos);
  EXPECT_NE(ParseError(h + "160,160,160,160,160,160,0,0\n").find("column z missing"),
            std::string::npos);
  EXPECT_NE(ParseError("l1,l2,l3,l4,l5,l6,x,y\n").find("m.csv:1: header"), std::string::npos);
  EXPECT_NE(ParseError("").find("empty"), std::string::npos);
  // What FormatMeasurements writes parses back.
  const auto m = Measure(TrueArm(), RandomPoses(3, 2), 2);
  const auto back = ParseMeasurements(FormatMeasurements(m), "x", arm::ArmParams());
  ASSERT_EQ(back.size(), 3u);
  EXPECT_LT((back[1].position - m[1].position).norm(), 1e-3);
}

TEST(CalibrationTest, ConfigTextLoadsBackAsTheSameArm) {
  const arm::ArmParams a = TrueArm();
  const std::string text = ArmConfigText(a, "fitted\nby a test");
  std::vector<config::Assignment> values;
  size_t pos = 0;
  while (pos < text.size()) {
    const size_t end = text.find('\n', pos);
    const std::string line = text.substr(pos, end - pos);
    pos = end + 1;
    if (line.empty() || line[0] == '#') continue;
    const size_t eq = line.find(" = ");
    values.push_back({line.substr(4, eq - 4), line.substr(eq + 3), "test"});
  }
  arm::ArmParams back;
  config::Apply(arm::ArmParamsKeys(), values, back);
  EXPECT_EQ(back, a);
}

// The cheap stand-in for the policy experiment of docs/calibration.md: the IK baseline,
// planning open loop on a model, driving the true arm. On the calibrated model it holds
// the held-out targets to under 1 mm; on the nominal model it cannot.
TEST(CalibrationTest, IkBaselineOnTheCalibratedModelHoldsTheTrueArm) {
  const Calibrated c = CalibrateTrueArm();
  eval::EvalSettings es;
  es.heldout_count = 10;
  es.include_curves = false;
  es.keep_traces = false;
  es.plant_arm = TrueArm();
  es.plant_feedback = false;
  env::EnvSettings calibrated;
  calibrated.arm = c.fit.arm;
  const eval::EvalReport good = eval::Evaluate(
      calibrated, es,
      eval::IkBaselineController(arm::PccModel(calibrated.arm), calibrated.max_increment_mm));
  const eval::EvalReport bad =
      eval::Evaluate(env::EnvSettings(), es, eval::IkBaselineController(arm::PccModel(), 1.0));
  EXPECT_LE(good.steady_state_mean_mm, 1.0);
  EXPECT_GT(bad.steady_state_mean_mm, 3.0);
}

}  // namespace
}  // namespace softarm::calib
