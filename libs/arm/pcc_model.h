// Forward kinematics and Jacobian of the two-segment PCC soft arm.
//
// Every function takes the *commanded* chamber lengths and returns positions in the
// tracker frame: the arm's per-chamber length offsets and base pose (ArmParams) are applied
// here, so fk, ik, the environments, play and the evaluation all see the same arm. With the
// default ArmParams the two frames coincide and the offsets are zero.
//
// Contract: PccModel is immutable after construction and safe to share across threads.
// The constructor throws std::invalid_argument (message naming the config key) when the
// parameters fail ArmParams::Validate(). Lengths outside the bounds are evaluated as given
// (the model is defined there too); callers that need the bounds use Clamp().
#ifndef SOFTARM_LIBS_ARM_PCC_MODEL_H_
#define SOFTARM_LIBS_ARM_PCC_MODEL_H_

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "libs/arm/arm_params.h"
#include "libs/arm/pcc_kernel.h"

namespace softarm::arm {

inline constexpr int kNumChambers = 6;

using Lengths = Eigen::Matrix<double, kNumChambers, 1>;
using Jacobian = Eigen::Matrix<double, 3, kNumChambers>;

// Frames along the arm, all expressed in the tracker frame (for the default base pose the
// arm's base frame: z up the straight arm).
struct ArmFrames {
  Eigen::Isometry3d segment1_tip;   // end of segment 1
  Eigen::Isometry3d segment2_base;  // after the connector
  Eigen::Isometry3d tip;            // end of segment 2
};

class PccModel {
 public:
  explicit PccModel(const ArmParams& params = ArmParams());

  const ArmParams& params() const { return params_; }

  // Every chamber at the initial length (the straight start pose).
  Lengths InitialLengths() const;

  // The base frame's pose in the tracker frame (from base_position_mm, base_rotation_deg).
  const Eigen::Isometry3d& base() const { return base_; }
  // The constants of kernel::PlacedTip() for this arm (for batched evaluation).
  const kernel::ArmConstants& constants() const { return constants_; }

  // Tip position (mm) for six commanded chamber lengths (mm).
  Eigen::Vector3d Tip(const Lengths& lengths) const;

  ArmFrames Frames(const Lengths& lengths) const;

  // d tip / d lengths, exact to rounding (forward-mode automatic differentiation of the
  // same kernel as Tip(), so the two can never disagree).
  Jacobian TipJacobian(const Lengths& lengths) const;

  // Points along both backbones from the base to the tip, `points_per_segment` per arc
  // (>= 2), for plotting the arm's shape.
  std::vector<Eigen::Vector3d> Backbone(const Lengths& lengths, int points_per_segment) const;

  Lengths Clamp(const Lengths& lengths) const;
  bool WithinBounds(const Lengths& lengths) const;

 private:
  ArmParams params_;
  Eigen::Isometry3d base_;
  kernel::ArmConstants constants_;
};

// The base pose of `params` as an isometry (rotation vector in degrees).
Eigen::Isometry3d BasePose(const ArmParams& params);

}  // namespace softarm::arm

#endif  // SOFTARM_LIBS_ARM_PCC_MODEL_H_
