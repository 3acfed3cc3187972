#include "libs/arm/pcc_model.h"

#include <cmath>
#include <stdexcept>
#include <unsupported/Eigen/AutoDiff>

#include "libs/arm/pcc_kernel.h"

namespace softarm::arm {
namespace {

Eigen::Isometry3d ToIsometry(const kernel::SegmentTransform<double>& s) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() << s.r[0], s.r[1], s.r[2], s.r[3], s.r[4], s.r[5], s.r[6], s.r[7], s.r[8];
  t.translation() << s.p[0], s.p[1], s.p[2];
  return t;
}

}  // namespace

Eigen::Isometry3d BasePose(const ArmParams& params) {
  const Eigen::Vector3d w =
      Eigen::Vector3d(params.base_rotation_deg[0], params.base_rotation_deg[1],
                      params.base_rotation_deg[2]) *
      (M_PI / 180.0);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  // Exactly the identity for a zero rotation (AngleAxis of a zero axis is not defined).
  if (w.norm() > 0) t.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
  t.translation() << params.base_position_mm[0], params.base_position_mm[1],
      params.base_position_mm[2];
  return t;
}

PccModel::PccModel(const ArmParams& params) : params_(params) {
  if (auto error = params_.Validate()) throw std::invalid_argument(*error);
  base_ = BasePose(params_);
  constants_.radius1 = params_.SegmentRadius(0);
  constants_.radius2 = params_.SegmentRadius(1);
  constants_.connector = params_.connector_mm;
  for (int i = 0; i < kNumChambers; ++i) constants_.offset[i] = params_.length_offset_mm[i];
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) constants_.rot[3 * r + c] = base_.linear()(r, c);
    constants_.pos[r] = base_.translation()[r];
  }
}

Lengths PccModel::InitialLengths() const { return Lengths::Constant(params_.initial_length_mm); }

Eigen::Vector3d PccModel::Tip(const Lengths& lengths) const {
  Eigen::Vector3d tip;
  kernel::PlacedTip(lengths.data(), constants_, tip.data());
  return tip;
}

ArmFrames PccModel::Frames(const Lengths& commanded) const {
  const Lengths l = commanded + Eigen::Map<const Lengths>(constants_.offset);
  const Eigen::Isometry3d t1 =
      base_ * ToIsometry(kernel::Segment(l[0], l[1], l[2], constants_.radius1));
  const Eigen::Isometry3d t2 = ToIsometry(kernel::Segment(l[3], l[4], l[5], constants_.radius2));
  ArmFrames frames;
  frames.segment1_tip = t1;
  frames.segment2_base = t1 * Eigen::Translation3d(0, 0, params_.connector_mm);
  frames.tip = frames.segment2_base * t2;
  return frames;
}

Jacobian PccModel::TipJacobian(const Lengths& lengths) const {
  using Dual = Eigen::AutoDiffScalar<Eigen::Matrix<double, kNumChambers, 1>>;
  Dual l[kNumChambers];
  for (int i = 0; i < kNumChambers; ++i) {
    l[i] = Dual(lengths[i], kNumChambers, i);
  }
  Dual tip[3];
  kernel::PlacedTip(l, constants_, tip);
  Jacobian j;
  for (int r = 0; r < 3; ++r) j.row(r) = tip[r].derivatives().transpose();
  return j;
}

std::vector<Eigen::Vector3d> PccModel::Backbone(const Lengths& commanded,
                                                int points_per_segment) const {
  if (points_per_segment < 2) throw std::invalid_argument("points_per_segment must be >= 2");
  const Lengths l = commanded + Eigen::Map<const Lengths>(constants_.offset);
  std::vector<Eigen::Vector3d> points;
  points.reserve(2 * points_per_segment);
  // A fraction t of a constant-curvature arc is the same arc with every length scaled
  // by t, so the kernel itself traces the backbone.
  for (int i = 0; i < points_per_segment; ++i) {
    const double t = static_cast<double>(i) / (points_per_segment - 1);
    const auto s = kernel::Segment(t * l[0], t * l[1], t * l[2], constants_.radius1);
    points.push_back(base_ * Eigen::Vector3d(s.p[0], s.p[1], s.p[2]));
  }
  const Eigen::Isometry3d base2 = Frames(commanded).segment2_base;
  for (int i = 0; i < points_per_segment; ++i) {
    const double t = static_cast<double>(i) / (points_per_segment - 1);
    const auto s = kernel::Segment(t * l[3], t * l[4], t * l[5], constants_.radius2);
    points.push_back(base2 * Eigen::Vector3d(s.p[0], s.p[1], s.p[2]));
  }
  return points;
}

Lengths PccModel::Clamp(const Lengths& lengths) const {
  return lengths.cwiseMax(params_.min_length_mm).cwiseMin(params_.max_length_mm);
}

bool PccModel::WithinBounds(const Lengths& lengths) const {
  return (lengths.array() >= params_.min_length_mm).all() &&
         (lengths.array() <= params_.max_length_mm).all();
}

}  // namespace softarm::arm
