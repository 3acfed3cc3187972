// Tracking error against trajectory speed: the paper's two lines, the circle and the
// helix at each target speed, for each controller, next to the fastest chamber rate that
// following them exactly needs (IK along the path) and the arm's limit.
//
// Contract: SpeedSweep is deterministic and single-threaded (one trajectory at a time,
// with traces); the figure and the section are pure.
#ifndef SOFTARM_LIBS_REPORT_SPEED_SWEEP_H_
#define SOFTARM_LIBS_REPORT_SPEED_SWEEP_H_

#include <string>
#include <vector>

#include "libs/env/env_settings.h"
#include "libs/eval/evaluation.h"
#include "libs/plot/svg_chart.h"

namespace softarm::report {

// A controller under comparison and the settings it runs on (a policy's observation
// scaling is its own).
struct NamedController {
  std::string name;
  eval::Controller controller;
  env::EnvSettings env;
};

struct SweepRow {
  double speed = 0;
  double peak_rate = 0;                 // mm per step, max over the trajectories
  std::vector<double> mean_mm, max_mm;  // per controller, in the order given
};

// `env`'s arm gives the needed rate; each controller runs on its own settings.
std::vector<SweepRow> SpeedSweep(const env::EnvSettings& env,
                                 const std::vector<NamedController>& controllers,
                                 const std::vector<double>& speeds);

// Mean and largest error per controller, and needed rate against `limit_mm_per_step`.
plot::Figure SpeedSweepFigure(const std::vector<NamedController>& controllers,
                              const std::vector<SweepRow>& rows, double limit_mm_per_step);

// The markdown section (heading included); appends "sweep.speed_<s>.<name>.mean_mm" and
// "sweep.speed_<s>.needed_rate" lines to `key_values`.
std::string SpeedSweepSection(const std::vector<NamedController>& controllers,
                              const std::vector<SweepRow>& rows, double limit_mm_per_step,
                              std::string* key_values);

}  // namespace softarm::report

#endif  // SOFTARM_LIBS_REPORT_SPEED_SWEEP_H_
