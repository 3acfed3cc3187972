#include "services/cli/task_flags.h"

#include <filesystem>
#include <sstream>

#include "libs/util/atomic_file.h"
#include "libs/wire/limits.h"
#include "services/cli/trajectory_file.h"

namespace softarm::cli {

void AddTaskFlags(CLI::App& app, TaskFlags& o) {
  o.target_option = app.add_option("--target", o.target, "hold this target (mm) for --steps")
                        ->expected(3)
                        ->type_name("X Y Z");
  o.steps_option = app.add_option("--steps", o.steps, "steps of a --target run")
                       ->capture_default_str()
                       ->check(CLI::Range(1LL, kMaxTaskSteps));
  o.trajectory_option = app.add_option("--trajectory", o.trajectory, "track a standard trajectory")
                            ->type_name("NAME");
  o.file_option = app.add_option("--trajectory-file", o.trajectory_file,
                                 "track a CSV of timed points (step,x,y,z)")
                      ->type_name("FILE");
  o.speed_option = app.add_option("--speed", o.speed, "speed along --trajectory, mm per step")
                       ->capture_default_str()
                       ->check(CLI::PositiveNumber);
  o.settle_option =
      app.add_option("--settle", o.settle, "steps at the trajectory's first point before it moves")
          ->capture_default_str()
          ->check(CLI::Range(0, static_cast<int>(kMaxTaskSteps)));
  o.start_option =
      app.add_option("--start", o.start, "start from these chamber lengths (mm), not straight")
          ->expected(6)
          ->type_name("L1 L2 L3 L4 L5 L6");
}

int GivenTasks(const TaskFlags& o) {
  return (o.target_option->count() > 0) + (o.trajectory_option->count() > 0) +
         (o.file_option->count() > 0);
}

env::Trajectory ReadTrajectoryFile(const std::string& path, int settle_steps) {
  const util::Result<std::string> text = util::ReadFile(path, wire::kMaxTrajectoryFileBytes);
  if (!text.ok()) throw TaskUsageError("--trajectory-file: " + text.error().message());
  util::Result<env::Trajectory> parsed =
      ParseTrajectoryCsv(*text, std::filesystem::path(path).stem().string(), settle_steps);
  if (!parsed.ok()) {
    throw TaskUsageError("--trajectory-file " + path + ":" + parsed.error().message());
  }
  return std::move(parsed).value();
}

Task ResolveTask(const TaskFlags& o) {
  auto given = [](const CLI::Option* option) { return option->count() > 0; };
  if (GivenTasks(o) != 1) throw TaskUsageError(kOneTaskMessage);
  Task task;
  task.steps = o.steps;
  if (given(o.target_option)) {
    task.target = Eigen::Vector3d(o.target[0], o.target[1], o.target[2]);
    if (given(o.speed_option) || given(o.settle_option)) {
      throw TaskUsageError("--speed and --settle apply to trajectories, not to --target");
    }
    return task;
  }
  if (given(o.steps_option)) {
    throw TaskUsageError("--steps applies to --target; a trajectory sets its own length");
  }
  if (!o.trajectory.empty()) {
    try {
      task.trajectory = env::TrajectoryByName(o.trajectory, o.speed, o.settle);
    } catch (const std::invalid_argument& e) {
      throw TaskUsageError(std::string("--trajectory: ") + e.what());
    }
  } else {
    if (given(o.speed_option)) {
      throw TaskUsageError("--speed applies to --trajectory; a trajectory file sets its timing");
    }
    task.trajectory = ReadTrajectoryFile(o.trajectory_file, o.settle);
  }
  return task;
}

util::Result<arm::Lengths> StartLengths(const TaskFlags& o, const env::EnvSettings& env) {
  arm::Lengths start = arm::PccModel(env.arm).InitialLengths();
  if (o.start_option->count() == 0) return start;
  for (int k = 0; k < arm::kNumChambers; ++k) {
    start[k] = o.start[k];
    if (!(start[k] >= env.arm.min_length_mm && start[k] <= env.arm.max_length_mm)) {
      std::ostringstream message;
      message << "--start: length " << k + 1 << " (" << start[k]
              << " mm) is outside the arm's bounds [" << env.arm.min_length_mm << ", "
              << env.arm.max_length_mm << "] mm";
      return util::BadInput(message.str());
    }
  }
  return start;
}

}  // namespace softarm::cli
