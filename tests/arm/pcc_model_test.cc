#include "libs/arm/pcc_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace softarm::arm {
namespace {

constexpr double kPi = 3.14159265358979323846;

Lengths L(double a, double b, double c, double d, double e, double f) {
  Lengths l;
  l << a, b, c, d, e, f;
  return l;
}

TEST(PccModelTest, StraightPoseTipIsOnTheAxis) {
  const PccModel model;
  for (double s : {120.0, 160.0, 200.0}) {
    const Eigen::Vector3d tip = model.Tip(Lengths::Constant(s));
    EXPECT_NEAR(tip.x(), 0.0, 1e-12);
    EXPECT_NEAR(tip.y(), 0.0, 1e-12);
    EXPECT_NEAR(tip.z(), 2 * s + 20.0, 1e-12);
  }
}

TEST(PccModelTest, SingleSegmentBendMatchesClosedFormArc) {
  const PccModel model;
  const double d = 20.0;
  const double c = 20.0;
  for (const Eigen::Vector3d& seg :
       {Eigen::Vector3d(150, 190, 160), Eigen::Vector3d(125, 200, 200),
        Eigen::Vector3d(180, 140, 165), Eigen::Vector3d(160, 160.5, 160)}) {
    const double l1 = seg[0], l2 = seg[1], l3 = seg[2];
    const double s2 = 170.0;
    const Eigen::Vector3d tip = model.Tip(L(l1, l2, l3, s2, s2, s2));
    // Webster & Jones closed form.
    const double e = l1 * l1 + l2 * l2 + l3 * l3 - l1 * l2 - l1 * l3 - l2 * l3;
    const double kappa = 2 * std::sqrt(e) / (d * (l1 + l2 + l3));
    const double s = (l1 + l2 + l3) / 3;
    const double theta = kappa * s;
    const double phi = std::atan2(l2 + l3 - 2 * l1, std::sqrt(3.0) * (l2 - l3));
    const Eigen::Vector3d p1((1 - std::cos(theta)) / kappa * std::cos(phi),
                             (1 - std::cos(theta)) / kappa * std::sin(phi),
                             std::sin(theta) / kappa);
    const Eigen::Vector3d axis(std::cos(phi) * std::sin(theta), std::sin(phi) * std::sin(theta),
                               std::cos(theta));
    const Eigen::Vector3d expected = p1 + (c + s2) * axis;
    EXPECT_NEAR((tip - expected).norm(), 0.0, 1e-9) << seg.transpose();
  }
}

TEST(PccModelTest, BendsTowardTheShortestChamber) {
  const PccModel model;
  // Chamber 1 sits at 90 degrees (+y): shortening it bends the arm toward +y.
  const Eigen::Vector3d tip = model.Tip(L(150, 160, 160, 160, 160, 160));
  EXPECT_GT(tip.y(), 10.0);
  EXPECT_NEAR(tip.x(), 0.0, 1e-9);
}

TEST(PccModelTest, RotatingChamberLengthsRotatesTipBy120Degrees) {
  const PccModel model;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> len(125, 195);
  const Eigen::Matrix3d rz = Eigen::AngleAxisd(2 * kPi / 3, Eigen::Vector3d::UnitZ()).matrix();
  for (int trial = 0; trial < 50; ++trial) {
    Lengths l;
    for (int i = 0; i < 6; ++i) l[i] = len(rng);
    // The chamber at 210 degrees takes what the one at 90 had, and so on around.
    const Lengths rotated = L(l[2], l[0], l[1], l[5], l[3], l[4]);
    EXPECT_NEAR((model.Tip(rotated) - rz * model.Tip(l)).norm(), 0.0, 1e-9);
  }
}

TEST(PccModelTest, NoTwistPitfallValueFromTheNotes) {
  const PccModel model;
  const Eigen::Vector3d tip = model.Tip(L(150, 190, 160, 185, 170, 150));
  EXPECT_NEAR(tip.x(), 222.4, 0.05);
  EXPECT_NEAR(tip.y(), 106.8, 0.05);
  EXPECT_NEAR(tip.z(), 199.0, 0.05);
}

TEST(PccModelTest, JacobianMatchesCentralFiniteDifferences) {
  const PccModel model;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> len(121, 199);
  std::vector<Lengths> poses = {Lengths::Constant(160.0)};  // the straight pose too
  for (int i = 0; i < 30; ++i) {
    Lengths l;
    for (int k = 0; k < 6; ++k) l[k] = len(rng);
    poses.push_back(l);
  }
  for (const Lengths& l : poses) {
    const Jacobian j = model.TipJacobian(l);
    const double h = 1e-5;
    for (int k = 0; k < 6; ++k) {
      Lengths up = l, down = l;
      up[k] += h;
      down[k] -= h;
      const Eigen::Vector3d fd = (model.Tip(up) - model.Tip(down)) / (2 * h);
      EXPECT_NEAR((j.col(k) - fd).norm(), 0.0, 1e-6) << "chamber " << k;
    }
  }
}

TEST(PccModelTest, SensitivityAtStraightStartMatchesNotes) {
  const PccModel model;
  const Jacobian j = model.TipJacobian(model.InitialLengths());
  EXPECT_NEAR(j.col(0).norm(), 8.7, 0.1);
  EXPECT_NEAR(j.col(3).norm(), 2.7, 0.1);
}

TEST(PccModelTest, FramesAgreeWithTipAndBackboneEndsAtTip) {
  const PccModel model;
  const Lengths l = L(150, 190, 160, 185, 170, 150);
  const ArmFrames frames = model.Frames(l);
  EXPECT_NEAR((frames.tip.translation() - model.Tip(l)).norm(), 0.0, 1e-9);
  EXPECT_NEAR((frames.segment2_base.translation() - frames.segment1_tip.translation()).norm(), 20.0,
              1e-9);
  EXPECT_NEAR(
      (frames.tip.linear() * frames.tip.linear().transpose() - Eigen::Matrix3d::Identity()).norm(),
      0.0, 1e-12);
  const auto backbone = model.Backbone(l, 10);
  ASSERT_EQ(backbone.size(), 20u);
  EXPECT_NEAR(backbone.front().norm(), 0.0, 1e-12);
  EXPECT_NEAR((backbone.back() - model.Tip(l)).norm(), 0.0, 1e-9);
}

TEST(ArmParamsTest, InvalidParametersNameTheKey) {
  ArmParams p;
  p.chamber_radius_mm = -1;
  ASSERT_TRUE(p.Validate().has_value());
  EXPECT_NE(p.Validate()->find("arm.chamber_radius_mm"), std::string::npos);
  p = ArmParams();
  p.max_length_mm = 100;
  EXPECT_NE(p.Validate()->find("arm.max_length_mm"), std::string::npos);
  p = ArmParams();
  p.initial_length_mm = 250;
  EXPECT_NE(p.Validate()->find("arm.initial_length_mm"), std::string::npos);
  p = ArmParams();
  p.chamber_radius_mm = 5;  // would let a segment curl past the model's range
  EXPECT_NE(p.Validate()->find("arm.chamber_radius_mm"), std::string::npos);
  p = ArmParams();
  p.connector_mm = std::nan("");
  EXPECT_NE(p.Validate()->find("arm.connector_mm"), std::string::npos);
  EXPECT_FALSE(ArmParams().Validate().has_value());
  EXPECT_THROW(PccModel{p}, std::invalid_argument);
}

}  // namespace
}  // namespace softarm::arm
