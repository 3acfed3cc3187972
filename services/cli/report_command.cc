// `softarm report`: compares finished training runs (their best policies and metrics logs)
// with each other and with the IK baseline, and writes what docs/reproduction.md quotes:
// the held-out table, the paper's Fig. 2/3 figures, training curves of every run, a
// tracking-speed sweep up to the arm's rate limit and the open-loop robustness table. The
// same numbers go to stdout as key=value lines.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "libs/agent/trainer.h"
#include "libs/arm/pcc_model.h"
#include "libs/env/tasks.h"
#include "libs/eval/evaluation.h"
#include "libs/plot/eval_figures.h"
#include "libs/plot/svg_chart.h"
#include "libs/util/flags.h"
#include "libs/wire/policy_file.h"
#include "services/cli/commands.h"
#include "services/cli/eval_tables.h"

namespace softarm::cli {
namespace {

namespace fs = std::filesystem;

// One evaluation report as logged in metrics.jsonl by `softarm train`.
struct CurvePoint {
  double seconds = 0;  // since the run's first logged message
  double env_steps = 0;
  double updates = 0;
  double position_success = 0;
  double steady_mean_mm = 0;
  double tracking_mean_mm = 0;
  bool paper_bars = false;
  bool precision_goal = false;
};

struct RunData {
  std::string name;
  fs::path dir;
  std::string preset = "?";
  std::string hold = "?";
  wire::LoadedPolicy policy;
  std::vector<CurvePoint> curve;
  double wall_s = 0;  // first to last logged message
  double updates = 0;
  double env_steps = 0;  // worker counters, summed over workers at the end
};

// The value after "key": in one JSON line written by run_monitor.cc (flat numbers and
// booleans; nested objects only for counters and gauges, which are looked up by name).
std::optional<double> JsonNumber(const std::string& line, const std::string& key) {
  const std::string needle = "\"" + key + "\":";
  const size_t at = line.find(needle);
  if (at == std::string::npos) return std::nullopt;
  const size_t from = at + needle.size();
  if (line.compare(from, 4, "true") == 0) return 1.0;
  if (line.compare(from, 5, "false") == 0) return 0.0;
  const size_t end = line.find_first_of(",}", from);
  return util::ParseDouble(line.substr(from, end - from));
}

std::string ConfigValue(const fs::path& config, const std::string& key) {
  std::ifstream in(config);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(key + " ", 0) == 0 || line.rfind(key + "=", 0) == 0) {
      std::string v = line.substr(key.size());
      const size_t start = v.find_first_not_of(" =");
      if (start == std::string::npos) return "";
      v = v.substr(start);
      const size_t hash = v.find(" #");
      if (hash != std::string::npos) v = v.substr(0, hash);
      while (!v.empty() && v.back() == ' ') v.pop_back();
      return v;
    }
  }
  return "?";
}

// Reads DIR/best_policy.pb (required), DIR/metrics.jsonl and DIR/config.txt (optional).
std::optional<RunData> ReadRun(const std::string& name, const fs::path& dir, std::string* error) {
  RunData run;
  run.name = name;
  run.dir = dir;
  auto policy = wire::LoadPolicyFile((dir / "best_policy.pb").string(), error);
  if (!policy) return std::nullopt;
  run.policy = std::move(*policy);
  run.preset = ConfigValue(dir / "config.txt", "preset");
  run.hold = ConfigValue(dir / "config.txt", "env.hold");
  std::ifstream in(dir / "metrics.jsonl");
  std::string line;
  double t0 = std::numeric_limits<double>::quiet_NaN(), last = 0;
  std::map<std::string, double> worker_steps;
  while (std::getline(in, line)) {
    const std::optional<double> t = JsonNumber(line, "time_ns");
    if (!t) continue;
    if (std::isnan(t0)) t0 = *t;
    last = std::max(last, *t);
    if (line.find("\"type\":\"metrics\"") != std::string::npos) {
      if (line.find("\"role\":\"learner\"") != std::string::npos) {
        run.updates = std::max(run.updates, JsonNumber(line, "updates").value_or(0));
      } else if (line.find("\"role\":\"worker\"") != std::string::npos) {
        const size_t s = line.find("\"source\":\"") + 10;
        const std::string source = line.substr(s, line.find('"', s) - s);
        double& steps = worker_steps[source];
        steps = std::max(steps, JsonNumber(line, "env_steps").value_or(0));
      }
      continue;
    }
    if (line.find("\"type\":\"eval_report\"") == std::string::npos ||
        JsonNumber(line, "baseline").value_or(1) != 0) {
      continue;
    }
    CurvePoint p;
    p.seconds = (*t - t0) * 1e-9;
    p.env_steps = JsonNumber(line, "env_steps").value_or(0);
    p.updates = JsonNumber(line, "updates").value_or(0);
    p.position_success = JsonNumber(line, "position_success_rate").value_or(0);
    p.steady_mean_mm = JsonNumber(line, "steady_state_mean_mm").value_or(std::nan(""));
    p.tracking_mean_mm = JsonNumber(line, "tracking_mean_mm").value_or(std::nan(""));
    p.paper_bars = JsonNumber(line, "meets_paper_bars").value_or(0) != 0;
    p.precision_goal = eval::MeetsPrecisionGoal(
        p.position_success, JsonNumber(line, "steady_state_max_mm").value_or(1e9),
        JsonNumber(line, "tracking_max_mm").value_or(1e9));
    run.curve.push_back(p);
  }
  if (!std::isnan(t0)) run.wall_s = (last - t0) * 1e-9;
  for (const auto& [source, steps] : worker_steps) run.env_steps += steps;
  return run;
}

double FirstTime(const RunData& run, bool CurvePoint::*flag) {
  for (const CurvePoint& p : run.curve) {
    if (p.*flag) return p.seconds;
  }
  return std::nan("");
}

plot::Series CurveSeries(const RunData& run, double CurvePoint::*x, double CurvePoint::*y) {
  plot::Series s{run.name, {}, {}, "", false, 1.5};
  for (const CurvePoint& p : run.curve) {
    s.x.push_back(p.*x);
    s.y.push_back(p.*y);
  }
  return s;
}

bool WriteTrainingCurves(const fs::path& path, const std::vector<RunData>& runs) {
  plot::Figure fig;
  fig.title = "Training: evaluation of the published policies (held-out suite)";
  plot::Panel success{
      "Position success vs wall time", "seconds since start", "position success rate", {}};
  plot::Panel ss_time{"Steady-state error vs wall time", "seconds since start", "mm", {}, true};
  plot::Panel ss_steps{
      "Steady-state error vs transitions", "transitions inserted by the learner", "mm", {}, true};
  plot::Panel track_steps{
      "Tracking error vs transitions", "transitions inserted by the learner", "mm", {}, true};
  for (const RunData& r : runs) {
    success.series.push_back(CurveSeries(r, &CurvePoint::seconds, &CurvePoint::position_success));
    ss_time.series.push_back(CurveSeries(r, &CurvePoint::seconds, &CurvePoint::steady_mean_mm));
    ss_steps.series.push_back(CurveSeries(r, &CurvePoint::env_steps, &CurvePoint::steady_mean_mm));
    track_steps.series.push_back(
        CurveSeries(r, &CurvePoint::env_steps, &CurvePoint::tracking_mean_mm));
  }
  success.y_min = 0;
  success.y_max = 1;
  ss_time.y_max = ss_steps.y_max = track_steps.y_max = 20;
  fig.panels = {success, ss_time, ss_steps, track_steps};
  std::string error;
  if (!plot::WriteSvg(path.string(), fig, &error)) {
    std::cerr << "softarm report: " << error << "\n";
    return false;
  }
  return true;
}

struct Controller {
  std::string name;
  eval::Controller controller;
  env::EnvSettings env;  // what it runs on (a policy's observation scaling is its own)
};

struct SweepRow {
  double speed = 0;
  double peak_rate = 0;                 // mm per step, max over the trajectories
  std::vector<double> mean_mm, max_mm;  // per controller
};

std::vector<SweepRow> SpeedSweep(const env::EnvSettings& env, const std::vector<Controller>& cs,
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
    for (const Controller& c : cs) {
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

bool WriteSweepFigure(const fs::path& path, const std::vector<Controller>& cs,
                      const std::vector<SweepRow>& rows, double limit) {
  plot::Figure fig;
  fig.title = "Tracking error vs trajectory speed (paper's lines, circle, helix)";
  plot::Panel mean{"Mean tracking error", "target speed (mm per step)", "mm", {}, true};
  plot::Panel worst{"Largest tracking error", "target speed (mm per step)", "mm", {}, true};
  plot::Panel rate{"Fastest chamber rate the trajectories need (IK along the path)",
                   "target speed (mm per step)",
                   "mm per step",
                   {},
                   true};
  for (size_t c = 0; c < cs.size(); ++c) {
    plot::Series m{cs[c].name, {}, {}, "", false, 1.5}, w = m;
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
    cap.y.push_back(limit);
  }
  rate.series = {need, cap};
  fig.panels = {mean, worst, rate};
  std::string error;
  if (!plot::WriteSvg(path.string(), fig, &error)) {
    std::cerr << "softarm report: " << error << "\n";
    return false;
  }
  return true;
}

std::vector<double> ParseList(const std::string& text) {
  std::vector<double> out;
  size_t start = 0;
  while (start <= text.size()) {
    const size_t comma = std::min(text.find(',', start), text.size());
    const std::optional<double> v = util::ParseDouble(text.substr(start, comma - start));
    if (!v || *v <= 0)
      throw util::FlagError("--speeds: expected positive numbers, got '" + text + "'");
    out.push_back(*v);
    start = comma + 1;
  }
  return out;
}

std::string KeyName(const std::string& name) {
  std::string out = name;
  for (char& c : out) {
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  }
  return out;
}

constexpr const char* kDefaultSpeeds = "0.25,0.5,1,2,3,4,5";

constexpr const char* kHelp =
    "usage: softarm report --run NAME=DIR [--run NAME=DIR ...] --out-dir DIR [--speeds LIST]\n"
    "                      [--no-robustness]\n\n"
    "Compares finished runs of `softarm train` (each DIR holds best_policy.pb, metrics.jsonl\n"
    "and config.txt) with each other and with the IK baseline, and writes into --out-dir:\n"
    "  results.md            the runs, the held-out table, the paper's targets and lines,\n"
    "                        the speed sweep and (for the first run) the robustness table\n"
    "  position_<task>.svg   Fig. 2 style: tip x, y, z vs target for the first run, and the\n"
    "                        error over time of every run and the IK baseline\n"
    "  tracking_<line>.svg   Fig. 3 style, the same for the paper's two lines\n"
    "  training_curves.svg   evaluation errors vs wall time and vs transitions, every run\n"
    "  speed_sweep.svg       tracking error vs target speed, and the chamber rate needed\n"
    "The figures quoted in results.md are also printed as key=value lines.\n\n"
    "Exit codes: 0 ok, 1 a run cannot be read or the output cannot be written, 2 usage.\n\n"
    "flags:\n";

}  // namespace

int RunReportCommand(std::span<const std::string> args) {
  util::Flags flags;
  flags.Add("run", "NAME=DIR", "a run to compare (repeat; the first is the main one)")
      .Add("out-dir", "DIR", "folder for results.md and the figures")
      .Add("speeds", "LIST", "target speeds of the sweep, mm per step", kDefaultSpeeds)
      .AddBool("no-robustness", "skip the robustness table")
      .AddBool("help", "show this help");
  std::vector<std::pair<std::string, fs::path>> run_args;
  std::vector<double> speeds;
  try {
    flags.Parse(args);
    if (flags.GetBool("help")) {
      std::cout << kHelp << flags.Help();
      return kExitOk;
    }
    if (!flags.positionals().empty()) {
      throw util::FlagError("unexpected argument '" + flags.positionals()[0] + "'");
    }
    for (const auto& [key, value] : flags.given()) {
      if (key != "run") continue;
      const size_t eq = value.find('=');
      if (eq == 0 || eq == std::string::npos || eq + 1 == value.size()) {
        throw util::FlagError("--run: expected NAME=DIR, got '" + value + "'");
      }
      run_args.emplace_back(value.substr(0, eq), fs::path(value.substr(eq + 1)));
    }
    if (run_args.empty()) throw util::FlagError("--run NAME=DIR is required");
    if (!flags.Get("out-dir")) throw util::FlagError("--out-dir DIR is required");
    speeds = ParseList(flags.GetOr("speeds", kDefaultSpeeds));
  } catch (const util::FlagError& e) {
    std::cerr << "softarm report: " << e.what() << " (see --help)\n";
    return kExitUsage;
  }
  const fs::path out(*flags.Get("out-dir"));
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec || !fs::is_directory(out)) {
    std::cerr << "softarm report: --out-dir: cannot create folder " << out.string() << "\n";
    return kExitFailure;
  }
  std::vector<RunData> runs;
  for (const auto& [name, dir] : run_args) {
    std::string error;
    std::optional<RunData> run = ReadRun(name, dir, &error);
    if (!run) {
      std::cerr << "softarm report: --run " << name << ": " << error << "\n";
      return kExitFailure;
    }
    runs.push_back(std::move(*run));
  }
  const std::string command = CommandLine("report", args);
  // Every run is scored on the main run's environment (arm, threshold, task region); each
  // policy still scales its observations as it was trained to.
  const env::EnvSettings& env = runs.front().policy.env;
  const eval::EvalSettings es;
  std::vector<Controller> controllers;
  for (const RunData& r : runs) {
    if (!(r.policy.env.arm.chamber_radius_mm == env.arm.chamber_radius_mm &&
          r.policy.env.arm.connector_mm == env.arm.connector_mm &&
          r.policy.env.arm.min_length_mm == env.arm.min_length_mm &&
          r.policy.env.arm.max_length_mm == env.arm.max_length_mm)) {
      std::cerr << "softarm report: --run " << r.name << " was trained on another arm than "
                << runs.front().name << "; its policy is compared on " << runs.front().name
                << "'s arm\n";
    }
    // Each policy sees observations built with its own scaling: it runs on its own
    // settings with the main run's arm, threshold and task region.
    env::EnvSettings own = r.policy.env;
    own.arm = env.arm;
    own.reward.success_threshold_mm = env.reward.success_threshold_mm;
    own.task_region = env.task_region;
    controllers.push_back({r.name, agent::PolicyController(r.policy.actor), own});
  }
  const arm::PccModel model(env.arm);
  controllers.push_back(
      {"IK baseline", eval::IkBaselineController(model, env.max_increment_mm), env});

  std::cerr << "softarm report: evaluating " << controllers.size() << " controllers\n";
  std::vector<eval::EvalReport> reports;
  for (const Controller& c : controllers)
    reports.push_back(eval::Evaluate(c.env, es, c.controller));
  std::string kv;
  std::string md = "# Reproduction results\n\nGenerated by `" + command + "`.\n\n";
  md += "Arm: " + ArmText(env.arm) + ". " + ProtocolText(es, env) + "\n";

  md +=
      "## Runs\n\n| run | preset | hold variant | wall time (s) | env steps | updates | "
      "evaluations | first meets the paper's bars (s) | first meets the precision goal (s) | "
      "best policy version |\n|---|---|---|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const RunData& r : runs) {
    const double bars = FirstTime(r, &CurvePoint::paper_bars);
    const double precise = FirstTime(r, &CurvePoint::precision_goal);
    md += "| " + r.name + " | " + r.preset + " | " + r.hold + " | " + Fixed(r.wall_s, 0) + " | " +
          Fixed(r.env_steps, 0) + " | " + Fixed(r.updates, 0) + " | " +
          std::to_string(r.curve.size()) + " | " + Fixed(bars, 0) + " | " + Fixed(precise, 0) +
          " | " + std::to_string(r.policy.file.policy_version()) + " |\n";
    const std::string k = KeyName(r.name) + ".";
    kv += k + "wall_s=" + Fixed(r.wall_s, 0) + "\n" + k + "env_steps=" + Fixed(r.env_steps, 0) +
          "\n" + k + "updates=" + Fixed(r.updates, 0) + "\n" + k +
          "time_to_paper_bars_s=" + Fixed(bars, 0) + "\n" + k +
          "time_to_precision_goal_s=" + Fixed(precise, 0) + "\n";
  }
  md +=
      "\nTimes are seconds since the run's first logged message (metrics.jsonl); the "
      "evaluator scores every k-th published policy, so a goal is met a little before it "
      "is seen.\n\n";

  md += "## Held-out set\n\n" + SummaryHeader();
  for (size_t c = 0; c < controllers.size(); ++c) {
    const HeldOutSummary s = Summarize(reports[c]);
    md += SummaryRow(controllers[c].name, s);
    const std::string k = KeyName(controllers[c].name) + ".";
    kv += k + "heldout_success=" + Fixed(s.success_rate, 3) + "\n" + k +
          "heldout_reached=" + Fixed(s.reached_rate, 3) + "\n" + k +
          "steady_mean_mm=" + Fixed(s.steady_mean_mm, 3) + "\n" + k +
          "steady_p95_mm=" + Fixed(s.steady_p95_mm, 3) + "\n" + k +
          "steady_max_mm=" + Fixed(s.steady_max_mm, 3) + "\n" + k +
          "tracking_mean_mm=" + Fixed(s.tracking_mean_mm, 3) + "\n" + k +
          "tracking_max_mm=" + Fixed(s.tracking_max_mm, 3) + "\n" + k +
          "meets_paper_bars=" + (s.meets_paper_bars ? "true" : "false") + "\n" + k +
          "meets_precision_goal=" + (s.meets_precision_goal ? "true" : "false") + "\n";
  }
  md +=
      "\n\"Reached at least once\" counts targets the tip came within the threshold of at any "
      "step; \"held-out success\" needs it to stay there through the final window. Paper's "
      "bars and precision goal are judged over the whole suite (the paper's targets, the "
      "held-out set, the four trajectories): bars = every position task within 5 mm with "
      "steady-state <= 3 mm and every tracking error <= 5 mm; precision goal = every "
      "position task held with steady-state <= 1 mm and every tracking error <= 2 mm.\n\n";

  md +=
      "## The paper's targets (Fig. 2)\n\n| task | controller | success | steps to reach | "
      "steady-state (mm) | final (mm) |\n|---|---|---|---:|---:|---:|\n";
  for (const env::PositionTask& task : env::PaperPositionTasks()) {
    for (size_t c = 0; c < controllers.size(); ++c) {
      const eval::TaskResult* r = FindTask(reports[c], task.name);
      if (r == nullptr) continue;
      char target[96];
      std::snprintf(target, sizeof(target), "%s (%g, %g, %g)", task.name.c_str(), task.target.x(),
                    task.target.y(), task.target.z());
      md += std::string("| ") + target + " | " + controllers[c].name + " | " +
            (r->success ? "yes" : "no") + " | " +
            (r->steps_to_reach > 0 ? std::to_string(r->steps_to_reach) : std::string("never")) +
            " | " + Fixed(r->steady_state_error_mm) + " | " + Fixed(r->final_error_mm) + " |\n";
      kv += KeyName(controllers[c].name) + "." + task.name +
            "_steady_mm=" + Fixed(r->steady_state_error_mm, 3) + "\n";
    }
  }
  md += "\n## Tracking (Fig. 3)\n\nErrors after the " + std::to_string(es.settle_steps) +
        " settle steps, at " + Fixed(es.tracking_speed_mm_per_step) +
        " mm/step.\n\n| trajectory | controller | mean (mm) | max (mm) |\n|---|---|---:|---:|\n";
  for (const eval::TaskResult& first : reports.front().tasks) {
    if (!first.tracking) continue;
    for (size_t c = 0; c < controllers.size(); ++c) {
      const eval::TaskResult* r = FindTask(reports[c], first.name);
      if (r == nullptr) continue;
      md += "| " + first.name + " | " + controllers[c].name + " | " + Fixed(r->mean_error_mm) +
            " | " + Fixed(r->max_error_mm) + " |\n";
    }
  }

  // Figures: the main run's tip against the target, every controller's error.
  std::vector<std::string> figures;
  const double threshold = env.reward.success_threshold_mm;
  auto labeled = [&](const std::string& task) {
    std::vector<plot::LabeledResult> out;
    for (size_t c = 0; c < controllers.size(); ++c) {
      out.push_back({controllers[c].name, FindTask(reports[c], task)});
    }
    return out;
  };
  for (const env::PositionTask& task : env::PaperPositionTasks()) {
    char title[160];
    std::snprintf(title, sizeof(title), "Position %s: target (%g, %g, %g) mm, %s policy",
                  task.name.c_str(), task.target.x(), task.target.y(), task.target.z(),
                  runs.front().name.c_str());
    if (!WriteTraceFigure(out / ("position_" + task.name + ".svg"), title, labeled(task.name),
                          threshold, 0, &figures)) {
      return kExitFailure;
    }
  }
  for (const env::Trajectory& t : env::PaperTrajectories()) {
    if (!WriteTraceFigure(out / ("tracking_" + t.name() + ".svg"),
                          "Tracking " + t.name() + ", " + runs.front().name + " policy",
                          labeled(t.name()), threshold, es.settle_steps, &figures)) {
      return kExitFailure;
    }
  }
  if (!WriteTrainingCurves(out / "training_curves.svg", runs)) return kExitFailure;
  figures.push_back("training_curves.svg");

  std::cerr << "softarm report: speed sweep\n";
  const std::vector<SweepRow> sweep = SpeedSweep(env, controllers, speeds);
  if (!WriteSweepFigure(out / "speed_sweep.svg", controllers, sweep, env.max_increment_mm)) {
    return kExitFailure;
  }
  figures.push_back("speed_sweep.svg");
  md +=
      "\n## Tracking speed sweep\n\nThe paper's two lines, the circle and the helix at each "
      "target speed (mean of the per-trajectory mean errors / largest error, mm). \"Needed "
      "rate\" is the fastest chamber change (mm per step) that following the trajectories "
      "exactly takes (IK along the path); the arm's limit is " +
      Fixed(env.max_increment_mm) +
      " mm per chamber per step, so above that no controller can keep up.\n\n| speed (mm/step) "
      "| needed rate (mm/step) |";
  for (const Controller& c : controllers) md += " " + c.name + " |";
  md += "\n|---:|---:|";
  for (size_t c = 0; c < controllers.size(); ++c) md += "---|";
  md += "\n";
  for (const SweepRow& r : sweep) {
    md += "| " + Fixed(r.speed) + " | " + Fixed(r.peak_rate) + " |";
    for (size_t c = 0; c < controllers.size(); ++c) {
      md += " " + Fixed(r.mean_mm[c]) + " / " + Fixed(r.max_mm[c]) + " |";
      kv += "sweep.speed_" + Fixed(r.speed) + "." + KeyName(controllers[c].name) +
            ".mean_mm=" + Fixed(r.mean_mm[c], 3) + "\n";
    }
    md += "\n";
    kv += "sweep.speed_" + Fixed(r.speed) + ".needed_rate=" + Fixed(r.peak_rate, 3) + "\n";
  }

  if (!flags.GetBool("no-robustness")) {
    std::cerr << "softarm report: robustness of " << runs.front().name << "\n";
    md +=
        "\n" + RobustnessSection(controllers.front().env, controllers.front().controller, es, &kv);
  }
  md += "\n## Figures\n\n";
  for (const std::string& f : figures) md += "- [" + f + "](" + f + ")\n";
  if (!WriteText(out / "results.md", md, "report")) return kExitFailure;
  std::cout << kv << "wrote " << figures.size() << " figures and results.md to " << out.string()
            << "\n";
  return kExitOk;
}

}  // namespace softarm::cli
