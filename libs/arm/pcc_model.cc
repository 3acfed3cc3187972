#include "libs/arm/pcc_model.h"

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

PccModel::PccModel(const ArmParams& params) : params_(params) {
  if (auto error = params_.Validate()) throw std::invalid_argument(*error);
}

Lengths PccModel::InitialLengths() const { return Lengths::Constant(params_.initial_length_mm); }

Eigen::Vector3d PccModel::Tip(const Lengths& lengths) const {
  Eigen::Vector3d tip;
  kernel::Tip(lengths.data(), params_.chamber_radius_mm, params_.connector_mm, tip.data());
  return tip;
}

ArmFrames PccModel::Frames(const Lengths& l) const {
  const double d = params_.chamber_radius_mm;
  const Eigen::Isometry3d t1 = ToIsometry(kernel::Segment(l[0], l[1], l[2], d));
  const Eigen::Isometry3d t2 = ToIsometry(kernel::Segment(l[3], l[4], l[5], d));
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
  kernel::Tip(l, params_.chamber_radius_mm, params_.connector_mm, tip);
  Jacobian j;
  for (int r = 0; r < 3; ++r) j.row(r) = tip[r].derivatives().transpose();
  return j;
}

std::vector<Eigen::Vector3d> PccModel::Backbone(const Lengths& l, int points_per_segment) const {
  if (points_per_segment < 2) throw std::invalid_argument("points_per_segment must be >= 2");
  const double d = params_.chamber_radius_mm;
  std::vector<Eigen::Vector3d> points;
  points.reserve(2 * points_per_segment);
  // A fraction t of a constant-curvature arc is the same arc with every length scaled
  // by t, so the kernel itself traces the backbone.
  for (int i = 0; i < points_per_segment; ++i) {
    const double t = static_cast<double>(i) / (points_per_segment - 1);
    const auto s = kernel::Segment(t * l[0], t * l[1], t * l[2], d);
    points.emplace_back(s.p[0], s.p[1], s.p[2]);
  }
  const Eigen::Isometry3d base2 = Frames(l).segment2_base;
  for (int i = 0; i < points_per_segment; ++i) {
    const double t = static_cast<double>(i) / (points_per_segment - 1);
    const auto s = kernel::Segment(t * l[3], t * l[4], t * l[5], d);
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
