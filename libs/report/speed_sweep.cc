#include "libs/report/speed_sweep.h"

#include <algorithm>
#include <utility>

#include "libs/arm/pcc_model.h"
#include "libs/env/tasks.h"
#include "libs/report/tables.h"

namespace softarm::report {

std::vector<SweepRow> SpeedSweep(const env::EnvSettings& env,
                                 const std::vector<NamedController>& controllers,
                                 const std::vector<double>& speeds) {
  const arm::PccModel model(env.arm);
  const arm::Lengths start = arm::Lengths::Constant(env.arm.initial_length_mm);
  std::vector<SweepRow> rows;
  for (double speed : speeds) {
    SweepRow row;
    row.speed = speed;
    const std::vector<env::Trajectory> trajectories = env::StandardTrajectories(speed);
    for (const env::Trajectory& t : trajectories) {
      row.peak_rate = std::max(row.peak_rate, eval::PeakChamberRate(model, t, start));
    }
    for (const NamedController& c : controllers) {
      double sum = 0, worst = 0;
      for (const env::Trajectory& t : trajectories) {
        const eval::TaskResult r = eval::RunTrajectory(c.env, t, c.controller);
        sum += r.mean_error_mm;
        worst = std::max(worst, r.max_error_mm);
      }
      row.mean_mm.push_back(sum / static_cast<double>(trajectories.size()));
      row.max_mm.push_back(worst);
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

plot::Figure SpeedSweepFigure(const std::vector<NamedController>& controllers,
                              const std::vector<SweepRow>& rows, double limit_mm_per_step) {
  plot::Figure fig;
  fig.title = "Tracking error vs trajectory speed (paper's lines, circle, helix)";
  plot::Panel mean{"Mean tracking error", "target speed (mm per step)", "mm", {}, true};
  plot::Panel worst{"Largest tracking error", "target speed (mm per step)", "mm", {}, true};
  plot::Panel rate{"Fastest chamber rate the trajectories need (IK along the path)",
                   "target speed (mm per step)",
                   "mm per step",
                   {},
                   true};
  for (size_t c = 0; c < controllers.size(); ++c) {
    plot::Series m{controllers[c].name, {}, {}, "", false, 1.5}, w = m;
    for (const SweepRow& r : rows) {
      m.x.push_back(r.speed);
      m.y.push_back(r.mean_mm[c]);
      w.x.push_back(r.speed);
      w.y.push_back(r.max_mm[c]);
    }
    mean.series.push_back(m);
    worst.series.push_back(w);
  }
  plot::Series need{"needed", {}, {}, "", false, 1.5};
  plot::Series cap{"arm's limit", {}, {}, "black", true, 1.0};
  for (const SweepRow& r : rows) {
    need.x.push_back(r.speed);
    need.y.push_back(r.peak_rate);
    cap.x.push_back(r.speed);
    cap.y.push_back(limit_mm_per_step);
  }
  rate.series = {need, cap};
  fig.panels = {mean, worst, rate};
  return fig;
}

std::string SpeedSweepSection(const std::vector<NamedController>& controllers,
                              const std::vector<SweepRow>& rows, double limit_mm_per_step,
                              std::string* key_values) {
  std::string kv;
  std::string md =
      "## Tracking speed sweep\n\nThe paper's two lines, the circle and the helix at each "
      "target speed (mean of the per-trajectory mean errors / largest error, mm). \"Needed "
      "rate\" is the fastest chamber change (mm per step) that following the trajectories "
      "exactly takes (IK along the path); the arm's limit is " +
      Fixed(limit_mm_per_step) +
      " mm per chamber per step, so above that no controller can keep up.\n\n| speed (mm/step) "
      "| needed rate (mm/step) |";
  for (const NamedController& c : controllers) {
    // Appends, not " " + x: GCC 12 reports a false -Wrestrict on that temporary here.
    md += ' ';
    md += c.name;
    md += " |";
  }
  md += "\n|---:|---:|";
  for (size_t c = 0; c < controllers.size(); ++c) md += "---|";
  md += "\n";
  for (const SweepRow& r : rows) {
    md += "| " + Fixed(r.speed) + " | " + Fixed(r.peak_rate) + " |";
    for (size_t c = 0; c < controllers.size(); ++c) {
      md += ' ';
      md += Fixed(r.mean_mm[c]) + " / " + Fixed(r.max_mm[c]) + " |";
      kv += "sweep.speed_" + Fixed(r.speed) + "." + KeyName(controllers[c].name) +
            ".mean_mm=" + Fixed(r.mean_mm[c], 3) + "\n";
    }
    md += "\n";
    kv += "sweep.speed_" + Fixed(r.speed) + ".needed_rate=" + Fixed(r.peak_rate, 3) + "\n";
  }
  if (key_values != nullptr) *key_values += kv;
  return md;
}

}  // namespace softarm::report
