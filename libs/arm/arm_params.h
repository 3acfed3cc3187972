// Geometry of the two-segment, six-chamber soft arm (piecewise constant curvature).
//
// Contract: plain settings; Validate() returns the first problem as a message that names
// the config key ("arm.<field>"), or nullopt when the parameters are usable by PccModel.
// Defaults are the project's chosen values (see ../shared/notes/arm-model.md): the paper's
// Table 1 is unavailable, so they are chosen, not quoted.
#ifndef SOFTARM_LIBS_ARM_ARM_PARAMS_H_
#define SOFTARM_LIBS_ARM_ARM_PARAMS_H_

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

  // nullopt when valid; otherwise "arm.<key> ..." describing the first violation.
  std::optional<std::string> Validate() const;

  // Largest bending angle of a segment over the whole length box, rad:
  // 2 (max - min) / (3 d), reached when two chambers sit on one bound and one on the other.
  double MaxBendingAngle() const;
};

// The configuration keys of ArmParams (mounted as "arm.*"), with Validate() as check.
config::Keys<ArmParams> ArmParamsKeys();

}  // namespace softarm::arm

#endif  // SOFTARM_LIBS_ARM_ARM_PARAMS_H_
