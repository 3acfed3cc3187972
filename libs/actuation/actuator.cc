#include "libs/actuation/actuator.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "libs/config/keys.h"

namespace softarm::actuation {
namespace {

constexpr int kHistory = kMaxDeadTimeSteps + 2;

double Delayed(const ChamberModel& m, const ChamberState& s) {
  const double newer = s.history[(s.head - m.history_whole + kHistory) % kHistory];
  if (m.history_frac == 0) return newer;
  const double older = s.history[(s.head - m.history_whole - 1 + 2 * kHistory) % kHistory];
  return (1 - m.history_frac) * newer + m.history_frac * older;
}

}  // namespace

double ChamberModel::Map(double h) const {
  const double x = h - reference;
  return reference + x * (gain + x * (quadratic + x * cubic));
}

double ChamberModel::InverseMap(double length) const {
  if (gain == 1 && quadratic == 0 && cubic == 0) return length;
  // The map rises over the arm's range (checked at construction); Newton from the linear
  // guess, kept inside a bracket that bisection shrinks when a step leaves it.
  double lo = reference - 400, hi = reference + 400;
  double h = reference + (length - reference) / gain;
  for (int i = 0; i < 60; ++i) {
    const double f = Map(h) - length;
    if (std::abs(f) < 1e-12) break;
    if (f > 0)
      hi = h;
    else
      lo = h;
    const double x = h - reference;
    const double slope = gain + 2 * quadratic * x + 3 * cubic * x * x;
    double next = slope > 0 ? h - f / slope : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    h = next;
  }
  return h;
}

ChamberModel MakeChamberModel(const ActuationParams& p, int k, double reference) {
  ChamberModel m;
  const double dead = p.dead_time_steps[k];
  m.history_whole = static_cast<int>(std::floor(dead));
  m.history_frac = dead - m.history_whole;
  m.lag_alpha = p.lag_steps[k] > 0 ? 1 - std::exp(-1 / p.lag_steps[k]) : 1.0;
  m.rate_limit = p.rate_limit_mm[k];
  if (p.hysteresis_mm[k] > 0) {
    m.plays = p.hysteresis_operators;
    for (int i = 0; i < m.plays; ++i) {
      m.radius[i] = p.hysteresis_mm[k] * (i + 1) / (m.plays + 1);
    }
  }
  m.reference = reference;
  m.gain = p.map_gain[k];
  m.quadratic = p.map_quadratic_per_mm[k];
  m.cubic = p.map_cubic_per_mm2[k];
  return m;
}

void Rest(const ChamberModel& m, double command, ChamberState& s) {
  s.history.fill(command);
  s.head = 0;
  s.lag = command;
  s.play.fill(command);
  s.command = command;
  s.direction = 0;
  s.length = m.Map(command);
}

double HysteresisOutput(const ChamberModel& m, const ChamberState& s) {
  if (m.plays == 0) return s.lag;
  double sum = 0;
  for (int i = 0; i < m.plays; ++i) sum += s.play[i];
  return sum / m.plays;
}

double Step(const ChamberModel& m, double command, ChamberState& s) {
  s.head = (s.head + 1) % kHistory;
  s.history[s.head] = command;
  if (command != s.command) s.direction = command > s.command ? 1.0 : -1.0;
  s.command = command;
  double change = m.lag_alpha * (Delayed(m, s) - s.lag);
  if (m.rate_limit > 0) change = std::clamp(change, -m.rate_limit, m.rate_limit);
  s.lag += change;
  for (int i = 0; i < m.plays; ++i) {
    s.play[i] = std::clamp(s.play[i], s.lag - m.radius[i], s.lag + m.radius[i]);
  }
  s.length = m.Map(HysteresisOutput(m, s));
  return s.length;
}

ArmActuator::ArmActuator(const ActuationParams& params, double reference, double lo, double hi)
    : params_(params), ideal_(params.IsIdeal()) {
  if (auto problem = params.Validate()) throw std::invalid_argument(*problem);
  for (int k = 0; k < kChambers; ++k) {
    if (auto where = MapNotRisingAt(params, k, reference, lo, hi)) {
      throw std::invalid_argument(
          "actuation.map_gain, actuation.map_quadratic_per_mm, actuation.map_cubic_per_mm2: "
          "chamber " +
          std::to_string(k + 1) + "'s static map does not rise at " + config::FormatDouble(*where) +
          " mm (it must rise over arm.min_length_mm.."
          "arm.max_length_mm)");
    }
    models_[k] = MakeChamberModel(params, k, reference);
    horizon_ = std::max(horizon_, models_[k].history_whole + 1);
  }
  Chambers rest;
  rest.fill(reference);
  Rest(rest);
}

void ArmActuator::Rest(const Chambers& commands) {
  for (int k = 0; k < kChambers; ++k) {
    actuation::Rest(models_[k], commands[k], states_[k]);
    lengths_[k] = states_[k].length;
  }
}

void ArmActuator::RestAt(const Chambers& lengths) {
  Chambers commands;
  for (int k = 0; k < kChambers; ++k) commands[k] = models_[k].InverseMap(lengths[k]);
  Rest(commands);
}

const ArmActuator::Chambers& ArmActuator::Step(const Chambers& commands) {
  for (int k = 0; k < kChambers; ++k) {
    lengths_[k] = actuation::Step(models_[k], commands[k], states_[k]);
  }
  return lengths_;
}

void ArmActuator::set_state(int k, const ChamberState& s) {
  states_[k] = s;
  lengths_[k] = s.length;
}

double ArmActuator::PredictiveCommand(int k, double desired, double lo, double hi,
                                      int settle_steps) const {
  const ChamberModel& m = models_[k];
  const auto predict = [&](double u) {
    ChamberState s = states_[k];
    for (int i = 0; i < horizon_ + settle_steps; ++i) actuation::Step(m, u, s);
    return s.length;
  };
  // The predicted length rises with u (every stage is monotone), flat inside the
  // hysteresis band: find the band of u that reaches `desired` (or the end closest to it),
  // then take the point of it nearest the last command.
  const double tolerance = 1e-6;
  if (predict(lo) >= desired - tolerance) return lo;
  if (predict(hi) <= desired + tolerance) return hi;
  // Smallest u with predict(u) >= desired - tol, largest with predict(u) <= desired + tol.
  double a = lo, b = hi;
  for (int i = 0; i < 32; ++i) {
    const double mid = 0.5 * (a + b);
    (predict(mid) >= desired - tolerance ? b : a) = mid;
  }
  const double band_lo = b;
  a = lo;
  b = hi;
  for (int i = 0; i < 32; ++i) {
    const double mid = 0.5 * (a + b);
    (predict(mid) <= desired + tolerance ? a : b) = mid;
  }
  const double band_hi = std::max(a, band_lo);
  return std::clamp(states_[k].command, band_lo, band_hi);
}

}  // namespace softarm::actuation
