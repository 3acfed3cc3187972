// Dynamic identification: fits the actuation (per chamber: dead time, lag, hysteresis
// width, static map gain and quadratic) together with the static calibration's geometry
// (d1, d2, connector, offsets, base pose) to a log of commands and measured tips
// (excitation.h), with the model in the loop: the commanded sequence is simulated through
// libs/actuation and libs/arm and compared with the measured tip at every row.
//
// Parameters (kNumDynamicParams): the 15 of calibration.h (same order), then per chamber
// k = 1..6 seven: actuation.dead_time_steps[k], lag_steps[k], hysteresis_mm[k],
// map_gain[k], map_quadratic_per_mm[k], map_cubic_per_mm2[k], rate_limit_mm[k]. A
// chamber's rate limit is fitted only when the start has one (0, none, is a point no
// derivative moves from; a warning says so, and another when the residuals after the
// step inputs suggest one); the number of play operators is the start's.
//
// Contract
// - Identify() is Levenberg-Marquardt with the Jacobian by the chain rule: d tip / d
//   chamber length from the geometry's exact Jacobian (calibration.h ParamJacobian),
//   d chamber length / d actuation parameter by central finite differences of that
//   chamber's simulation alone. Parameters stay inside their keys' ranges (steps are
//   projected) and the static map must rise over the length bounds.
// - Initialisation: the rows before the log's return to a known state (every chamber
//   at its lowest command) are not fitted; the geometry comes from the static Fit() on the
//   hold points (runs of >= kHoldSteps unchanged commands, the tip averaged over each
//   run's second half); dead time, lag and hysteresis from a coarse grid, shared by the
//   chambers (when the start gives none of them).
// - Throws InputError (exit 2) for a log without x,y,z, with fewer than 10 rows per
//   fitted parameter or fewer than 15 hold points, for a start that fails its keys' rules,
//   or a fit that does not converge. Single-threaded, deterministic, never writes files.
#ifndef SOFTARM_LIBS_CALIB_IDENTIFICATION_H_
#define SOFTARM_LIBS_CALIB_IDENTIFICATION_H_

#include <array>
#include <string>
#include <vector>

#include "libs/actuation/actuation_params.h"
#include "libs/calib/calibration.h"
#include "libs/calib/excitation.h"

namespace softarm::calib {

inline constexpr int kChamberParams = 7;
inline constexpr int kNumDynamicParams = kNumParams + 6 * kChamberParams;
// What `calibrate --out` writes as actuation.max_command_step_mm when the fitted actuation
// is not ideal: a controller that leads a lag needs larger command steps than the paper's
// 1 mm length increment (issue 27).
inline constexpr double kFittedCommandStepMm = 4;

// The config key of a parameter, e.g. "actuation.lag_steps[2]" (chambers 1-based).
std::string DynamicParamName(int index);
// "mm", "deg", "steps", "1" or "1/mm".
const char* DynamicParamUnit(int index);

std::array<double, kNumDynamicParams> DynamicParamVector(const arm::ArmParams& arm,
                                                         const actuation::ActuationParams& act);

struct IdentifySettings {
  int max_iterations = 100;
  // Converged when a step lowers the cost by less than this fraction.
  double relative_tolerance = 1e-10;
  // As FitSettings::condition_limit, on the column-scaled Jacobian of all parameters.
  double condition_limit = 1e4;
};

struct IdentifyResult {
  arm::ArmParams arm;
  actuation::ActuationParams actuation;
  std::array<double, kNumDynamicParams> initial{};  // after the initialisation
  std::array<double, kNumDynamicParams> value{};
  // sigma^2 (J^T J)^-1, sigma^2 = SSR / (residuals - parameters); +inf where not
  // identifiable.
  std::array<double, kNumDynamicParams> standard_error{};  // 0 where not fitted
  std::array<bool, kNumDynamicParams> fitted{};
  int fitted_count = 0;
  Residuals residuals;       // |measured - model| tip, per fitted row
  double length_rms_mm = 0;  // l1..l6 residual RMS (0 without those columns)
  double sigma_mm = 0;       // per-coordinate noise estimate
  int iterations = 0;
  int rank = 0;
  double condition = 0;
  int holds = 0;             // hold points the geometry was initialised from
  int first_fitted_row = 0;  // index into the log's rows
  std::vector<std::string> warnings;
};

IdentifyResult Identify(const DynamicLog& log, const arm::ArmParams& start_arm,
                        const actuation::ActuationParams& start_actuation,
                        const IdentifySettings& settings = IdentifySettings());

// A config file: a comment header, every arm.* key (as ArmConfigText), the actuation.*
// keys that differ from the defaults, and actuation.max_command_step_mm =
// kFittedCommandStepMm when the actuation is not ideal and it is not set already.
std::string DynamicConfigText(const arm::ArmParams& arm, const actuation::ActuationParams& act,
                              const std::string& comment);

}  // namespace softarm::calib

#endif  // SOFTARM_LIBS_CALIB_IDENTIFICATION_H_
