#include "libs/calib/excitation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string_view>

#include "libs/actuation/actuator.h"
#include "libs/calib/calibration.h"
#include "libs/calib/csv_fields.h"
#include "libs/config/keys.h"

namespace softarm::calib {
namespace {

// 20 minutes at 10 ms is 120000 rows; more is a mistake (or an attack on memory).
constexpr size_t kMaxRows = 200000;

const char* const kColumns[16] = {"step", "c1", "c2", "c3", "c4", "c5", "c6", "x",
                                  "y",    "z",  "l1", "l2", "l3", "l4", "l5", "l6"};

using internal::SplitFields;
using internal::Trim;

std::string Header(size_t columns) {
  std::string out;
  for (size_t c = 0; c < columns; ++c) {
    if (c > 0) out.push_back(',');
    out.append(kColumns[c]);
  }
  return out;
}

// SplitMix64: portable, so a seed gives the same plan everywhere.
struct SplitMix {
  std::uint64_t state;
  double Uniform() {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    z ^= z >> 31;
    return (static_cast<double>(z >> 11) + 0.5) * 0x1.0p-53;
  }
};

// Builds a command sequence from moves; commands are rounded to 0.01 mm (what a user can
// type and an actuator resolve) and kept in the bounds.
class Program {
 public:
  Program(double lo, double hi, const arm::Lengths& start) : lo_(lo), hi_(hi), current_(start) {}
  const arm::Lengths& current() const { return current_; }
  size_t size() const { return commands_.size(); }

  void Hold(int steps) {
    for (int i = 0; i < steps; ++i) Push(current_);
  }
  // A straight line to `target` with no chamber faster than `rate` mm per step.
  void RampTo(const arm::Lengths& target, double rate) {
    const double distance = (target - current_).cwiseAbs().maxCoeff();
    const int steps = static_cast<int>(std::ceil(distance / rate - 1e-9));
    const arm::Lengths from = current_;
    for (int i = 1; i <= steps; ++i)
      Push(from + (target - from) * (static_cast<double>(i) / steps));
    current_ = Rounded(target);
  }
  void RampChamber(int k, double target, double rate) {
    arm::Lengths t = current_;
    t[k] = target;
    RampTo(t, rate);
  }
  // A step input on chamber k, then a hold.
  void Jump(int k, double target, int hold) {
    current_[k] = target;
    Push(current_);
    Hold(hold - 1);
  }
  std::vector<arm::Lengths> Take(size_t n) {
    commands_.resize(std::min(n, commands_.size()));
    return commands_;
  }

 private:
  arm::Lengths Rounded(const arm::Lengths& l) const {
    arm::Lengths out;
    for (int i = 0; i < 6; ++i) out[i] = std::clamp(std::round(l[i] * 100) / 100, lo_, hi_);
    return out;
  }
  void Push(const arm::Lengths& l) {
    current_ = Rounded(l);
    commands_.push_back(current_);
  }
  double lo_, hi_;
  arm::Lengths current_;
  std::vector<arm::Lengths> commands_;
};

}  // namespace

bool IsDynamicCsv(const std::string& text) {
  size_t pos = 0;
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    const std::string line = Trim(std::string_view(text).substr(pos, end - pos));
    pos = end + 1;
    if (line.empty() || line[0] == '#') continue;
    return SplitFields(line)[0] == "step";
  }
  return false;
}

DynamicLog ParseDynamicLog(const std::string& text, const std::string& source,
                           const arm::ArmParams& bounds) {
  DynamicLog log;
  size_t columns = 0;
  int line_no = 0;
  size_t pos = 0;
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    const std::string line = Trim(std::string_view(text).substr(pos, end - pos));
    pos = end + 1;
    ++line_no;
    const std::string where = source + ":" + std::to_string(line_no) + ": ";
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string> fields = SplitFields(line);
    if (columns == 0) {
      // The columns come in one order; which groups are present is read from the header.
      std::string joined;
      for (size_t i = 0; i < fields.size(); ++i) {
        if (i > 0) joined.push_back(',');
        joined.append(fields[i]);
      }
      for (size_t n : {size_t{16}, size_t{10}, size_t{7}}) {
        if (joined == Header(n)) columns = n;
      }
      if (columns == 0) {
        // Name the first column that is not where it belongs.
        size_t c = 0;
        while (c < fields.size() && c < 16 && fields[c] == kColumns[c]) ++c;
        const std::string what =
            c < 16 ? "column " + std::string(kColumns[c]) + " missing or misplaced"
                   : "unexpected column " + fields[c];
        throw InputError(where + what + ": the header must be '" + Header(7) + "', '" + Header(10) +
                         "' or '" + Header(16) + "', got '" + line + "'");
      }
      log.has_position = columns >= 10;
      log.has_lengths = columns == 16;
      continue;
    }
    if (fields.size() != columns) {
      throw InputError(where + "expected " + std::to_string(columns) + " fields, got " +
                       std::to_string(fields.size()) +
                       (fields.size() < columns
                            ? " (column " + std::string(kColumns[fields.size()]) + " missing)"
                            : ""));
    }
    if (log.rows.size() >= kMaxRows) {
      throw InputError(where + "more than " + std::to_string(kMaxRows) + " rows");
    }
    double v[16] = {};
    for (size_t c = 0; c < columns; ++c) {
      try {
        v[c] = config::ParseFinite(fields[c], 1e9);
      } catch (const std::invalid_argument& e) {
        throw InputError(where + "column " + kColumns[c] + ": " + e.what());
      }
    }
    DynamicRow row;
    row.line = line_no;
    if (v[0] != std::floor(v[0]) || v[0] < 0) {
      throw InputError(where + "column step: " + fields[0] + " is not a step number (0, 1, 2, ..)");
    }
    row.step = static_cast<int>(v[0]);
    if (!log.rows.empty()) {
      const int previous = log.rows.back().step;
      if (row.step <= previous) {
        throw InputError(where + "column step: " + fields[0] + " after step " +
                         std::to_string(previous) + " (steps must rise by 1 per row)");
      }
      if (row.step != previous + 1) {
        throw InputError(where + "column step: " + fields[0] + " after step " +
                         std::to_string(previous) + ": steps " + std::to_string(previous + 1) +
                         ".." + std::to_string(row.step - 1) +
                         " missing (one row per 10 ms control step)");
      }
    }
    for (int k = 0; k < 6; ++k) {
      const double c = v[1 + k];
      if (c < bounds.min_length_mm || c > bounds.max_length_mm) {
        throw InputError(where + "column " + kColumns[1 + k] + ": command " + fields[1 + k] +
                         " mm is outside the chamber bounds [" +
                         config::FormatDouble(bounds.min_length_mm) + ", " +
                         config::FormatDouble(bounds.max_length_mm) + "] mm");
      }
      row.command[k] = c;
    }
    if (log.has_position) row.position = Eigen::Vector3d(v[7], v[8], v[9]);
    if (log.has_lengths) {
      for (int k = 0; k < 6; ++k) {
        const double l = v[10 + k];
        if (!(l > 0 && l <= 2 * bounds.max_length_mm)) {
          throw InputError(where + "column " + kColumns[10 + k] + ": measured length " +
                           fields[10 + k] + " mm is outside (0, " +
                           config::FormatDouble(2 * bounds.max_length_mm) + "] mm");
        }
        row.lengths[k] = l;
      }
    }
    log.rows.push_back(row);
  }
  if (columns == 0) throw InputError(source + ": empty (expected the header " + Header(7) + ")");
  return log;
}

std::string FormatDynamicLog(const DynamicLog& log) {
  std::string out = Header(log.has_lengths ? 16 : log.has_position ? 10 : 7) + "\n";
  char buf[320];
  for (const DynamicRow& r : log.rows) {
    int n =
        std::snprintf(buf, sizeof(buf), "%d,%.2f,%.2f,%.2f,%.2f,%.2f,%.2f", r.step, r.command[0],
                      r.command[1], r.command[2], r.command[3], r.command[4], r.command[5]);
    if (log.has_position) {
      n += std::snprintf(buf + n, sizeof(buf) - n, ",%.4f,%.4f,%.4f", r.position.x(),
                         r.position.y(), r.position.z());
    }
    if (log.has_lengths) {
      for (int k = 0; k < 6; ++k)
        n += std::snprintf(buf + n, sizeof(buf) - n, ",%.4f", r.lengths[k]);
    }
    out.append(buf, n);
    out.push_back('\n');
  }
  return out;
}

std::string FormatPlanCsv(const std::vector<arm::Lengths>& commands) {
  DynamicLog log;
  log.rows.resize(commands.size());
  for (size_t t = 0; t < commands.size(); ++t) {
    log.rows[t].step = static_cast<int>(t);
    log.rows[t].command = commands[t];
  }
  return FormatDynamicLog(log);
}

ExcitationPlan PlanExcitation(const arm::ArmParams& a, double seconds, std::uint64_t seed) {
  if (!(seconds >= kMinPlanSeconds && seconds <= kMaxPlanSeconds)) {
    throw InputError("--plan: a dynamic plan takes " + config::FormatDouble(kMinPlanSeconds) +
                     ".." + config::FormatDouble(kMaxPlanSeconds) + " seconds of arm time, got " +
                     config::FormatDouble(seconds));
  }
  if (auto invalid = a.Validate()) throw InputError(*invalid);
  const double lo = a.min_length_mm, hi = a.max_length_mm, r = a.initial_length_mm;
  // Around the initial length (the static map's reference), as far as both bounds allow.
  const double reach = std::min(r - lo, hi - r);
  const size_t total = static_cast<size_t>(std::llround(seconds / kControlStepSeconds));
  SplitMix rng{seed};
  arm::Lengths rest;
  rest.setConstant(r);
  Program p(lo, hi, rest);
  arm::Lengths bottom;
  bottom.setConstant(lo);

  // 1. A known state: every chamber down to the lower bound (whatever the hysteresis
  // remembered, the plays now sit on their falling branch), a hold, and back up.
  p.Hold(50);
  p.RampTo(bottom, 0.2);
  p.Hold(kHoldSteps);
  p.RampTo(rest, 0.2);
  p.Hold(kHoldSteps);

  // 2. Hold points for the geometry: the static calibration's D-optimal poses, reached at
  // the paper's 1 mm per step and held until the lag has settled (every pose twice over
  // the plan, approached from different places, so the hysteresis shows in the holds too).
  PlanSettings ps;
  ps.poses = 30;
  ps.candidates = 1000;
  ps.seed = seed;
  const std::vector<arm::Lengths> poses = PlanPoses(a, ps).poses;
  const auto holds = [&](size_t first, size_t last) {
    for (size_t i = first; i < last; ++i) {
      p.RampTo(poses[i], kMaxRampMmPerStep);
      p.Hold(150);
    }
    p.RampTo(rest, kMaxRampMmPerStep);
    p.Hold(kHoldSteps);
  };
  holds(0, 15);

  // 3. Per chamber, the others at rest: steps up and down (dead time and lag; signs in a
  // seeded order so no chamber always rises first), then a triangular sweep.
  const auto steps_and_sweeps = [&](std::vector<double> sizes, std::vector<double> amplitudes,
                                    double rate) {
    for (int k = 0; k < 6; ++k) {
      for (double size : sizes) {
        const double s = std::min(size, std::min(reach, kMaxJumpMm));
        const double sign = rng.Uniform() < 0.5 ? 1.0 : -1.0;
        p.Jump(k, r + sign * s, kHoldSteps);
        p.Jump(k, r, kHoldSteps);
        p.Jump(k, r - sign * s, kHoldSteps);
        p.Jump(k, r, kHoldSteps);
      }
      for (double amplitude : amplitudes) {
        const double amp = std::min(amplitude, reach);
        const double sign = rng.Uniform() < 0.5 ? 1.0 : -1.0;
        p.RampChamber(k, r + sign * amp, rate);
        p.Hold(kHoldSteps / 2);
        p.RampChamber(k, r - sign * amp, rate);
        p.Hold(kHoldSteps / 2);
        p.RampChamber(k, r, rate);
        p.Hold(kHoldSteps);
      }
    }
  };
  steps_and_sweeps({3, 10}, {0.75 * reach}, 0.1);
  holds(15, 30);
  steps_and_sweeps({1, 6, 20}, {0.4 * reach, 0.95 * reach}, 0.05);

  // 4. Combined: every chamber on its own triangle wave (seeded amplitude and rate), so
  // the geometry sees all chambers move together, until the plan is full.
  {
    std::array<double, 6> amplitude, rate, phase;
    for (int k = 0; k < 6; ++k) {
      amplitude[k] = reach * (0.5 + 0.45 * rng.Uniform());
      rate[k] = 0.03 + 0.07 * rng.Uniform();
      phase[k] = rng.Uniform();
    }
    arm::Lengths target = rest;
    // Reached from rest at a quarter of the ramp rate, then triangles until the budget is
    // spent (the final return below is added after the cut).
    for (size_t t = 0; p.size() < total; ++t) {
      for (int k = 0; k < 6; ++k) {
        const double period = 4 * amplitude[k] / rate[k];  // steps
        const double u = std::fmod(static_cast<double>(t) / period + phase[k], 1.0);
        const double tri = u < 0.25 ? 4 * u : u < 0.75 ? 2 - 4 * u : 4 * u - 4;  // -1..1
        target[k] = r + amplitude[k] * tri;
      }
      const size_t before = p.size();
      p.RampTo(target, t == 0 ? kMaxRampMmPerStep / 4 : kMaxRampMmPerStep);
      if (p.size() == before) p.Hold(1);
    }
  }

  // 5. Cut to the budget, leaving room to end at rest (the state the next plan, or the
  // user's next run, starts from).
  const size_t tail = static_cast<size_t>(std::ceil(reach * 2 / 0.4)) + kHoldSteps;
  std::vector<arm::Lengths> commands = p.Take(total > 2 * tail ? total - tail : total / 2);
  Program end(lo, hi, commands.back());
  end.RampTo(rest, 0.4);
  if (commands.size() + end.size() < total) {
    end.Hold(static_cast<int>(total - commands.size() - end.size()));
  }
  for (const auto& c : end.Take(total - commands.size())) commands.push_back(c);

  ExcitationPlan plan;
  plan.commands = std::move(commands);
  int run = 1;
  for (size_t t = 1; t < plan.commands.size(); ++t) {
    const double change = (plan.commands[t] - plan.commands[t - 1]).cwiseAbs().maxCoeff();
    if (change == 0) {
      if (++run == kHoldSteps) ++plan.holds;
      continue;
    }
    run = 1;
    // A step input is followed by a hold; a ramp is not.
    const bool jump = t + 1 < plan.commands.size() && plan.commands[t + 1] == plan.commands[t] &&
                      change > kMaxRampMmPerStep + 1e-9;
    if (jump) {
      plan.largest_jump_mm = std::max(plan.largest_jump_mm, change);
    } else {
      plan.largest_ramp_mm_per_step = std::max(plan.largest_ramp_mm_per_step, change);
    }
  }
  return plan;
}

DynamicLog SimulateDynamic(const arm::ArmParams& plant, const actuation::ActuationParams& act,
                           const std::vector<arm::Lengths>& commands, double noise_rms_mm,
                           std::uint64_t seed, bool with_lengths) {
  const arm::PccModel model(plant);
  actuation::ArmActuator actuator(act, plant.initial_length_mm, plant.min_length_mm,
                                  plant.max_length_mm);
  SplitMix rng{seed};
  const double sigma = noise_rms_mm / std::sqrt(3.0);
  // Box-Muller; sigma per coordinate so that the 3-D RMS is noise_rms_mm.
  const auto gauss = [&] {
    return sigma * std::sqrt(-2.0 * std::log(rng.Uniform())) * std::cos(2.0 * M_PI * rng.Uniform());
  };
  DynamicLog log;
  log.has_position = true;
  log.has_lengths = with_lengths;
  const auto chambers = [](const arm::Lengths& l) {
    actuation::ArmActuator::Chambers c;
    for (int k = 0; k < 6; ++k) c[k] = l[k];
    return c;
  };
  if (!commands.empty()) actuator.Rest(chambers(commands[0]));
  int line = 2;
  for (size_t t = 0; t < commands.size(); ++t) {
    const auto& out = actuator.Step(chambers(commands[t]));
    arm::Lengths l;
    for (int k = 0; k < 6; ++k) l[k] = out[k];
    DynamicRow row;
    row.step = static_cast<int>(t);
    row.command = commands[t];
    row.position = model.Tip(l);
    for (int k = 0; k < 3; ++k) row.position[k] += gauss();
    if (with_lengths) {
      // The chamber's actual length: the actuation's output plus the geometry's offset.
      for (int k = 0; k < 6; ++k) row.lengths[k] = l[k] + plant.length_offset_mm[k] + gauss();
    }
    row.line = line++;
    log.rows.push_back(row);
  }
  return log;
}

}  // namespace softarm::calib
