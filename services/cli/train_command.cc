// `softarm train`: a whole training run on this host. Launches the learner, N workers and
// the evaluator as child processes over loopback DDS, supervises them, shows progress,
// stops at the goal or the budget and says where everything is.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "libs/agent/trainer.h"
#include "libs/eval/evaluation.h"
#include "libs/eval/ranking.h"
#include "libs/plot/eval_figures.h"
#include "libs/plot/svg_chart.h"
#include "libs/util/atomic_file.h"
#include "libs/wire/policy_file.h"
#include "services/cli/commands.h"
#include "services/cli/run_monitor.h"
#include "services/cli/supervisor.h"
#include "services/common/run_config.h"
#include "services/common/service_runtime.h"

namespace softarm::cli {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::string SiblingBinary(const std::string& name) {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return (self.parent_path() / name).string();
}

std::string Human(double v) {
  char buf[32];
  if (v >= 1e6) {
    std::snprintf(buf, sizeof(buf), "%.2fM", v / 1e6);
  } else if (v >= 1e3) {
    std::snprintf(buf, sizeof(buf), "%.1fk", v / 1e3);
  } else {
    std::snprintf(buf, sizeof(buf), "%.0f", v);
  }
  return buf;
}

std::string ProgressLine(const RunView& v, double elapsed, int workers) {
  double updates = 0, updates_per_s = 0, train_success = 0;
  int reporting = 0;
  for (const auto& [source, p] : v.processes) {
    if (p.metrics.role() == "learner") {
      updates = p.Counter("updates");
      updates_per_s = p.Gauge("updates_per_s");
    } else if (p.metrics.role() == "worker") {
      train_success += p.Gauge("success_rate");
      ++reporting;
    }
  }
  char buf[512];
  std::string best = "best eval: none yet";
  if (v.best) {
    char b[200];
    std::snprintf(b, sizeof(b), "best eval v%llu: success %.2f, steady %.2f mm, track %.2f/%.2f mm",
                  static_cast<unsigned long long>(v.best->policy_version()),
                  v.best->position_success_rate(), v.best->steady_state_mean_mm(),
                  v.best->tracking_mean_mm(), v.best->tracking_max_mm());
    best = b;
  }
  std::snprintf(buf, sizeof(buf),
                "[%5.0fs] env %s steps (%s/s) | updates %s (%.0f/s) | train success %.2f | %s | "
                "workers %d/%d",
                elapsed, Human(v.env_steps()).c_str(), Human(v.env_steps_per_s()).c_str(),
                Human(updates).c_str(), updates_per_s, reporting ? train_success / reporting : 0.0,
                best.c_str(), v.live("worker", std::chrono::seconds(5)), workers);
  return buf;
}

void WriteTrainingCurves(const RunView& v, std::int64_t start_ns, const std::string& path) {
  plot::Figure fig;
  fig.title = "Training: evaluation of each published policy";
  plot::Series score_t{"score", {}, {}, "", false, 1.5};
  plot::Series ss_t{"steady-state mean (mm)", {}, {}, "", false, 1.5};
  plot::Series tr_t{"tracking mean (mm)", {}, {}, "", false, 1.5};
  plot::Series ss_s = ss_t, tr_s = tr_t, score_s = score_t;
  for (const auto& r : v.reports) {
    const double t = (r.time_ns() - start_ns) * 1e-9;
    const double s = static_cast<double>(r.env_steps());
    score_t.x.push_back(t);
    score_t.y.push_back(r.score());
    ss_t.x.push_back(t);
    ss_t.y.push_back(r.steady_state_mean_mm());
    tr_t.x.push_back(t);
    tr_t.y.push_back(r.tracking_mean_mm());
    score_s.x.push_back(s);
    score_s.y.push_back(r.score());
    ss_s.x.push_back(s);
    ss_s.y.push_back(r.steady_state_mean_mm());
    tr_s.x.push_back(s);
    tr_s.y.push_back(r.tracking_mean_mm());
  }
  plot::Panel p1{"Score vs wall time", "seconds since start", "score", {score_t}};
  plot::Panel p2{"Errors vs wall time", "seconds since start", "mm", {ss_t, tr_t}, true};
  p2.y_max = 30;
  plot::Panel p3{"Errors vs transitions inserted",
                 "transitions inserted by the learner",
                 "mm",
                 {ss_s, tr_s},
                 true};
  p3.y_max = 30;
  fig.panels = {p1, p2, p3};
  std::string error;
  if (!plot::WriteSvg(path, fig, &error)) std::cerr << "softarm train: " << error << "\n";
}

void WritePolicyFigures(const std::string& policy_path, const std::string& dir) {
  std::string error;
  auto loaded = wire::LoadPolicyFile(policy_path, &error);
  if (!loaded) return;
  const eval::Controller policy = agent::PolicyController(loaded->actor);
  for (const env::PositionTask& task : env::PaperPositionTasks()) {
    const eval::TaskResult r = eval::RunPosition(loaded->env, task, 200, 50, policy);
    plot::TraceFigureSettings s;
    s.title = "Position " + task.name + " (best policy)";
    s.threshold_mm = loaded->env.reward.success_threshold_mm;
    plot::WriteSvg(dir + "/position_" + task.name + ".svg", plot::TraceFigure({{"policy", &r}}, s),
                   &error);
  }
  for (const env::Trajectory& traj : env::PaperTrajectories()) {
    const eval::TaskResult r = eval::RunTrajectory(loaded->env, traj, policy);
    plot::TraceFigureSettings s;
    s.title = "Tracking " + traj.name() + " (best policy)";
    s.settle_steps = traj.settle_steps();
    plot::WriteSvg(dir + "/tracking_" + traj.name() + ".svg",
                   plot::TraceFigure({{"policy", &r}}, s), &error);
  }
}

std::string DefaultRunId() {
  const std::time_t now = std::time(nullptr);
  char buf[64];
  std::strftime(buf, sizeof(buf), "run_%Y%m%d_%H%M%S", std::localtime(&now));
  return buf;
}

bool Mentions(const services::CommandLine& cl, const std::string& key) {
  for (const auto& [k, v] : cl.overrides) {
    if (k == key) return true;
  }
  if (cl.config_file.empty()) return false;
  std::ifstream in(cl.config_file);
  std::string line;
  while (std::getline(in, line)) {
    if (line.find(key) != std::string::npos) return true;
  }
  return false;
}

}  // namespace

int RunTrainCommand(std::span<const std::string> args) {
  services::RunConfig config;
  services::CommandLine cl;
  try {
    cl = services::ParseCommandLine(args, {"quiet", "no-plots"});
    if (cl.help) {
      std::cout
          << "usage: softarm train [--config FILE] [--KEY VALUE ...] [--quiet] [--no-plots]\n\n"
             "Runs a training on this host: the learner, train.workers workers and the\n"
             "evaluator as child processes over loopback DDS. Shows a progress line, restarts\n"
             "crashed children, stops when the evaluator reports the paper's bars\n"
             "(train.stop_at_paper_bars), the precision goal (train.stop_at_precision_goal:\n"
             "every position task held within 1 mm, tracking within 2 mm) or at\n"
             "train.budget_env_steps / train.budget_seconds,\n"
             "then prints where the best policy, checkpoints, metrics and plots are.\n"
             "Without --run.id a new run id is made; give an existing one to resume it.\n\n"
             "Exit codes: 0 goal or budget reached, 1 the run failed, 2 bad configuration.\n\n"
          << services::ConfigHelp();
      return kExitOk;
    }
    if (!cl.positionals.empty()) {
      throw services::ConfigError("unexpected argument '" + cl.positionals[0] + "'");
    }
    config = services::LoadRunConfig(cl.config_file, cl.overrides);
    if (!Mentions(cl, "run.id")) config.run_id = DefaultRunId();
    if (!Mentions(cl, "transport.loopback_only")) config.transport.loopback_only = true;
    config.run_root = fs::absolute(config.run_root).string();
  } catch (const services::ConfigError& e) {
    std::cerr << "softarm train: configuration error: " << e.what() << "\n";
    return kExitUsage;
  }
  const bool quiet = std::find(cl.bools.begin(), cl.bools.end(), "quiet") != cl.bools.end();
  const bool plots = std::find(cl.bools.begin(), cl.bools.end(), "no-plots") == cl.bools.end();

  const fs::path run_dir = config.RunDir();
  fs::create_directories(run_dir / "logs");
  fs::create_directories(run_dir / "plots");
  const std::string config_path = (run_dir / "config.txt").string();
  std::string error;
  if (!util::WriteFileAtomically(config_path, services::DumpRunConfig(config), &error)) {
    std::cerr << "softarm train: " << error << "\n";
    return kExitFailure;
  }
  services::InstallStopSignals();

  Supervisor supervisor(config.train.max_restarts);
  auto spec = [&](const std::string& name, const std::string& binary,
                  std::vector<std::string> extra) {
    ChildSpec s{name,
                {SiblingBinary(binary), "--config", config_path},
                (run_dir / "logs" / (name + ".log")).string()};
    s.argv.insert(s.argv.end(), extra.begin(), extra.end());
    supervisor.Add(std::move(s));
  };
  spec("learner", "softarm-learner", {});
  spec("evaluator", "softarm-evaluator", {});
  for (int i = 0; i < config.train.workers; ++i) {
    std::vector<std::string> extra = {"--worker.id", "worker-" + std::to_string(i),
                                      "--worker.index", std::to_string(i)};
    if (!config.train.worker_dds.empty()) {
      extra.insert(extra.end(), {"--transport.dds", config.train.worker_dds});
    }
    spec("worker-" + std::to_string(i), "softarm-worker", extra);
  }
  std::cout << "softarm train: run " << config.run_id << " (preset " << config.preset << ", "
            << config.train.workers << " workers, DDS "
            << transport::BackendName(config.transport.backend)
            << (config.train.worker_dds.empty() ? "" : ", workers on " + config.train.worker_dds)
            << ") in " << run_dir.string() << std::endl;

  auto participant = transport::CreateParticipant(services::TransportFor(config));
  const std::string metrics_log = (run_dir / "metrics.jsonl").string();
  RunMonitor monitor(*participant, metrics_log);
  const std::int64_t start_ns = services::NowNs();
  const auto start = Clock::now();
  supervisor.StartAll();

  const bool tty = ::isatty(STDOUT_FILENO);
  auto last_line = Clock::now() - std::chrono::hours(1);
  std::string outcome = "stopped by the user";
  bool goal = false;
  double solved_at = -1, precise_at = -1;
  while (!services::StopRequested()) {
    for (const std::string& e : supervisor.Poll()) {
      std::cout << (tty ? "\r\033[K" : "") << "softarm train: " << e << std::endl;
    }
    if (supervisor.any_failed()) {
      outcome = "a process kept failing";
      break;
    }
    const RunView view = monitor.View();
    const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
    if (!quiet && (tty || Clock::now() - last_line >= std::chrono::seconds(10))) {
      const std::string line = ProgressLine(view, elapsed, config.train.workers);
      if (tty) {
        std::cout << "\r\033[K" << line.substr(0, 200) << std::flush;
      } else {
        std::cout << line << std::endl;
      }
      last_line = Clock::now();
    }
    if (view.best && view.best->meets_paper_bars()) {
      if (solved_at < 0) solved_at = elapsed;
      if (config.train.stop_at_paper_bars && !config.train.stop_at_precision_goal) {
        goal = true;
        outcome = "goal reached: the best policy meets the paper's bars";
        break;
      }
    }
    if (view.best && eval::GoalTier(*view.best) == 2) {
      if (precise_at < 0) precise_at = elapsed;
      if (config.train.stop_at_precision_goal) {
        goal = true;
        outcome = "goal reached: the best policy meets the precision goal";
        break;
      }
    }
    if (config.train.budget_env_steps > 0 && view.env_steps() >= config.train.budget_env_steps) {
      outcome = "env-step budget reached";
      break;
    }
    if (config.train.budget_seconds > 0 && elapsed >= config.train.budget_seconds) {
      outcome = "time budget reached";
      break;
    }
    services::WaitForStop(std::chrono::milliseconds(tty ? 250 : 500));
  }
  const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  if (tty) std::cout << "\n";
  std::cout << "softarm train: " << outcome << " after " << static_cast<int>(elapsed)
            << " s; stopping the processes" << std::endl;
  supervisor.StopAll(std::chrono::milliseconds(15000));
  const RunView view = monitor.View();

  const std::string best_path = (run_dir / "best_policy.pb").string();
  const bool have_best = fs::exists(best_path);
  if (plots) {
    WriteTrainingCurves(view, start_ns, (run_dir / "plots" / "training.svg").string());
    if (have_best) WritePolicyFigures(best_path, (run_dir / "plots").string());
  }
  std::cout << "result=" << (goal ? "goal" : "budget") << "\n";
  std::cout << "elapsed_s=" << elapsed << "\n";
  if (solved_at >= 0) std::cout << "time_to_paper_bars_s=" << solved_at << "\n";
  if (precise_at >= 0) std::cout << "time_to_precision_goal_s=" << precise_at << "\n";
  std::cout << "env_steps=" << static_cast<long long>(view.env_steps()) << "\n";
  if (view.best) {
    std::cout << "best_version=" << view.best->policy_version() << "\n"
              << "best_score=" << view.best->score() << "\n"
              << "best_position_success=" << view.best->position_success_rate() << "\n"
              << "best_steady_state_mean_mm=" << view.best->steady_state_mean_mm() << "\n"
              << "best_steady_state_max_mm=" << view.best->steady_state_max_mm() << "\n"
              << "best_tracking_mean_mm=" << view.best->tracking_mean_mm() << "\n"
              << "best_tracking_max_mm=" << view.best->tracking_max_mm() << "\n";
  }
  std::cout << "restarts=" << supervisor.restarts() << "\n";
  std::cout << "best_policy=" << (have_best ? best_path : "(none)") << "\n"
            << "checkpoints=" << (run_dir / "checkpoints").string() << "\n"
            << "metrics_log=" << metrics_log << "\n"
            << "logs=" << (run_dir / "logs").string() << "\n"
            << "plots=" << (run_dir / "plots").string() << "\n";
  if (supervisor.any_failed() || !have_best) return kExitFailure;
  return kExitOk;
}

}  // namespace softarm::cli
