// `softarm play`: runs a trained policy (or the IK baseline) open loop on the arm model
// for one target or trajectory and prints the chamber-length schedule a physical arm
// would be sent, as CSV, with a summary on stderr and optionally a Fig. 2/3-style plot.
// The arm is the policy's; --config FILE (or arm.* flags) gives the baseline's arm and,
// with a policy, must be the policy's arm (services/cli/arm_options.h).
#include <Eigen/Core>
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "libs/arm/ik.h"
#include "libs/arm/pcc_model.h"
#include "libs/env/env_settings.h"
#include "libs/env/tasks.h"
#include "libs/eval/evaluation.h"
#include "libs/plot/eval_figures.h"
#include "libs/plot/svg_chart.h"
#include "libs/policy/policy_controller.h"
#include "libs/policy/policy_file.h"
#include "libs/util/atomic_file.h"
#include "libs/util/numbers.h"
#include "libs/wire/limits.h"
#include "services/cli/arm_options.h"
#include "services/cli/commands.h"
#include "services/cli/task_flags.h"

namespace softarm::cli {
namespace {

constexpr const char* kCsvHeader =
    "step,l1,l2,l3,l4,l5,l6,x,y,z,target_x,target_y,target_z,error,c1,c2,c3,c4,c5,c6";
// Steady-state window of a position run (the evaluation suite's), shortened for short runs.
constexpr int kSteadyStateWindow = 50;

// Usage errors found while reading the command line or the trajectory file; the message
// is printed after "softarm play: " and the exit code is kExitUsage.
using UsageError = TaskUsageError;

struct PlayOptions {
  std::string policy;
  TaskFlags task;
  bool baseline = false;
  bool compensator = false;
  std::string plot;
  std::string out;
  std::unique_ptr<ArmOptions> arm;
};

std::string CsvRows(const eval::TaskResult& result) {
  std::string out = std::string(kCsvHeader) + "\n";
  char buf[64];
  auto add = [&](double v) {
    // Four decimals: 0.1 um, far below the arm's actuation resolution, yet exact enough
    // that re-running fk on a row reproduces its tip.
    std::snprintf(buf, sizeof(buf), ",%.4f", v);
    out += buf;
  };
  for (size_t s = 0; s < result.trace.size(); ++s) {
    const eval::StepTrace& t = result.trace[s];
    out += std::to_string(s + 1);
    for (int k = 0; k < arm::kNumChambers; ++k) add(t.lengths[k]);
    for (int k = 0; k < 3; ++k) add(t.tip[k]);
    for (int k = 0; k < 3; ++k) add(t.target[k]);
    add(t.error_mm);
    for (int k = 0; k < arm::kNumChambers; ++k) add(t.commands[k]);
    out += "\n";
  }
  return out;
}

constexpr const char* kDescription =
    "TASK is one of: --target X Y Z | --trajectory NAME | --trajectory-file FILE, with\n"
    "--policy FILE or --baseline.\n\n"
    "Runs a policy file open loop on the arm model (the policy's own arm and observation\n"
    "scaling) and prints the schedule a physical arm would be sent, as CSV:\n"
    "  step,l1,l2,l3,l4,l5,l6,x,y,z,target_x,target_y,target_z,error,c1,c2,c3,c4,c5,c6\n"
    "one row per step from step 1, lengths and positions in mm after the step's action:\n"
    "c1..c6 are the commands to send, l1..l6 the chamber lengths the model predicts\n"
    "(the same with ideal actuation).\n"
    "A summary (final, steady-state or tracking error) goes to stderr.\n\n"
    "--trajectory NAME: paper_line_1, paper_line_2, circle, helix.\n"
    "--trajectory-file FILE: CSV with header step,x,y,z and integer steps strictly\n"
    "  increasing from 0; targets are interpolated linearly between the points.\n"
    "  Repeated points hold a target (step 0 and 100 at A, 101 and 200 at B: a sequence\n"
    "  of two held targets).\n"
    "--start L1 .. L6: start from these chamber lengths (mm, within the arm's bounds)\n"
    "  instead of the straight arm.\n"
    "--baseline: run the damped-least-squares IK baseline instead (on the policy's arm\n"
    "  when --policy is given, else on the --config arm, else on the default arm), to\n"
    "  compare. With actuation dynamics (actuation.*) it is quasi-static: it sends the\n"
    "  static map's inverse of its lengths.\n"
    "--compensator: the model-based compensator instead (inverts the actuation model:\n"
    "  leads the lag past the dead time, crosses the hysteresis band); the IK baseline\n"
    "  with ideal actuation.\n"
    "--config FILE (e.g. the arm.conf `softarm calibrate` writes) and --arm.* flags: the\n"
    "  arm (and environment) of --baseline. A policy runs on the arm it was trained for:\n"
    "  with --policy, an arm given this way must be that arm, else nothing runs (exit 2).\n\n"
    "Exit codes: 0 ok, 1 unreadable/invalid policy file or unwritable output,\n"
    "2 usage or configuration error (a bad trajectory file, a bad --config file or key,\n"
    "an arm other than the policy's).";

}  // namespace

int RunPlay(const PlayOptions& o) {
  std::optional<Eigen::Vector3d> target;
  std::optional<env::Trajectory> trajectory;
  const long long steps = o.task.steps;
  try {
    if (GivenTasks(o.task) != 1) throw UsageError(kOneTaskMessage);
    if (o.baseline && o.compensator) {
      throw UsageError("--baseline and --compensator exclude each other");
    }
    if (!o.baseline && !o.compensator && o.policy.empty()) {
      throw UsageError(
          "--policy FILE is required (or --baseline for the IK baseline, --compensator for "
          "the model-based compensator)");
    }
    Task task = ResolveTask(o.task);
    target = task.target;
    trajectory = std::move(task.trajectory);
  } catch (const UsageError& e) {
    std::cerr << "softarm play: " << e.what() << "\n";
    return kExitUsage;
  } catch (const std::invalid_argument& e) {
    std::cerr << "softarm play: " << e.what() << "\n";
    return kExitUsage;
  }

  // Read before the policy: a bad file or key is a usage error, whatever the policy.
  std::optional<services::RunConfig> config;
  if (o.arm->Given()) {
    config = o.arm->Load("play");
    if (!config) return kExitUsage;
  }
  // The policy's environment defines its observation scaling and action size; the
  // baseline without a policy runs on the configured arm, or the default one.
  env::EnvSettings env_settings;
  if (config) env_settings = config->trainer.env;
  std::optional<policy::LoadedPolicy> loaded;
  if (!o.policy.empty()) {
    util::Result<policy::LoadedPolicy> read = policy::LoadPolicyFile(o.policy);
    if (!read.ok()) {
      std::cerr << "softarm play: --policy: " << read.error().message() << "\n";
      return kExitFailure;
    }
    loaded = std::move(read).value();
    if (config) {
      if (const std::optional<std::string> conflict =
              o.arm->PolicyArmConflict(*config, loaded->env.arm)) {
        std::cerr << "softarm play: " << *conflict << "\n";
        return kExitUsage;
      }
    }
    env_settings = loaded->env;
  }
  const arm::PccModel model(env_settings.arm);
  const util::Result<arm::Lengths> start_lengths = StartLengths(o.task, env_settings);
  if (!start_lengths.ok()) {
    std::cerr << "softarm play: " << start_lengths.error().message() << "\n";
    return kExitUsage;
  }
  const arm::Lengths& start = *start_lengths;
  const eval::Controller controller =
      o.compensator ? eval::CompensatorController()
      : o.baseline  ? eval::IkBaselineController(model, env_settings.max_increment_mm)
                    : policy::PolicyController(loaded->actor);
  const std::string controller_name =
      o.compensator ? "compensator" : (o.baseline ? "IK baseline" : "policy");

  eval::TaskResult result;
  std::string task_title;
  if (target) {
    const arm::IkResult ik = arm::SolveIk(model, *target, start);
    if (!ik.reached) {
      std::cerr << "softarm play: warning: target is " << ik.error_mm
                << " mm from the closest point the arm model can reach\n";
    }
    const int window = std::min<int>(kSteadyStateWindow, static_cast<int>(steps));
    result = eval::RunPositionFrom(env_settings, {"target", *target}, static_cast<int>(steps),
                                   window, start, controller);
    char buf[96];
    std::snprintf(buf, sizeof(buf), "target (%g, %g, %g) mm", target->x(), target->y(),
                  target->z());
    task_title = buf;
  } else {
    result = eval::RunTrajectoryFrom(env_settings, *trajectory, start, controller);
    task_title = "trajectory " + trajectory->name();
  }

  const std::string csv = CsvRows(result);
  if (!o.out.empty()) {
    if (const util::Status written = util::WriteFileAtomically(o.out, csv); !written.ok()) {
      std::cerr << "softarm play: --out: " << written.error().message() << "\n";
      return kExitFailure;
    }
  } else {
    std::cout << csv << std::flush;
  }
  if (!o.plot.empty()) {
    plot::TraceFigureSettings fs;
    fs.title = task_title + " (" + controller_name + ")";
    fs.threshold_mm = env_settings.reward.success_threshold_mm;
    fs.settle_steps = trajectory ? trajectory->settle_steps() : 0;
    if (const util::Status written =
            plot::WriteSvg(o.plot, plot::TraceFigure({{controller_name, &result}}, fs));
        !written.ok()) {
      std::cerr << "softarm play: --plot: " << written.error().message() << "\n";
      return kExitFailure;
    }
  }

  char line[256];
  if (target) {
    std::snprintf(line, sizeof(line),
                  "play: %s, %s, %zu steps: final_error_mm=%.4f steady_state_error_mm=%.4f "
                  "(last %d steps) steps_to_reach=%d success=%s\n",
                  controller_name.c_str(), task_title.c_str(), result.trace.size(),
                  result.final_error_mm, result.steady_state_error_mm,
                  std::min<int>(kSteadyStateWindow, static_cast<int>(steps)), result.steps_to_reach,
                  result.success ? "yes" : "no");
  } else {
    std::snprintf(line, sizeof(line),
                  "play: %s, %s, %zu steps: mean_tracking_error_mm=%.4f "
                  "max_tracking_error_mm=%.4f (after %d settle steps) final_error_mm=%.4f\n",
                  controller_name.c_str(), task_title.c_str(), result.trace.size(),
                  result.mean_error_mm, result.max_error_mm, trajectory->settle_steps(),
                  result.final_error_mm);
  }
  std::cerr << line;
  return kExitOk;
}

void AddPlayCommand(CLI::App& root, CommandTable& table) {
  auto o = std::make_shared<PlayOptions>();
  CLI::App* app = AddSubcommand(
      root, "play", "run a policy on the arm model: chamber-length schedule as CSV", kDescription);
  app->add_option("--policy", o->policy, "policy file (softarm.proto.PolicyFile) to run")
      ->type_name("FILE");
  AddTaskFlags(*app, o->task);
  app->add_flag("--baseline", o->baseline, "run the IK baseline instead of the policy");
  app->add_flag("--compensator", o->compensator,
                "run the model-based actuation compensator instead of the policy");
  app->add_option("--plot", o->plot, "also write tip vs target and error over time as SVG")
      ->type_name("FILE.svg");
  app->add_option("--out", o->out, "write the CSV here instead of stdout")->type_name("FILE.csv");
  o->arm = std::make_unique<ArmOptions>(*app);
  table.Bind(app, [o] { return RunPlay(*o); });
}

}  // namespace softarm::cli
