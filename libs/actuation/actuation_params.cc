#include "libs/actuation/actuation_params.h"

#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string_view>
#include <vector>

#include "libs/config/loader.h"

namespace softarm::actuation {
namespace {

using PerChamberCheck = std::function<std::optional<std::string>(double)>;

// A per-chamber key: "x" sets every chamber, "x1,..,x6" each; printed as one number when
// all six agree.
void AddPerChamber(config::Keys<ActuationParams>& keys, const char* name,
                   PerChamber ActuationParams::*field, const char* help, PerChamberCheck check) {
  const auto set = [field](ActuationParams& a, std::string_view text) {
    const std::vector<std::string> parts = config::SplitList(text);
    if (parts.size() != 1 && parts.size() != kChambers) {
      throw std::invalid_argument("expected one number or 6 comma-separated numbers, got " +
                                  std::to_string(parts.size()));
    }
    for (int k = 0; k < kChambers; ++k) {
      (a.*field)[k] =
          config::ParseFinite(parts[parts.size() == 1 ? 0 : k], std::numeric_limits<double>::max());
    }
  };
  const auto get = [field](const ActuationParams& a) {
    const PerChamber& v = a.*field;
    bool same = true;
    for (double x : v) same = same && x == v[0];
    if (same) return config::FormatDouble(v[0]);
    std::string out;
    for (int k = 0; k < kChambers; ++k) {
      if (k > 0) out.push_back(',');
      out.append(config::FormatDouble(v[k]));
    }
    return out;
  };
  keys.AddCustom(name, help, "N|N,..,N", set, get,
                 [field, check](const ActuationParams& a) -> std::optional<std::string> {
                   for (int k = 0; k < kChambers; ++k) {
                     if (auto problem = check((a.*field)[k])) {
                       return "chamber " + std::to_string(k + 1) + ": " + *problem;
                     }
                   }
                   return std::nullopt;
                 });
}

PerChamberCheck Within(double lo, double hi) {
  return [lo, hi](double v) -> std::optional<std::string> {
    if (v >= lo && v <= hi) return std::nullopt;  // false for NaN
    return "must be in [" + config::FormatDouble(lo) + ", " + config::FormatDouble(hi) + "], got " +
           config::FormatDouble(v);
  };
}

}  // namespace

bool ActuationParams::IsIdeal() const {
  for (int k = 0; k < kChambers; ++k) {
    if (dead_time_steps[k] != 0 || lag_steps[k] != 0 || rate_limit_mm[k] != 0 ||
        hysteresis_mm[k] != 0 || map_gain[k] != 1 || map_quadratic_per_mm[k] != 0 ||
        map_cubic_per_mm2[k] != 0) {
      return false;
    }
  }
  return true;
}

std::optional<std::string> ActuationParams::Validate() const {
  static const config::Keys<ActuationParams> keys = ActuationParamsKeys();
  return config::FirstProblem(keys, *this, "actuation.");
}

std::optional<double> MapNotRisingAt(const ActuationParams& params, int chamber, double reference,
                                     double lo, double hi) {
  const double g = params.map_gain[chamber];
  const double q = params.map_quadratic_per_mm[chamber];
  const double c = params.map_cubic_per_mm2[chamber];
  // The slope g + 2 q x + 3 c x^2 is a parabola: its minimum over [a, b] is at an end or
  // at its vertex.
  std::vector<double> points = {lo - reference, hi - reference};
  if (c != 0) points.push_back(-q / (3 * c));
  for (double x : points) {
    if (x < lo - reference || x > hi - reference) continue;
    if (!(g + 2 * q * x + 3 * c * x * x > 0)) return x + reference;
  }
  return std::nullopt;
}

config::Keys<ActuationParams> ActuationParamsKeys() {
  config::Keys<ActuationParams> keys;
  AddPerChamber(keys, "dead_time_steps", &ActuationParams::dead_time_steps,
                "dead time from command to chamber, control steps (fractional; 0: none)",
                Within(0.0, kMaxDeadTimeSteps));
  AddPerChamber(keys, "lag_steps", &ActuationParams::lag_steps,
                "first-order lag time constant, control steps (0: none)", Within(0.0, 1000.0));
  AddPerChamber(keys, "rate_limit_mm", &ActuationParams::rate_limit_mm,
                "largest change of the lagged command per step, mm (0: unlimited)",
                Within(0.0, 1000.0));
  AddPerChamber(keys, "hysteresis_mm", &ActuationParams::hysteresis_mm,
                "width of the hysteresis loop (rising minus falling branch), mm (0: none)",
                Within(0.0, 50.0));
  keys.Add("hysteresis_operators", &ActuationParams::hysteresis_operators,
           "play operators in the Prandtl-Ishlinskii hysteresis (1: one play)",
           config::InRange(1, kMaxPlayOperators));
  AddPerChamber(keys, "map_gain", &ActuationParams::map_gain,
                "static map slope at the arm's initial length (1: nominal)", Within(0.2, 5.0));
  AddPerChamber(keys, "map_quadratic_per_mm", &ActuationParams::map_quadratic_per_mm,
                "static map quadratic coefficient, 1/mm", Within(-0.1, 0.1));
  AddPerChamber(keys, "map_cubic_per_mm2", &ActuationParams::map_cubic_per_mm2,
                "static map cubic coefficient, 1/mm^2", Within(-0.01, 0.01));
  keys.Add("max_command_step_mm", &ActuationParams::max_command_step_mm,
           "largest command change per control step, mm (0: env.max_increment_mm)",
           config::InRange(0.0, 100.0));
  return keys;
}

}  // namespace softarm::actuation
