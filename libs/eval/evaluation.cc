#include "libs/eval/evaluation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <stdexcept>

#include "libs/arm/ik.h"
#include "libs/env/actuated_ik.h"

namespace softarm::eval {
namespace {

// env.max_steps' range (libs/env/env_settings.cc).
constexpr int kMaxEvalEpisodeSteps = 1'000'000;

// The evaluation runs with the training settings except that reaching does not end
// the episode and no time limit intervenes.
env::EnvSettings EvalEnvSettings(const env::EnvSettings& base, int steps) {
  env::EnvSettings s = base;
  s.terminate_on_success = false;
  // One step more than the task, so that truncation never ends it, within the key's
  // range (env.max_steps <= 1 000 000): a task of a million steps ends at its last step.
  s.max_steps = std::clamp(steps + 1, 1, kMaxEvalEpisodeSteps);
  // The suite sets every start and target itself.
  s.start = env::StartMode::kStraight;
  s.motion.moving_fraction = 0;
  return s;
}

struct Run {
  std::vector<std::vector<double>> errors;  // [task][step]
  std::vector<std::vector<StepTrace>> traces;
};

// Steps `num_tasks` envs together; target_at(task, step) gives each step's target. With a
// plant arm a second batch receives the same actions and is the one measured.
Run RunBatch(const env::EnvSettings& settings, const EvalSettings& eval, int num_tasks, int steps,
             const std::function<Eigen::Vector3d(int, int)>& target_at,
             const Controller& controller, const arm::Lengths* start = nullptr) {
  const env::EnvSettings model_settings = EvalEnvSettings(settings, steps);
  env::BatchedReachEnv model(model_settings, num_tasks, 1);
  std::unique_ptr<env::BatchedReachEnv> plant;
  if (eval.plant_arm || eval.plant_actuation) {
    env::EnvSettings plant_settings = model_settings;
    if (eval.plant_arm) plant_settings.arm = *eval.plant_arm;
    if (eval.plant_actuation) plant_settings.actuation = *eval.plant_actuation;
    // The plant's own random resets are never used; keep its settings valid.
    auto& region = plant_settings.task_region;
    region.whole_arm = true;
    plant = std::make_unique<env::BatchedReachEnv>(plant_settings, num_tasks, 1);
  }
  const env::BatchedReachEnv& measured = plant ? *plant : model;
  const env::BatchedReachEnv& observed = plant && eval.plant_feedback ? *plant : model;
  for (int t = 0; t < num_tasks; ++t) {
    if (start) {
      model.ResetTo(t, *start, target_at(t, 0));
      if (plant) plant->ResetTo(t, *start, target_at(t, 0));
    } else {
      model.Reset(t, target_at(t, 0));
      if (plant) plant->Reset(t, target_at(t, 0));
    }
  }
  Run run;
  run.errors.assign(num_tasks, std::vector<double>(steps));
  run.traces.resize(num_tasks);
  std::vector<float> actions(static_cast<size_t>(num_tasks) * env::kActionDim);
  std::vector<float> plant_actions(actions.size());
  for (int step = 0; step < steps; ++step) {
    controller(observed, actions);
    model.Step(actions);
    if (plant && eval.plant_feedback) {
      plant->Step(actions);
    } else if (plant) {
      // Open loop the schedule is the model's commands: the plant is sent each one
      // (through its own actuation) unless its own bounds stop it. Clamping is
      // 1-Lipschitz, so the increment that gets there is never larger than the model's own.
      const arm::ArmParams& p = plant->settings().arm;
      for (int t = 0; t < num_tasks; ++t) {
        const arm::Lengths want =
            model.commands(t).cwiseMax(p.min_length_mm).cwiseMin(p.max_length_mm);
        const arm::Lengths delta = (want - plant->commands(t)) / plant->settings().CommandStepMm();
        for (int k = 0; k < env::kActionDim; ++k) {
          plant_actions[static_cast<size_t>(t) * env::kActionDim + k] =
              static_cast<float>(delta[k]);
        }
      }
      plant->Step(plant_actions);
    }
    for (int t = 0; t < num_tasks; ++t) {
      run.errors[t][step] = measured.distances()[t];
      if (eval.keep_traces) {
        run.traces[t].push_back({measured.lengths(t), model.commands(t), measured.tip(t),
                                 measured.target(t), measured.distances()[t]});
      }
      if (step + 1 < steps) {
        model.SetTarget(t, target_at(t, step + 1));
        if (plant) plant->SetTarget(t, target_at(t, step + 1));
      }
    }
  }
  return run;
}

// Scores err[begin, end) as one position task.
TaskResult PositionResult(const std::string& name, const std::vector<double>& all, int window,
                          double threshold, size_t begin = 0, size_t end = 0) {
  if (end == 0) end = all.size();
  const std::vector<double> err(all.begin() + begin, all.begin() + end);
  TaskResult r;
  r.name = name;
  const int steps = static_cast<int>(err.size());
  for (int s = 0; s < steps; ++s) {
    if (err[s] <= threshold) {
      r.steps_to_reach = s + 1;
      break;
    }
  }
  r.final_error_mm = err.back();
  const int w = std::clamp(window, 1, steps);
  double sum = 0;
  for (int s = steps - w; s < steps; ++s) sum += err[s];
  r.steady_state_error_mm = sum / w;
  // Success needs reaching before the window and staying within the threshold on
  // average through it: a policy that only passes through the target does not count.
  r.success =
      r.steps_to_reach > 0 && r.steps_to_reach <= steps - w && r.steady_state_error_mm <= threshold;
  return r;
}

TaskResult TrackingResult(const env::Trajectory& trajectory, const std::vector<double>& err) {
  TaskResult r;
  r.name = trajectory.name();
  r.tracking = true;
  r.final_error_mm = err.back();
  double sum = 0, worst = 0;
  int count = 0;
  for (size_t s = trajectory.settle_steps(); s < err.size(); ++s) {
    sum += err[s];
    if (err[s] > worst || r.max_error_step < 0) {
      worst = err[s];
      r.max_error_step = static_cast<int>(s);
    }
    ++count;
  }
  r.mean_error_mm = count ? sum / count : 0;
  r.max_error_mm = worst;
  r.success = true;
  return r;
}

}  // namespace

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (v[hi] - v[lo]) * (pos - static_cast<double>(lo));
}

namespace {

std::string SpeedSuffix(double speed) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "@%g", speed);
  return buf;
}

bool Contains(const std::vector<std::string>& names, const std::string& name) {
  return std::find(names.begin(), names.end(), name) != names.end();
}

}  // namespace

env::Trajectory WorkspaceCurve(std::string name, const arm::PccModel& model,
                               const env::TaskRegion& region, double length_mm, double speed,
                               int settle_steps, std::uint64_t seed) {
  if (!(speed > 0) || !(length_mm > 0)) {
    throw std::invalid_argument("workspace curve: speed and length must be > 0");
  }
  env::SplitMix64 rng(seed ^ 0xC0FFEE5EEDULL);
  // A dense polyline of the tip along lengths a -> b -> c ..., then resampled by arc length.
  std::vector<Eigen::Vector3d> dense;
  double path = 0;
  arm::Lengths a = env::SampleLengths(region.min_length_mm, region.max_length_mm, rng);
  dense.push_back(model.Tip(a));
  for (int leg = 0; leg < 64 && path < length_mm; ++leg) {
    const arm::Lengths b = env::SampleLengths(region.min_length_mm, region.max_length_mm, rng);
    for (int i = 1; i <= 400 && path < length_mm; ++i) {
      const Eigen::Vector3d p = model.Tip(a + (b - a) * (i / 400.0));
      path += (p - dense.back()).norm();
      dense.push_back(p);
    }
    a = b;
  }
  std::vector<Eigen::Vector3d> points(settle_steps, dense.front());
  points.push_back(dense.front());
  double along = 0, next = speed;
  for (size_t i = 1; i < dense.size(); ++i) {
    const double seg = (dense[i] - dense[i - 1]).norm();
    while (seg > 0 && next <= along + seg) {
      points.push_back(dense[i - 1] + (dense[i] - dense[i - 1]) * ((next - along) / seg));
      next += speed;
    }
    along += seg;
  }
  return env::Trajectory(std::move(name), std::move(points), settle_steps);
}

EvalSuite BuildSuite(const env::EnvSettings& env_settings, const EvalSettings& settings) {
  const arm::PccModel model(env_settings.arm);
  const env::TaskRegion region = env::ResolvedTaskRegion(env_settings);
  EvalSuite suite;
  suite.positions = env::PaperPositionTasks();
  for (auto& t :
       env::HeldOutPositionTasks(model, region, settings.heldout_count, settings.heldout_seed)) {
    suite.positions.push_back(std::move(t));
  }
  for (int i = 0; i < settings.sequence_count; ++i) {
    std::vector<env::PositionTask> seq = env::HeldOutPositionTasks(
        model, region, settings.sequence_length, settings.heldout_seed + 1000003ULL * (i + 1));
    for (int j = 0; j < static_cast<int>(seq.size()); ++j) {
      seq[j].name = "sequence_" + std::to_string(i) + "_" + std::to_string(j);
    }
    suite.sequences.push_back(std::move(seq));
  }
  std::vector<double> speeds = settings.tracking_speeds;
  if (speeds.empty()) speeds.push_back(settings.tracking_speed_mm_per_step);
  for (size_t k = 0; k < speeds.size(); ++k) {
    const double v = speeds[k];
    const std::string suffix = k == 0 ? "" : SpeedSuffix(v);
    std::vector<env::Trajectory> base = settings.include_curves
                                            ? env::StandardTrajectories(v, settings.settle_steps)
                                            : env::PaperTrajectories(v, settings.settle_steps);
    for (env::Trajectory& t : base) {
      suite.trajectories.emplace_back(t.name() + suffix, t.points(), t.settle_steps());
      suite.trajectory_speeds.push_back(v);
    }
    for (int c = 0; c < settings.workspace_curves; ++c) {
      // The same curve at every speed: seeded by its index only.
      suite.trajectories.push_back(WorkspaceCurve(
          "curve_" + std::to_string(c) + suffix, model, region, settings.curve_length_mm, v,
          settings.curve_settle_steps, settings.heldout_seed + 7919ULL * (c + 1)));
      suite.trajectory_speeds.push_back(v);
    }
  }
  return suite;
}

EvalReport Evaluate(const env::EnvSettings& env_settings, const EvalSettings& settings,
                    const Controller& controller) {
  return Evaluate(env_settings, settings, BuildSuite(env_settings, settings), controller);
}

EvalReport Evaluate(const env::EnvSettings& env_settings, const EvalSettings& settings,
                    const EvalSuite& suite, const Controller& controller) {
  const std::vector<env::PositionTask>& positions = suite.positions;
  const double threshold = env_settings.reward.success_threshold_mm;
  EvalReport report;
  {
    Run run = RunBatch(
        env_settings, settings, static_cast<int>(positions.size()), settings.position_steps,
        [&](int t, int) { return positions[t].target; }, controller);
    for (size_t t = 0; t < positions.size(); ++t) {
      TaskResult r =
          PositionResult(positions[t].name, run.errors[t], settings.steady_state_window, threshold);
      r.trace = std::move(run.traces[t]);
      report.tasks.push_back(std::move(r));
    }
  }
  if (!suite.sequences.empty()) {
    const int hold = std::max(1, settings.sequence_hold_steps);
    size_t longest = 0;
    for (const auto& seq : suite.sequences) longest = std::max(longest, seq.size());
    const int steps = static_cast<int>(longest) * hold;
    Run run = RunBatch(
        env_settings, settings, static_cast<int>(suite.sequences.size()), steps,
        [&](int t, int step) {
          const auto& seq = suite.sequences[t];
          return seq[std::min(static_cast<size_t>(step / hold), seq.size() - 1)].target;
        },
        controller);
    for (size_t t = 0; t < suite.sequences.size(); ++t) {
      for (size_t j = 0; j < suite.sequences[t].size(); ++j) {
        TaskResult r = PositionResult(suite.sequences[t][j].name, run.errors[t],
                                      std::min(settings.steady_state_window, hold), threshold,
                                      j * hold, (j + 1) * hold);
        if (settings.keep_traces) {
          r.trace.assign(run.traces[t].begin() + j * hold, run.traces[t].begin() + (j + 1) * hold);
        }
        report.tasks.push_back(std::move(r));
      }
    }
  }
  {
    const std::vector<env::Trajectory>& trajectories = suite.trajectories;
    int longest = 0;
    for (const auto& t : trajectories) longest = std::max(longest, t.num_steps());
    Run run = RunBatch(
        env_settings, settings, static_cast<int>(trajectories.size()), longest,
        [&](int t, int step) { return trajectories[t].TargetAt(step); }, controller);
    for (size_t t = 0; t < trajectories.size(); ++t) {
      // Each trajectory is scored over its own length only.
      run.errors[t].resize(trajectories[t].num_steps());
      if (settings.keep_traces) run.traces[t].resize(trajectories[t].num_steps());
      TaskResult r = TrackingResult(trajectories[t], run.errors[t]);
      r.speed_mm_per_step = suite.trajectory_speeds[t];
      r.trace = std::move(run.traces[t]);
      report.tasks.push_back(std::move(r));
    }
  }
  for (TaskResult& r : report.tasks) {
    r.unreachable = Contains(suite.unreachable, r.name);
    report.unreachable_count += r.unreachable;
  }

  std::vector<double> steady;
  int successes = 0, positions_count = 0, reached = 0;
  double reach_sum = 0, tracking_sum = 0, tracking_max = 0;
  int tracking_count = 0;
  bool bars = true;
  for (const TaskResult& r : report.tasks) {
    if (r.tracking) {
      auto it = std::find_if(
          report.by_speed.begin(), report.by_speed.end(),
          [&](const SpeedResult& s) { return s.speed_mm_per_step == r.speed_mm_per_step; });
      if (it == report.by_speed.end()) {
        report.by_speed.push_back({.speed_mm_per_step = r.speed_mm_per_step});
        it = report.by_speed.end() - 1;
      }
      if (r.unreachable) {
        ++it->unreachable;
        continue;
      }
      it->mean_mm += r.mean_error_mm;
      it->max_mm = std::max(it->max_mm, r.max_error_mm);
      ++it->count;
      if (r.speed_mm_per_step > kPrecisionMaxSpeed) continue;
      tracking_sum += r.mean_error_mm;
      tracking_max = std::max(tracking_max, r.max_error_mm);
      ++tracking_count;
      bars = bars && r.max_error_mm <= 5.0;
    } else {
      if (r.unreachable) continue;
      ++positions_count;
      successes += r.success;
      steady.push_back(r.steady_state_error_mm);
      if (r.steps_to_reach > 0) {
        ++reached;
        reach_sum += r.steps_to_reach;
      }
      bars = bars && r.success && r.steady_state_error_mm <= 3.0;
    }
  }
  for (SpeedResult& s : report.by_speed) {
    if (s.count > 0) s.mean_mm /= s.count;
  }
  report.position_success_rate = positions_count ? double(successes) / positions_count : 0;
  double ss_sum = 0;
  for (double v : steady) ss_sum += v;
  report.steady_state_mean_mm = steady.empty() ? 0 : ss_sum / steady.size();
  report.steady_state_p95_mm = Percentile(steady, 0.95);
  report.steady_state_max_mm = steady.empty() ? 0 : *std::max_element(steady.begin(), steady.end());
  report.tracking_mean_mm = tracking_count ? tracking_sum / tracking_count : 0;
  report.tracking_max_mm = tracking_max;
  report.mean_steps_to_reach = reached ? reach_sum / reached : 0;
  report.score =
      100.0 * report.position_success_rate - report.steady_state_mean_mm - report.tracking_mean_mm;
  if (!std::isfinite(report.score)) report.score = -std::numeric_limits<double>::infinity();
  report.meets_paper_bars = bars;
  return report;
}

EvalReport MarkUnreachable(const env::EnvSettings& env_settings, const EvalSettings& settings,
                           EvalSuite* suite) {
  suite->unreachable.clear();
  EvalSettings quiet = settings;
  quiet.keep_traces = false;
  // Reachability is the geometry's: judged with ideal actuation, or an arm with actuation
  // dynamics would lose every task its quasi-static baseline misses.
  env::EnvSettings geometry = env_settings;
  geometry.actuation = actuation::ActuationParams{};
  const EvalReport baseline = Evaluate(
      geometry, quiet, *suite,
      IkBaselineController(arm::PccModel(env_settings.arm), env_settings.max_increment_mm));
  const double threshold = env_settings.reward.success_threshold_mm;
  for (const TaskResult& r : baseline.tasks) {
    const bool fails = r.tracking ? !(r.max_error_mm <= threshold) : !r.success;
    if (fails) suite->unreachable.push_back(r.name);
  }
  // The baseline's own report, with those tasks left out as for the policy.
  return Evaluate(
      env_settings, quiet, *suite,
      IkBaselineController(arm::PccModel(env_settings.arm), env_settings.max_increment_mm));
}

TaskResult RunTrajectoryFrom(const env::EnvSettings& env_settings,
                             const env::Trajectory& trajectory, const arm::Lengths& start,
                             const Controller& controller) {
  Run run = RunBatch(
      env_settings, EvalSettings(), 1, trajectory.num_steps(),
      [&](int, int step) { return trajectory.TargetAt(step); }, controller, &start);
  TaskResult r = TrackingResult(trajectory, run.errors[0]);
  r.trace = std::move(run.traces[0]);
  return r;
}

TaskResult RunPositionFrom(const env::EnvSettings& env_settings, const env::PositionTask& task,
                           int steps, int steady_state_window, const arm::Lengths& start,
                           const Controller& controller) {
  Run run = RunBatch(
      env_settings, EvalSettings(), 1, steps, [&](int, int) { return task.target; }, controller,
      &start);
  TaskResult r = PositionResult(task.name, run.errors[0], steady_state_window,
                                env_settings.reward.success_threshold_mm);
  r.trace = std::move(run.traces[0]);
  return r;
}

TaskResult RunTrajectory(const env::EnvSettings& env_settings, const env::Trajectory& trajectory,
                         const Controller& controller) {
  return RunTrajectoryFrom(env_settings, trajectory,
                           arm::PccModel(env_settings.arm).InitialLengths(), controller);
}

TaskResult RunPosition(const env::EnvSettings& env_settings, const env::PositionTask& task,
                       int steps, int steady_state_window, const Controller& controller) {
  return RunPositionFrom(env_settings, task, steps, steady_state_window,
                         arm::PccModel(env_settings.arm).InitialLengths(), controller);
}

double PeakChamberRate(const arm::PccModel& model, const env::Trajectory& trajectory,
                       const arm::Lengths& start) {
  arm::Lengths previous = start;
  double peak = 0;
  for (int step = 0; step < trajectory.num_steps(); ++step) {
    const arm::IkResult ik = arm::SolveIk(model, trajectory.TargetAt(step), previous);
    if (!ik.reached) return std::numeric_limits<double>::infinity();
    // The settle period is where the arm gets to the start point; its moves do not count.
    if (step > 0 && step >= trajectory.settle_steps()) {
      peak = std::max(peak, (ik.lengths - previous).cwiseAbs().maxCoeff());
    }
    previous = ik.lengths;
  }
  return peak;
}

Controller IkBaselineController(const arm::PccModel& model, double max_increment_mm) {
  auto owned = std::make_shared<arm::PccModel>(model);
  return [owned, max_increment_mm](const env::BatchedReachEnv& env, std::span<float> actions) {
    if (!env.ideal_actuation()) {
      const env::ActuatedIk quasi_static(*owned, env.settings());
      for (int e = 0; e < env.num_envs(); ++e) {
        quasi_static.QuasiStaticAction(env.actuator(e), env.target(e),
                                       &actions[static_cast<size_t>(e) * env::kActionDim]);
      }
      return;
    }
    const arm::IkController controller(*owned, max_increment_mm);
    for (int e = 0; e < env.num_envs(); ++e) {
      const arm::Lengths action = controller.Action(env.lengths(e), env.target(e));
      for (int k = 0; k < env::kActionDim; ++k) {
        actions[static_cast<size_t>(e) * env::kActionDim + k] = static_cast<float>(action[k]);
      }
    }
  };
}

Controller CompensatorController() {
  return [](const env::BatchedReachEnv& env, std::span<float> actions) {
    if (env.ideal_actuation()) {
      IkBaselineController(env.model(), env.settings().max_increment_mm)(env, actions);
      return;
    }
    const env::ActuatedIk compensator(env.model(), env.settings());
    for (int e = 0; e < env.num_envs(); ++e) {
      const Eigen::Vector3d ahead = env.target(e) + compensator.horizon() * env.target_velocity(e);
      compensator.CompensatingAction(env.actuator(e), ahead,
                                     &actions[static_cast<size_t>(e) * env::kActionDim]);
    }
  };
}

config::Keys<EvalSettings> EvalSettingsKeys() {
  using S = EvalSettings;
  config::Keys<S> keys;
  keys.Add("heldout_count", &S::heldout_count, "held-out position targets",
           config::InRange(0, 100000))
      .Add("heldout_seed", &S::heldout_seed, "seed of the held-out set")
      .Add("tracking_speed", &S::tracking_speed_mm_per_step,
           "tracking speed, mm per step (when tracking_speeds is empty)",
           config::InRange(1e-6, 1000.0))
      .AddCustom(
          "tracking_speeds",
          "tracking speeds, mm per step, comma separated (empty: tracking_speed)", "LIST",
          [](S& s, std::string_view v) {
            s.tracking_speeds.clear();
            for (const std::string& item : config::SplitList(v)) {
              const double speed = config::ParseFinite(item, 1000.0);
              if (!(speed > 0)) throw std::invalid_argument("speeds must be > 0");
              s.tracking_speeds.push_back(speed);
            }
          },
          [](const S& s) {
            std::string out;
            for (double v : s.tracking_speeds) {
              if (!out.empty()) out += ',';
              out += config::FormatDouble(v);
            }
            return out;
          })
      .Add("sequence_count", &S::sequence_count,
           "target sequences (each target held, the next from where the last ended)",
           config::InRange(0, 10000))
      .Add("sequence_length", &S::sequence_length, "targets per sequence", config::InRange(1, 1000))
      .Add("sequence_hold_steps", &S::sequence_hold_steps, "steps each sequence target is held",
           config::InRange(2, 100000))
      .Add("workspace_curves", &S::workspace_curves,
           "random smooth curves through the task region, tracked at every speed",
           config::InRange(0, 10000))
      .Add("curve_length_mm", &S::curve_length_mm, "length of each workspace curve, mm",
           config::InRange(1.0, 100000.0));
  return keys;
}

}  // namespace softarm::eval
