// Model mismatch: a policy and the IK baseline on arms whose chamber radius, connector or
// length bounds differ from the training arm (one parameter at a time), open loop and
// closed loop (see eval::EvalSettings::plant_arm), and the markdown table of the result.
//
// Contract: RobustnessStudy is deterministic and single-threaded; it runs the suite 4
// times per valid variant (a few seconds per variant for a 128x128 actor), without
// traces. An arm that fails ArmParams::Validate is reported, not evaluated.
#ifndef SOFTARM_LIBS_REPORT_ROBUSTNESS_H_
#define SOFTARM_LIBS_REPORT_ROBUSTNESS_H_

#include <functional>
#include <string>
#include <vector>

#include "libs/arm/arm_params.h"
#include "libs/env/env_settings.h"
#include "libs/eval/evaluation.h"
#include "libs/report/tables.h"

namespace softarm::report {

// One arm that differs from the training arm in one parameter; no field: the training
// arm itself (the reference row).
struct RobustnessVariant {
  std::string parameter;  // ArmParams field name; "(training arm)" for the reference row
  double factor = 1.0;
  std::function<double&(arm::ArmParams&)> field;
};

// The reference row, then chamber_radius_mm, connector_mm, min_length_mm and
// max_length_mm at x0.90, x0.95, x1.05 and x1.10.
std::vector<RobustnessVariant> StandardRobustnessVariants();

struct RobustnessRow {
  std::string parameter;
  double factor = 1.0;
  bool reference = false;  // the training arm
  double value = 0;        // the changed parameter's value (not for the reference row)
  std::string invalid;     // why the arm is invalid; then the summaries are empty
  HeldOutSummary policy_open, policy_closed, ik_open, ik_told;
};

// Called with "robustness <parameter> x<factor>" before each variant is evaluated.
using Progress = std::function<void(const std::string&)>;

std::vector<RobustnessRow> RobustnessStudy(const env::EnvSettings& training,
                                           const eval::Controller& policy,
                                           const eval::EvalSettings& es,
                                           const std::vector<RobustnessVariant>& variants,
                                           const Progress& progress = {});

// The markdown section (heading included); appends
// "robustness.<param>_x<factor>.<field>=<value>" lines to `key_values` (may be null).
std::string RobustnessSection(const env::EnvSettings& training,
                              const std::vector<RobustnessRow>& rows, const eval::EvalSettings& es,
                              std::string* key_values);

}  // namespace softarm::report

#endif  // SOFTARM_LIBS_REPORT_ROBUSTNESS_H_
