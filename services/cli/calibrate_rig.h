// `softarm calibrate --rig`: the measurements of a calibration taken through the run's
// rig (softarm-rig) instead of by hand, for the existing fit (calibrate_command.cc).
//
//   static  (--plan N): the D-optimal pose plan of `calibrate --plan N`; each pose is
//           commanded until the rig applies it (or stops changing what it applies: its
//           envelope), held `hold_steps` more, and the tip averaged over the last
//           `average_steps`; written as `l1..l6,x,y,z` (the applied commands).
//   dynamic (--dynamic --plan SECONDS): the excitation plan of `calibrate --dynamic
//           --plan SECONDS` (libs/calib/excitation.h) sent in lock-step, one command per
//           control step; written as the dynamic log `step,c1..c6,x,y,z[,l1..l6]` (the
//           applied commands, the tip after the step, the lengths when the driver
//           reports them).
// The log goes beside --out (RigLogPath()), and the caller fits it as `calibrate
// --measurements LOG --out arm.conf` would.
//
// Contract: RecordThroughRig() blocks for the plan's arm time (lock-step: as fast as the
// rig answers), releases the rig at the end whatever happened, and returns the log's path
// or an error (util::Result): no rig, a step not answered, a fault or e-stop
// (kUnavailable, naming the pose or step), a static pose without one measurement or a
// dynamic log with a stale step (kUnavailable: the fit needs every tip), the log not
// writable (kIo). Nothing is written on failure. Prints one progress line per tenth.
#ifndef SOFTARM_SERVICES_CLI_CALIBRATE_RIG_H_
#define SOFTARM_SERVICES_CLI_CALIBRATE_RIG_H_

#include <chrono>
#include <cstdint>
#include <string>

#include "libs/arm/arm_params.h"
#include "libs/util/result.h"
#include "services/common/run_config.h"

namespace softarm::cli {

struct RigCalibrationSettings {
  bool dynamic = false;
  int plan = 0;  // poses (static) or seconds (dynamic)
  std::uint64_t seed = 1;
  int candidates = 4000;
  double noise_mm = 0.2;
  // Static: steps a pose is held once applied, and how many of the last are averaged.
  int hold_steps = 100;
  int average_steps = 20;
  std::chrono::milliseconds timeout{2000};
  std::string out;  // the arm.conf to be fitted
};

// "<out's folder>/<out's stem>.rig_static.csv" or ".rig_dynamic.csv".
std::string RigLogPath(const std::string& out, bool dynamic);

util::Result<std::string> RecordThroughRig(const services::RunConfig& config,
                                           const arm::ArmParams& arm,
                                           const RigCalibrationSettings& settings);

}  // namespace softarm::cli

#endif  // SOFTARM_SERVICES_CLI_CALIBRATE_RIG_H_
