#include "services/cli/calibrate_rig.h"

#include <unistd.h>

#include <Eigen/Core>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <span>
#include <vector>

#include "libs/calib/calibration.h"
#include "libs/calib/excitation.h"
#include "libs/util/atomic_file.h"
#include "services/cli/rig_session.h"

namespace softarm::cli {
namespace {

// A pose whose applied command still changes after this many steps is a rig that does
// not settle (a rate limit this slow would take minutes over the arm's range).
constexpr int kMaxApproachSteps = 10000;

std::span<const double> View(const arm::Lengths& l) { return {l.data(), 6}; }

arm::Lengths Applied(const proto::RigState& s) {
  arm::Lengths a;
  for (int k = 0; k < 6; ++k) a[k] = s.applied_mm(k);
  return a;
}

util::Status Write(const std::string& path, const std::string& text) {
  return util::WriteFileAtomically(path, text);
}

util::Result<std::string> RecordStatic(services::RigClient& rig, const services::RunConfig& config,
                                       const arm::ArmParams& arm, const RigCalibrationSettings& s) {
  calib::PlanSettings ps;
  ps.poses = s.plan;
  ps.candidates = s.candidates;
  ps.seed = s.seed;
  calib::Plan plan;
  try {
    plan = calib::PlanPoses(arm, ps, s.noise_mm);
  } catch (const std::exception& e) {
    return util::BadInput(std::string("--plan: ") + e.what());
  }
  const int average = std::max(1, std::min(s.average_steps, s.hold_steps));
  std::cout << "calibrate --rig: " << plan.poses.size() << " poses (seed " << s.seed
            << "), each held " << s.hold_steps << " steps once applied, the tip averaged over "
            << average << "\n"
            << std::flush;
  std::vector<calib::Measurement> measurements;
  for (size_t i = 0; i < plan.poses.size(); ++i) {
    const arm::Lengths& pose = plan.poses[i];
    std::optional<arm::Lengths> previous;
    int held = -1;  // steps since applied
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    int tips = 0;
    arm::Lengths applied = pose;
    for (int step = 0; held < s.hold_steps; ++step) {
      util::Result<proto::RigState> state = rig.Step(View(pose), s.timeout);
      if (!state.ok()) {
        return std::move(state).error().WithContext("pose " + std::to_string(i + 1));
      }
      applied = Applied(*state);
      if (held < 0) {
        // Applied: the pose itself, or what the envelope lets through once it stops moving.
        const bool reached = (applied - pose).cwiseAbs().maxCoeff() < 1e-6 ||
                             (previous && (applied - *previous).cwiseAbs().maxCoeff() < 1e-9);
        previous = applied;
        if (reached) held = 0;
        if (step > kMaxApproachSteps) {
          return util::Unavailable("pose " + std::to_string(i + 1) +
                                   ": the rig's applied command " + "still changes after " +
                                   std::to_string(kMaxApproachSteps) + " steps");
        }
        continue;
      }
      ++held;
      if (held > s.hold_steps - average && state->tip_mm_size() == 3) {
        sum += Eigen::Vector3d(state->tip_mm(0), state->tip_mm(1), state->tip_mm(2));
        ++tips;
      }
    }
    if (tips == 0) {
      return util::Unavailable("pose " + std::to_string(i + 1) + ": no measurement in the last " +
                               std::to_string(average) + " steps of its hold (stale)");
    }
    measurements.push_back({applied, sum / tips, 0});
    if ((i + 1) % std::max<size_t>(1, plan.poses.size() / 10) == 0) {
      std::cout << "calibrate --rig: pose " << i + 1 << "/" << plan.poses.size() << "\n"
                << std::flush;
    }
  }
  const std::string path = RigLogPath(s.out, false);
  SOFTARM_RETURN_IF_ERROR(Write(path, "# recorded through the rig of run '" + config.run_id +
                                          "' by `softarm calibrate --rig --plan " +
                                          std::to_string(s.plan) + "`\n" +
                                          calib::FormatMeasurements(measurements)));
  return path;
}

util::Result<std::string> RecordDynamic(services::RigClient& rig, const services::RunConfig& config,
                                        const arm::ArmParams& arm,
                                        const RigCalibrationSettings& s) {
  calib::ExcitationPlan plan;
  try {
    plan = calib::PlanExcitation(arm, s.plan, s.seed);
  } catch (const std::exception& e) {
    return util::BadInput(std::string("--plan: ") + e.what());
  }
  std::cout << "calibrate --rig --dynamic: " << plan.commands.size() << " control steps ("
            << plan.commands.size() * calib::kControlStepSeconds << " s of arm time, seed "
            << s.seed << "), sent in lock-step\n"
            << std::flush;
  calib::DynamicLog log;
  log.has_position = true;
  log.has_lengths = true;
  int stale = 0;
  const size_t tenth = std::max<size_t>(1, plan.commands.size() / 10);
  for (size_t t = 0; t < plan.commands.size(); ++t) {
    util::Result<proto::RigState> state = rig.Step(View(plan.commands[t]), s.timeout);
    if (!state.ok()) return std::move(state).error().WithContext("step " + std::to_string(t));
    calib::DynamicRow row;
    row.step = static_cast<int>(t);
    row.command = Applied(*state);
    if (state->tip_mm_size() == 3) {
      row.position = {state->tip_mm(0), state->tip_mm(1), state->tip_mm(2)};
    } else {
      ++stale;
    }
    if (state->lengths_mm_size() == 6) {
      for (int k = 0; k < 6; ++k) row.lengths[k] = state->lengths_mm(k);
    } else {
      log.has_lengths = false;
    }
    log.rows.push_back(row);
    if ((t + 1) % tenth == 0) {
      std::cout << "calibrate --rig --dynamic: step " << t + 1 << "/" << plan.commands.size()
                << "\n"
                << std::flush;
    }
  }
  if (stale > 0) {
    return util::Unavailable(std::to_string(stale) + " of " + std::to_string(log.rows.size()) +
                             " steps had no measurement (stale); the dynamic fit needs the tip "
                             "at every step: check the tracker and rig.measurement_timeout_ms");
  }
  const std::string path = RigLogPath(s.out, true);
  SOFTARM_RETURN_IF_ERROR(
      Write(path, "# recorded through the rig of run '" + config.run_id +
                      "' by `softarm calibrate --rig --dynamic --plan " + std::to_string(s.plan) +
                      "` (seed " + std::to_string(s.seed) + ")\n" + calib::FormatDynamicLog(log)));
  return path;
}

}  // namespace

std::string RigLogPath(const std::string& out, bool dynamic) {
  const std::filesystem::path p(out);
  return (p.parent_path() /
          (p.stem().string() + (dynamic ? ".rig_dynamic.csv" : ".rig_static.csv")))
      .string();
}

util::Result<std::string> RecordThroughRig(const services::RunConfig& config,
                                           const arm::ArmParams& arm,
                                           const RigCalibrationSettings& settings) {
  SOFTARM_ASSIGN_OR_RETURN(
      RigSession session,
      OpenRig(config, "calibrate-" + std::to_string(::getpid()), settings.timeout));
  util::Result<std::string> path = settings.dynamic
                                       ? RecordDynamic(*session.client, config, arm, settings)
                                       : RecordStatic(*session.client, config, arm, settings);
  // Release the rig whatever happened (a faulted or e-stopped rig ignores it).
  (void)session.client->Finish();
  return path;
}

}  // namespace softarm::cli
