// Geometry of the two-segment, six-chamber soft arm (piecewise constant curvature).
//
// Contract: plain settings; Validate() returns the first problem as a message that names
// the config key ("arm.<field>"), or nullopt when the parameters are usable by PccModel.
// Defaults are the project's chosen values (see ../shared/notes/arm-model.md): the paper's
// Table 1 is unavailable, so they are chosen, not quoted.
#ifndef SOFTARM_LIBS_ARM_ARM_PARAMS_H_
#define SOFTARM_LIBS_ARM_ARM_PARAMS_H_

#include <array>
#include <optional>
#include <string>

#include "libs/config/keys.h"

namespace softarm::arm {

// Largest bending angle of one segment (rad) that the model accepts. The arc functions
// are evaluated as power series in theta^2, exact to double rounding up to this bound.
inline constexpr double kMaxBendingAngleRad = 4.0;

struct ArmParams {
  // Distance of each chamber's axis from the segment's axis, mm (d in the notes).
  double chamber_radius_mm = 20.0;
  // Shortest chamber length the actuators allow, mm.
  double min_length_mm = 120.0;
  // Longest chamber length the actuators allow, mm (the paper's l_max = 200).
  double max_length_mm = 200.0;
  // Rigid connector between segment 1's tip and segment 2's base, mm.
  double connector_mm = 20.0;
  // Length of every chamber at the start of an episode, mm (straight arm).
  double initial_length_mm = 160.0;

  // The fields below describe one physical arm as `softarm calibrate` fits it; their
  // defaults are the nominal model exactly. Lengths everywhere (bounds, actions, CSVs) are
  // the commanded lengths; tip positions are in the tracker's frame.

  // Chamber distance of segment 2, mm; 0 = the same as chamber_radius_mm (segment 1).
  double chamber_radius2_mm = 0.0;
  // Actual chamber length = commanded length + offset, mm, chambers 1..6.
  std::array<double, 6> length_offset_mm{};
  // The arm's base frame in the tracker frame: p_tracker = R * p_base + base_position_mm,
  // R the rotation vector base_rotation_deg (axis times angle, degrees).
  std::array<double, 3> base_position_mm{};
  std::array<double, 3> base_rotation_deg{};

  // Chamber distance of segment 1 or 2 (segment = 0 or 1), mm.
  double SegmentRadius(int segment) const {
    return segment == 1 && chamber_radius2_mm > 0 ? chamber_radius2_mm : chamber_radius_mm;
  }

  bool operator==(const ArmParams&) const = default;

  // nullopt when valid; otherwise "arm.<key> ..." describing the first violation of
  // ArmParamsKeys()'s rules (each key's range, then one cross-field check).
  std::optional<std::string> Validate() const;

  // Largest bending angle of a segment over the whole length box, rad:
  // 2 (max - min + offset spread) / (3 d) for the smaller d, reached when two chambers sit on
  // one bound and one on the other.
  double MaxBendingAngle() const;
};

// The configuration keys of ArmParams (mounted as "arm.*"): each with its range, and one
// check across them (length box, start length, bending).
config::Keys<ArmParams> ArmParamsKeys();

}  // namespace softarm::arm

#endif  // SOFTARM_LIBS_ARM_ARM_PARAMS_H_
