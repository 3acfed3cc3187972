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
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "libs/agent/trainer.h"
#include "libs/eval/evaluation.h"
#include "libs/eval/ranking.h"
#include "libs/plot/svg_chart.h"
#include "libs/policy/policy_controller.h"
#include "libs/policy/policy_file.h"
#include "libs/report/paper_figures.h"
#include "libs/report/training_history.h"
#include "libs/util/atomic_file.h"
#include "services/cli/commands.h"
#include "services/cli/progress_line.h"
#include "services/cli/run_monitor.h"
#include "services/cli/supervisor.h"
#include "services/common/metric_names.h"
#include "services/common/process_identity.h"
#include "services/common/run_config.h"
#include "services/common/run_lock.h"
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

// What the progress line shows (services/cli/progress_line.h formats it).
ProgressFields Progress(const RunView& v, double elapsed, const services::RunConfig& config) {
  ProgressFields f;
  f.elapsed_s = elapsed;
  f.budget_seconds = config.train.budget_seconds;
  f.budget_env_steps = static_cast<double>(config.train.budget_env_steps);
  f.env_steps = v.env_steps();
  f.env_steps_per_s = v.env_steps_per_s();
  f.workers = config.train.workers;
  f.workers_live = v.live(services::metric::kRoleWorker, std::chrono::seconds(5));
  double train_success = 0;
  int reporting = 0;
  for (const auto& [source, p] : v.processes) {
    if (p.metrics.role() == services::metric::kRoleLearner) {
      f.updates = p.Counter(services::metric::kUpdates);
      f.updates_per_s = p.Gauge(services::metric::kUpdatesPerS);
    } else if (p.metrics.role() == services::metric::kRoleWorker) {
      train_success += p.Gauge(services::metric::kSuccessRate);
      ++reporting;
    }
  }
  if (reporting > 0) f.train_success = train_success / reporting;
  if (v.best) {
    f.best = BestEvalFields{v.best->policy_version(), v.best->position_success_rate(),
                            v.best->steady_state_mean_mm(), v.best->tracking_mean_mm(),
                            v.best->tracking_max_mm()};
  }
  return f;
}

// plots/training.svg: the evaluation curve as the run saw it.
void WriteTrainingCurves(const RunView& v, std::int64_t start_ns, const std::string& path) {
  std::string error;
  if (!plot::WriteSvg(path, report::TrainProgressFigure(v.reports, start_ns), &error)) {
    std::cerr << "softarm train: " << error << "\n";
  }
}

// plots/position_*.svg and tracking_*.svg: the best policy on the paper's tasks.
void WritePolicyFigures(const std::string& policy_path, const std::string& dir) {
  std::string error;
  auto loaded = policy::LoadPolicyFile(policy_path, &error);
  if (!loaded) return;
  if (!report::WriteEndOfRunFigures(loaded->env, policy::PolicyController(loaded->actor), dir,
                                    &error)) {
    std::cerr << "softarm train: " << error << "\n";
  }
}

std::string DefaultRunId() {
  const std::time_t now = std::time(nullptr);
  char buf[64];
  std::strftime(buf, sizeof(buf), "run_%Y%m%d_%H%M%S", std::localtime(&now));
  return buf;
}

// How a run ended; `result=` prints the name and the exit code follows it
// (docs/operations.md): goal 0, budget 0, stopped 130 (Ctrl-C or SIGTERM: resumable),
// failed 1 (a child kept crashing or had a bad configuration, a checkpoint or the best
// policy could not be written, no best policy on disk).
enum class Result { kGoal, kBudget, kStopped, kFailed };

const char* ResultName(Result r) {
  switch (r) {
    case Result::kGoal:
      return "goal";
    case Result::kBudget:
      return "budget";
    case Result::kStopped:
      return "stopped";
    case Result::kFailed:
      return "failed";
  }
  return "failed";
}

int ResultExitCode(Result r) {
  switch (r) {
    case Result::kGoal:
    case Result::kBudget:
      return kExitOk;
    case Result::kStopped:
      return kExitStopped;
    case Result::kFailed:
      return kExitFailure;
  }
  return kExitFailure;
}

struct TrainOptions {
  std::unique_ptr<services::ConfigOptions> config;
  bool quiet = false;
  bool no_plots = false;
  // --security DIR: security.enabled = true, security.dir = DIR.
  std::string security_dir;
};

// With security on, the files of every identity this run will use (learner,
// evaluator, worker-0..N-1, and operator for the monitor), so a missing identity is a
// configuration error (exit 2) before anything starts.
std::optional<std::string> SecurityProblem(const services::RunConfig& config) {
  if (!config.security.enabled) return std::nullopt;
  std::vector<std::string> roles = {"learner", "evaluator", "operator"};
  for (int i = 0; i < config.train.workers; ++i) roles.push_back("worker-" + std::to_string(i));
  for (const std::string& role : roles) {
    try {
      services::RunConfig as = config;
      as.security.identity.clear();  // each child takes its own role
      as.Transport(role);
    } catch (const services::ConfigError& e) {
      return std::string(e.what()) + " (needed by " + role + ")";
    }
  }
  return std::nullopt;
}

int RunTrain(const TrainOptions& options);

}  // namespace

void AddTrainCommand(CLI::App& root, CommandTable& table) {
  auto options = std::make_shared<TrainOptions>();
  CLI::App* app = AddSubcommand(
      root, "train", "run a training on this host: learner, workers, evaluator (the main job)",
      "Runs a training on this host: the learner, train.workers workers and the evaluator\n"
      "as child processes over loopback DDS. Shows a progress line, restarts crashed\n"
      "children, stops when the evaluator reports the paper's bars\n"
      "(train.stop_at_paper_bars), the precision goal (train.stop_at_precision_goal, on by\n"
      "default in the default preset: >= 99 % of the reachable position tasks held,\n"
      "steady-state p95 <= 1 mm and max <= 2 mm, tracking <= 2 mm up to 2 mm/step) or at\n"
      "train.budget_env_steps /\n"
      "train.budget_seconds, then prints where the best policy, checkpoints, metrics and\n"
      "plots are. Without --run.id a new run id is made; give an existing one to resume it.\n"
      "Without transport.loopback_only set, it is true (one host).\n\n"
      "Exit codes (result= in the summary): 0 goal or budget reached, 1 the run failed (a\n"
      "process kept crashing or had a bad configuration, a checkpoint or the best policy\n"
      "could not be written), 2 bad configuration, 130 stopped by Ctrl-C/SIGTERM.");
  app->add_flag("--quiet", options->quiet, "no progress line, only the summary");
  app->add_flag("--no-plots", options->no_plots, "do not draw the figures at the end");
  app->add_option("--security", options->security_dir,
                  "DDS Security: every process with its role's identity from DIR (made by "
                  "softarm security init); = --security.enabled true --security.dir DIR");
  options->config = std::make_unique<services::ConfigOptions>(*app);
  table.Bind(app, [options] { return RunTrain(*options); });
}

namespace {

int RunTrain(const TrainOptions& options) {
  std::optional<services::RunConfig> loaded = options.config->LoadOrReport("softarm train");
  if (!loaded) return kExitUsage;
  services::RunConfig& config = *loaded;
  if (!options.config->Sets("run.id")) config.run_id = DefaultRunId();
  if (!options.config->Sets("transport.loopback_only")) config.transport.loopback_only = true;
  config.run_root = fs::absolute(config.run_root).string();
  if (!options.security_dir.empty()) {
    config.security.enabled = true;
    config.security.dir = options.security_dir;
  }
  if (config.security.enabled && !config.security.dir.empty()) {
    config.security.dir = fs::absolute(config.security.dir).lexically_normal().string();
  }
  if (config.security.enabled && !config.security.identity.empty()) {
    std::cerr << "softarm train: configuration error: security.identity: must be empty for "
                 "softarm train (each process takes its own role's identity)\n";
    return kExitUsage;
  }
  if (config.security.enabled && !config.train.worker_dds.empty() &&
      config.train.worker_dds != transport::BackendName(config.transport.backend)) {
    // Fast DDS 2.9.1 starts the handshake with DH+MODP-2048-256 and a raw public key that
    // Cyclone 0.10.2 cannot decode ("Begin handshake reply failed"): such pairs only
    // match when Cyclone happens to start it (docs/security.md#vendors).
    std::cerr << "softarm train: configuration error: train.worker_dds: DDS Security between "
                 "Fast DDS 2.9 and Cyclone DDS 0.10 does not complete reliably; use one vendor "
                 "for a secure run (see docs/security.md)\n";
    return kExitUsage;
  }
  if (std::optional<std::string> problem = SecurityProblem(config)) {
    std::cerr << "softarm train: configuration error: " << *problem << "\n";
    return kExitUsage;
  }
  const bool quiet = options.quiet;
  const bool plots = !options.no_plots;

  try {
    services::CheckLocalRunRoot(config);
  } catch (const services::ConfigError& e) {
    std::cerr << "softarm train: configuration error: " << e.what() << "\n";
    return kExitUsage;
  }
  const fs::path run_dir = config.RunDir();
  // One learner and one evaluator per run: refuse before anything is started or written.
  for (const char* role : {"learner", "evaluator"}) {
    std::string holder;
    if (services::RunLock::Held(run_dir.string(), role, &holder)) {
      std::cerr << "softarm train: run " << config.run_id << " already has a running " << role
                << " (" << (run_dir / (std::string(role) + ".lock")).string() << ": " << holder
                << ")\n";
      return kExitFailure;
    }
  }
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
  const bool tty = ::isatty(STDOUT_FILENO);
  TerminalColumns columns(STDOUT_FILENO);
  // One-off messages on a terminal wrap at spaces, not mid-word.
  auto message = [&](const std::string& text) {
    return tty ? WrapForTerminal(text, columns.Columns() - 1) : text;
  };
  std::ostringstream header;
  header << "softarm train: run " << config.run_id << " (preset " << config.preset << ", "
         << config.train.workers << " workers, DDS "
         << transport::BackendName(config.transport.backend)
         << (config.train.worker_dds.empty() ? "" : ", workers on " + config.train.worker_dds)
         << ") in " << run_dir.string();
  std::cout << message(header.str()) << std::endl;

  auto participant = transport::CreateParticipant(config.Transport("operator"));
  const std::string metrics_log = (run_dir / "metrics.jsonl").string();
  // Only this run's children count for progress, the stop condition and the log; any
  // other sender on the run id shows up as a conflict.
  const std::string host = services::HostName();
  const auto self = static_cast<std::uint32_t>(::getpid());
  RunMonitor monitor(*participant, metrics_log, [host, self](const proto::ProcessIdentity& sender) {
    return sender.parent_pid() == self && sender.host() == host;
  });
  std::set<std::string> reported_conflicts;
  const std::int64_t start_ns = services::NowNs();
  const auto start = Clock::now();
  supervisor.StartAll();

  auto last_line = Clock::now() - std::chrono::hours(1);
  std::string outcome = "stopped by the user";
  Result result = Result::kStopped;
  double solved_at = -1, precise_at = -1;
  while (!services::StopRequested()) {
    for (const std::string& e : supervisor.Poll()) {
      std::cout << (tty ? "\r\033[K" : "") << message("softarm train: " + e) << std::endl;
    }
    if (supervisor.any_failed()) {
      outcome = "a process failed";
      result = Result::kFailed;
      break;
    }
    const RunView view = monitor.View();
    const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
    for (const std::string& c : view.Conflicts(std::chrono::seconds(5))) {
      if (reported_conflicts.insert(c).second) {
        std::cout << (tty ? "\r\033[K" : "") << message("softarm train: error: " + c) << std::endl;
      }
    }
    if (!quiet && (tty || Clock::now() - last_line >= std::chrono::seconds(10))) {
      const ProgressFields fields = Progress(view, elapsed, config);
      if (tty) {
        // One column spare: a line that fills the last column wraps on some terminals.
        // Clearing after the text (not before) keeps the redraw from flickering.
        std::cout << "\r" << FitProgressLine(fields, columns.Columns() - 1) << "\033[K"
                  << std::flush;
      } else {
        std::cout << FullProgressLine(fields) << std::endl;
      }
      last_line = Clock::now();
    }
    if (view.best && view.best->meets_paper_bars()) {
      if (solved_at < 0) solved_at = elapsed;
      if (config.train.stop_at_paper_bars && !config.train.stop_at_precision_goal) {
        result = Result::kGoal;
        outcome = "goal reached: the best policy meets the paper's bars";
        break;
      }
    }
    if (view.best && eval::GoalTier(*view.best) == 2) {
      if (precise_at < 0) precise_at = elapsed;
      if (config.train.stop_at_precision_goal) {
        result = Result::kGoal;
        outcome = "goal reached: the best policy meets the precision goal";
        break;
      }
    }
    if (config.train.budget_env_steps > 0 && view.env_steps() >= config.train.budget_env_steps) {
      result = Result::kBudget;
      outcome = "env-step budget reached";
      break;
    }
    if (config.train.budget_seconds > 0 && elapsed >= config.train.budget_seconds) {
      result = Result::kBudget;
      outcome = "time budget reached";
      break;
    }
    services::WaitForStop(std::chrono::milliseconds(tty ? 250 : 500));
  }
  const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  if (tty) std::cout << "\n";
  std::cout << message("softarm train: " + outcome + " after " +
                       std::to_string(static_cast<int>(elapsed)) + " s; stopping the processes")
            << std::endl;
  supervisor.StopAll(std::chrono::milliseconds(15000));
  const RunView view = monitor.View();

  // What went wrong, from the children's exits and their last metrics: any of it makes
  // the run failed, whatever stopped it.
  std::vector<std::string> failures = supervisor.Failures();
  for (const std::string& f : supervisor.StopFailures()) failures.push_back(f);
  const double checkpoint_failures =
      view.CounterOf(services::metric::kRoleLearner, services::metric::kCheckpointFailures);
  const double best_write_failures =
      view.CounterOf(services::metric::kRoleEvaluator, services::metric::kBestWriteFailures);
  if (checkpoint_failures > 0) {
    failures.push_back("the learner could not write " +
                       std::to_string(static_cast<long long>(checkpoint_failures)) +
                       " checkpoint(s) (see logs/learner.log)");
  }
  if (best_write_failures > 0) {
    failures.push_back("the evaluator could not write the best policy " +
                       std::to_string(static_cast<long long>(best_write_failures)) +
                       " time(s) (see logs/evaluator.log)");
  }

  // The best policy is what is on disk, not what was reported.
  const std::string best_path = (run_dir / "best_policy.pb").string();
  std::optional<policy::LoadedPolicy> on_disk;
  if (fs::exists(best_path)) {
    std::string load_error;
    on_disk = policy::LoadPolicyFile(best_path, &load_error);
    if (!on_disk) failures.push_back("the best policy on disk does not load: " + load_error);
  } else if (result != Result::kStopped) {
    // Stopped early, a run may simply not have one yet; finished, it must.
    failures.push_back("no best policy was written");
  }
  if (on_disk && view.best && on_disk->file.policy_version() != view.best->policy_version()) {
    failures.push_back("the evaluator reported v" + std::to_string(view.best->policy_version()) +
                       " as best, but " + best_path + " holds v" +
                       std::to_string(on_disk->file.policy_version()));
  }
  if (!failures.empty()) result = Result::kFailed;

  if (plots) {
    WriteTrainingCurves(view, start_ns, (run_dir / "plots" / "training.svg").string());
    if (on_disk) WritePolicyFigures(best_path, (run_dir / "plots").string());
  }
  std::cout << "result=" << ResultName(result) << "\n";
  for (const std::string& f : failures) std::cout << "failure=" << f << "\n";
  std::cout << "elapsed_s=" << elapsed << "\n";
  if (solved_at >= 0) std::cout << "time_to_paper_bars_s=" << solved_at << "\n";
  if (precise_at >= 0) std::cout << "time_to_precision_goal_s=" << precise_at << "\n";
  std::cout << "env_steps=" << static_cast<long long>(view.env_steps()) << "\n";
  if (on_disk && on_disk->file.has_report()) {
    const proto::EvaluationReport& b = on_disk->file.report();
    std::cout << "best_version=" << on_disk->file.policy_version() << "\n"
              << "best_score=" << b.score() << "\n"
              << "best_position_success=" << b.position_success_rate() << "\n"
              << "best_steady_state_mean_mm=" << b.steady_state_mean_mm() << "\n"
              << "best_steady_state_max_mm=" << b.steady_state_max_mm() << "\n"
              << "best_tracking_mean_mm=" << b.tracking_mean_mm() << "\n"
              << "best_tracking_max_mm=" << b.tracking_max_mm() << "\n";
  }
  std::cout << "checkpoint_failures=" << static_cast<long long>(checkpoint_failures) << "\n"
            << "best_policy_write_failures=" << static_cast<long long>(best_write_failures) << "\n";
  std::cout << "restarts=" << supervisor.restarts() << "\n";
  std::cout << "best_policy=" << (on_disk ? best_path : "(none)") << "\n"
            << "checkpoints=" << (run_dir / "checkpoints").string() << "\n"
            << "metrics_log=" << metrics_log << "\n"
            << "logs=" << (run_dir / "logs").string() << "\n"
            << "plots=" << (run_dir / "plots").string() << "\n";
  return ResultExitCode(result);
}

}  // namespace
}  // namespace softarm::cli
