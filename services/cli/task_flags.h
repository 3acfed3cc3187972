// The task flags of the commands that run a controller on one target or trajectory
// (`softarm play`, `softarm drive`): --target X Y Z with --steps, --trajectory NAME,
// --trajectory-file FILE, --speed, --settle, --start L1..L6, their help and their checks,
// in one place so that the two commands take the same tasks.
//
// Contract: AddTaskFlags() registers the flags on `app` (in play's order). ResolveTask()
// runs after parsing and throws TaskUsageError with the message to print after
// "softarm <command>: " (exit 2); ReadTrajectoryFile() reads a user's CSV
// (services/cli/trajectory_file.h) and throws it naming the file and line. StartLengths()
// gives the start pose, or the message naming --start when a length is out of bounds.
#ifndef SOFTARM_SERVICES_CLI_TASK_FLAGS_H_
#define SOFTARM_SERVICES_CLI_TASK_FLAGS_H_

#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "libs/arm/pcc_model.h"
#include "libs/env/env_settings.h"
#include "libs/env/tasks.h"
#include "libs/util/result.h"

namespace softarm::cli {

// Upper bound on any run's length: a typo like --steps 2000000000 should not allocate
// gigabytes of trace. A million steps is hours of a real arm at the paper's rate.
inline constexpr long long kMaxTaskSteps = 1000000;

class TaskUsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct TaskFlags {
  std::vector<double> target;
  long long steps = 200;
  std::string trajectory;
  std::string trajectory_file;
  double speed = env::kDefaultTrackingSpeed;
  int settle = env::kDefaultSettleSteps;
  std::vector<double> start;
  // To tell a flag given from its default.
  CLI::Option* target_option = nullptr;
  CLI::Option* steps_option = nullptr;
  CLI::Option* trajectory_option = nullptr;
  CLI::Option* file_option = nullptr;
  CLI::Option* speed_option = nullptr;
  CLI::Option* settle_option = nullptr;
  CLI::Option* start_option = nullptr;
};

// One target held for `steps`, or one trajectory (which sets its own length).
struct Task {
  std::optional<Eigen::Vector3d> target;
  std::optional<env::Trajectory> trajectory;
  long long steps = 0;

  int num_steps() const { return trajectory ? trajectory->num_steps() : static_cast<int>(steps); }
  Eigen::Vector3d TargetAt(int step) const {
    return trajectory ? trajectory->TargetAt(step) : *target;
  }
};

void AddTaskFlags(CLI::App& app, TaskFlags& flags);

// How many of --target, --trajectory, --trajectory-file were given.
int GivenTasks(const TaskFlags& flags);
inline constexpr const char* kOneTaskMessage =
    "give exactly one of --target X Y Z, --trajectory NAME, --trajectory-file FILE (see --help)";

// The task of the flags; throws TaskUsageError.
Task ResolveTask(const TaskFlags& flags);

env::Trajectory ReadTrajectoryFile(const std::string& path, int settle_steps);

// The straight arm, or --start's lengths when they lie within the arm's bounds; else the
// message ("--start: length 3 (250 mm) is outside ...").
util::Result<arm::Lengths> StartLengths(const TaskFlags& flags, const env::EnvSettings& env);

}  // namespace softarm::cli

#endif  // SOFTARM_SERVICES_CLI_TASK_FLAGS_H_
