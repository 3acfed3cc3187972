// Dynamic calibration data: the excitation plan a user sends to the arm (chamber commands
// at the 10 ms control step), the log that comes back (the same rows with the tracked tip
// and, where the lab has them, measured chamber lengths), and a synthetic arm that
// answers a plan (`softarm calibrate --dynamic --plan`, `--simulate`; docs/calibration.md).
//
// Row semantics: row t carries the command sent at control step t and the tip (and
// lengths) measured after that step, i.e. after actuation::Step(c_t). The arm is at rest
// at the first row's command before the first step.
//
// Contract
// - PlanExcitation() is deterministic for (arm, seconds, seed); every command lies in
//   [min_length_mm, max_length_mm] (to 0.01 mm); commands change by at most
//   kMaxRampMmPerStep per step except the step inputs, which jump by at most
//   kMaxJumpMm once and then hold. Throws InputError for seconds outside
//   [kMinPlanSeconds, kMaxPlanSeconds] or an invalid arm.
// - ParseDynamicLog() accepts `step,c1,..,c6` optionally followed by `x,y,z` and then
//   optionally by `l1,..,l6` (blank lines and `#` comments skipped), and throws InputError
//   naming the line (and column) of the first problem: a wrong or missing column, a
//   missing or extra field, a non-numeric or non-finite value, a step that is not an
//   integer, a step that does not follow the previous one by exactly 1 (missing or
//   non-monotone steps), a command outside the chamber bounds, a measured length outside
//   (0, 2 max_length_mm].
// - SimulateDynamic() runs the commands through actuation::ArmActuator and arm::PccModel
//   and adds Gaussian tracker noise; deterministic for a seed.
#ifndef SOFTARM_LIBS_CALIB_EXCITATION_H_
#define SOFTARM_LIBS_CALIB_EXCITATION_H_

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "libs/actuation/actuation_params.h"
#include "libs/arm/pcc_model.h"

namespace softarm::calib {

inline constexpr double kControlStepSeconds = 0.01;
inline constexpr double kMinPlanSeconds = 60;    // enough hold points for the geometry
inline constexpr double kMaxPlanSeconds = 1200;  // 20 minutes of arm time
// The sweeps and the moves between hold points change a command by at most this per step
// (the paper's 1 mm length increment); a step input jumps by at most kMaxJumpMm.
inline constexpr double kMaxRampMmPerStep = 1.0;
inline constexpr double kMaxJumpMm = 20.0;
// A hold: commands unchanged for at least this many steps (the geometry's static points).
inline constexpr int kHoldSteps = 100;

inline constexpr const char* kPlanHeader = "step,c1,c2,c3,c4,c5,c6";

struct DynamicRow {
  int step = 0;
  arm::Lengths command;                                // mm, length-equivalent
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // tip, tracker frame, mm
  arm::Lengths lengths = arm::Lengths::Zero();         // measured chamber lengths, mm
  int line = 0;                                        // 1-based CSV line (0: synthetic)
};

struct DynamicLog {
  std::vector<DynamicRow> rows;
  bool has_position = false;  // x,y,z columns
  bool has_lengths = false;   // l1..l6 columns
};

// True when the first non-blank, non-comment line's first field is `step`.
bool IsDynamicCsv(const std::string& text);

DynamicLog ParseDynamicLog(const std::string& text, const std::string& source,
                           const arm::ArmParams& bounds);
// The columns the log has, positions and lengths to 4 decimals, commands to 2.
std::string FormatDynamicLog(const DynamicLog& log);

struct ExcitationPlan {
  std::vector<arm::Lengths> commands;  // one per control step
  int holds = 0;                       // runs of >= kHoldSteps unchanged commands
  double largest_jump_mm = 0;
  double largest_ramp_mm_per_step = 0;  // over the changes that are not step inputs
};

// A plan of `seconds` of arm time: a return to a known state (every chamber down to the
// lower bound and back, which wipes the hysteresis' memory), D-optimal hold points
// (geometry), per-chamber steps up and down of several sizes (dead time, lag), slow
// triangular sweeps in both directions at several amplitudes and two rates (hysteresis,
// static map, and rate-independence), combined sweeps of all chambers, and a return to
// the initial length. Shorter plans keep the front of this order.
ExcitationPlan PlanExcitation(const arm::ArmParams& arm, double seconds, std::uint64_t seed);
// `step,c1..c6`, commands to 0.01 mm.
std::string FormatPlanCsv(const std::vector<arm::Lengths>& commands);

// The log of `plant` (geometry and actuation) answering `commands`: 3-D RMS tracker noise
// `noise_rms_mm` on x,y,z, and with `with_lengths` the chamber lengths with per-chamber
// noise `noise_rms_mm / sqrt(3)`. Throws std::invalid_argument for an actuation that
// ArmActuator refuses.
DynamicLog SimulateDynamic(const arm::ArmParams& plant, const actuation::ActuationParams& act,
                           const std::vector<arm::Lengths>& commands, double noise_rms_mm,
                           std::uint64_t seed, bool with_lengths = false);

}  // namespace softarm::calib

#endif  // SOFTARM_LIBS_CALIB_EXCITATION_H_
