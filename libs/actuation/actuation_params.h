// What lies between a chamber command and the chamber's length on a hydraulic arm, per
// chamber: a dead time, a first-order lag (valve, pump, hose), a rate limit, rate-
// independent hysteresis (a play operator, or a Prandtl-Ishlinskii sum of several) and a
// static polynomial map from the hysteresis output to the chamber's rest length
// (../shared/notes/actuation.md). Commands are length-equivalent, in mm: the length the
// nominal (ideal) actuation promises, so the ideal model is the identity and every
// result on it is today's, bit for bit.
//
// Contract: plain settings; the keys (mounted as "actuation.*") hold every rule, and
// Validate() returns the first problem naming its key, or nullopt. The map's
// monotonicity over the arm's length range is checked where the range is known
// (actuator.h, env::EnvSettings).
#ifndef SOFTARM_LIBS_ACTUATION_ACTUATION_PARAMS_H_
#define SOFTARM_LIBS_ACTUATION_ACTUATION_PARAMS_H_

#include <array>
#include <optional>
#include <string>

#include "libs/config/keys.h"

namespace softarm::actuation {

inline constexpr int kChambers = 6;
// Longest dead time the model keeps commands for, control steps (80 ms at 10 ms).
inline constexpr int kMaxDeadTimeSteps = 8;
// Most play operators in the Prandtl-Ishlinskii sum.
inline constexpr int kMaxPlayOperators = 8;

// One value per chamber, 1..6.
using PerChamber = std::array<double, kChambers>;

inline constexpr PerChamber Uniform(double v) { return {v, v, v, v, v, v}; }

struct ActuationParams {
  // Dead time, control steps (fractional: the delayed command is interpolated between
  // steps, so the fit sees a smooth parameter). 0: none.
  PerChamber dead_time_steps = Uniform(0.0);
  // First-order lag time constant, control steps: y += (1 - exp(-1/tau)) (u - y). 0: none.
  PerChamber lag_steps = Uniform(0.0);
  // Largest change of the lagged command per step, mm. 0: unlimited.
  PerChamber rate_limit_mm = Uniform(0.0);
  // Width of the hysteresis loop, mm: the gap between the rising and the falling branch
  // at one command, as a user measures it. 0: none.
  PerChamber hysteresis_mm = Uniform(0.0);
  // Play operators in the Prandtl-Ishlinskii sum: 1 is one play of half-width
  // hysteresis_mm / 2 (a parallelogram loop); n > 1 are n plays of half-widths
  // hysteresis_mm i / (n + 1), i = 1..n, with equal weights (a loop with rounded corners,
  // as wide at its middle as one play).
  int hysteresis_operators = 1;
  // Static map from hysteresis output h to length, around the reference r (the arm's
  // initial length): l = r + g (h - r) + q (h - r)^2 + k (h - r)^3.
  PerChamber map_gain = Uniform(1.0);
  PerChamber map_quadratic_per_mm = Uniform(0.0);
  PerChamber map_cubic_per_mm2 = Uniform(0.0);
  // Largest command change per control step (an action of +-1), mm. 0: the paper's
  // length increment (env.max_increment_mm). A controller that must lead a lag needs more.
  double max_command_step_mm = 0.0;

  // True when every element is the identity: commands are lengths, at once.
  bool IsIdeal() const;
  bool operator==(const ActuationParams&) const = default;

  std::optional<std::string> Validate() const;
};

// The configuration keys (mounted as "actuation.*"); per-chamber keys take one number for
// every chamber or six comma-separated numbers.
config::Keys<ActuationParams> ActuationParamsKeys();

// The first point of [lo, hi] (mm, lengths) where the static map of `chamber` has a slope
// <= 0, or nullopt when it rises across the whole range; `reference` is the map's r.
std::optional<double> MapNotRisingAt(const ActuationParams& params, int chamber, double reference,
                                     double lo, double hi);

}  // namespace softarm::actuation

#endif  // SOFTARM_LIBS_ACTUATION_ACTUATION_PARAMS_H_
