#include "services/train/train_app.h"

#include <unistd.h>

#include <ctime>
#include <filesystem>
#include <sstream>
#include <utility>
#include <vector>

#include "libs/eval/ranking.h"
#include "libs/plot/svg_chart.h"
#include "libs/policy/policy_controller.h"
#include "libs/policy/policy_file.h"
#include "libs/report/paper_figures.h"
#include "libs/report/training_history.h"
#include "libs/util/atomic_file.h"
#include "services/common/command_line.h"
#include "services/common/metric_names.h"
#include "services/common/process_identity.h"
#include "services/common/run_lock.h"

namespace softarm::train {
namespace {

namespace fs = std::filesystem;

std::string DefaultRunId() {
  const std::time_t now = std::time(nullptr);
  char buf[64];
  std::strftime(buf, sizeof(buf), "run_%Y%m%d_%H%M%S", std::localtime(&now));
  return buf;
}

std::string SelfFolder() {
  std::error_code ec;
  return fs::read_symlink("/proc/self/exe", ec).parent_path().string();
}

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

// What the progress line shows (services/train/progress_line.h formats it).
ProgressFields Progress(const RunView& v, double elapsed, const services::RunConfig& config) {
  ProgressFields f;
  f.elapsed_s = elapsed;
  f.budget_seconds = config.train.budget_seconds;
  f.budget_env_steps = static_cast<double>(config.train.budget_env_steps);
  f.env_steps = v.env_steps();
  f.env_steps_per_s = v.env_steps_per_s();
  f.workers = config.train.workers;
  f.workers_live = v.live(services::metric::kRoleWorker, std::chrono::seconds(5));
  for (const auto& [source, p] : v.processes) {
    if (p.metrics.role() == services::metric::kRoleLearner) {
      f.updates = p.Counter(services::metric::kUpdates);
      f.updates_per_s = p.Gauge(services::metric::kUpdatesPerS);
    }
  }
  if (const std::optional<RunView::TrainSuccess> s = v.train_success()) {
    f.train_success = s->rate;
    f.train_success_age_s = s->age_s;
  }
  f.waiting_fraction = v.workers_waiting_fraction();
  if (v.best) {
    f.best = BestEvalFields{v.best->policy_version(), v.best->position_success_rate(),
                            v.best->steady_state_mean_mm(), v.best->tracking_mean_mm(),
                            v.best->tracking_max_mm()};
  }
  return f;
}

BestPolicy BestOf(const proto::PolicyFile& file) {
  const proto::EvaluationReport& b = file.report();
  return BestPolicy{file.policy_version(),     b.score(),
                    b.position_success_rate(), b.steady_state_mean_mm(),
                    b.steady_state_max_mm(),   b.tracking_mean_mm(),
                    b.tracking_max_mm()};
}

}  // namespace

std::optional<std::string> PrepareTrainConfig(services::RunConfig& config,
                                              const TrainFlags& flags) {
  if (!flags.sets_run_id) config.run_id = DefaultRunId();
  // One host: the children and the monitor need no other.
  if (!flags.sets_loopback_only) config.transport.loopback_only = true;
  // The children run with the same config.txt from any working directory.
  config.run_root = fs::absolute(config.run_root).string();
  if (!flags.security_dir.empty()) {
    config.security.enabled = true;
    config.security.dir = flags.security_dir;
  }
  if (config.security.enabled && !config.security.dir.empty()) {
    config.security.dir = fs::absolute(config.security.dir).lexically_normal().string();
  }
  if (config.security.enabled && !config.security.identity.empty()) {
    return "security.identity: must be empty for softarm train (each process takes its own "
           "role's identity)";
  }
  if (config.security.enabled && !config.train.worker_dds.empty() &&
      config.train.worker_dds != transport::BackendName(config.transport.backend)) {
    // Fast DDS 2.9.1 starts the handshake with DH+MODP-2048-256 and a raw public key that
    // Cyclone 0.10.2 cannot decode ("Begin handshake reply failed"): such pairs only
    // match when Cyclone happens to start it (docs/security.md#vendors).
    return "train.worker_dds: DDS Security between Fast DDS 2.9 and Cyclone DDS 0.10 does not "
           "complete reliably; use one vendor for a secure run (see docs/security.md)";
  }
  if (std::optional<std::string> problem = SecurityProblem(config)) return problem;
  try {
    services::CheckLocalRunRoot(config);
  } catch (const services::ConfigError& e) {
    return std::string(e.what());
  }
  return std::nullopt;
}

TrainApp::TrainApp(services::RunConfig config, TrainAppOptions options,
                   transport::Participant& participant)
    : config_(std::move(config)),
      options_(std::move(options)),
      participant_(participant),
      out_(*options_.out),
      err_(*options_.err),
      run_dir_(config_.RunDir()),
      config_path_((fs::path(run_dir_) / "config.txt").string()),
      metrics_log_((fs::path(run_dir_) / "metrics.jsonl").string()),
      best_path_((fs::path(run_dir_) / "best_policy.pb").string()),
      supervisor_(config_.train.max_restarts) {
  if (options_.tty) columns_.emplace(STDOUT_FILENO);
}

int TrainApp::Run() {
  if (std::optional<int> refused = PrepareRun()) return *refused;
  StartChildren();
  const StopReason reason = Supervise();
  StopChildren(reason);
  summary_ = Summarise(reason);
  for (const std::string& line : SummaryLines(*summary_)) out_ << line << "\n";
  out_.flush();
  return ExitCode(*summary_);
}

std::optional<int> TrainApp::PrepareRun() {
  const fs::path run_dir = run_dir_;
  // One learner and one evaluator per run: refuse before anything is started or written.
  for (const char* role : {"learner", "evaluator"}) {
    std::string holder;
    if (services::RunLock::Held(run_dir_, role, &holder)) {
      err_ << "softarm train: run " << config_.run_id << " already has a running " << role << " ("
           << (run_dir / (std::string(role) + ".lock")).string() << ": " << holder << ")\n";
      return services::kExitFailure;
    }
  }
  fs::create_directories(run_dir / "logs");
  fs::create_directories(run_dir / "plots");
  std::string error;
  if (!util::WriteFileAtomically(config_path_, services::DumpRunConfig(config_), &error)) {
    err_ << "softarm train: " << error << "\n";
    return services::kExitFailure;
  }
  std::ostringstream header;
  header << "softarm train: run " << config_.run_id << " (preset " << config_.preset << ", "
         << config_.train.workers << " workers, DDS "
         << transport::BackendName(config_.transport.backend)
         << (config_.train.worker_dds.empty() ? "" : ", workers on " + config_.train.worker_dds)
         << ") in " << run_dir_;
  out_ << Wrap(header.str()) << std::endl;
  return std::nullopt;
}

void TrainApp::StartChildren() {
  const std::string bin_dir = options_.bin_dir.empty() ? SelfFolder() : options_.bin_dir;
  auto add = [&](const std::string& name, const std::string& binary,
                 std::vector<std::string> extra) {
    ChildSpec spec{name,
                   {(fs::path(bin_dir) / binary).string(), "--config", config_path_},
                   (fs::path(run_dir_) / "logs" / (name + ".log")).string()};
    spec.argv.insert(spec.argv.end(), extra.begin(), extra.end());
    supervisor_.Add(std::move(spec));
  };
  add("learner", "softarm-learner", {});
  add("evaluator", "softarm-evaluator", {});
  for (int i = 0; i < config_.train.workers; ++i) {
    std::vector<std::string> extra = {"--worker.id", "worker-" + std::to_string(i),
                                      "--worker.index", std::to_string(i)};
    if (!config_.train.worker_dds.empty()) {
      extra.insert(extra.end(), {"--transport.dds", config_.train.worker_dds});
    }
    add("worker-" + std::to_string(i), "softarm-worker", extra);
  }
  // Only this run's children count for progress, the stop condition and the log; any
  // other sender on the run id shows up as a conflict.
  const std::string host = services::HostName();
  const auto self = static_cast<std::uint32_t>(::getpid());
  monitor_.emplace(participant_, metrics_log_, [host, self](const proto::ProcessIdentity& sender) {
    return sender.parent_pid() == self && sender.host() == host;
  });
  start_ns_ = services::NowNs();
  start_ = Clock::now();
  last_line_ = start_ - std::chrono::hours(1);
  supervisor_.StartAll();
}

StopReason TrainApp::Supervise() {
  const StopRules rules = StopRulesOf(config_.train);
  for (;;) {
    RunObservation observed;
    observed.interrupted = stop_.stop_requested() || services::StopRequested();
    if (!observed.interrupted) Tick(observed);
    const StopReason reason = DecideStop(observed, rules);
    if (reason != StopReason::kContinue) {
      stopped_after_s_ = Elapsed();
      return reason;
    }
    stop_.WaitFor(std::chrono::milliseconds(options_.tty ? 250 : 500));
  }
}

void TrainApp::Tick(RunObservation& observed) {
  for (const std::string& e : supervisor_.Poll()) Say("softarm train: " + e);
  if (supervisor_.any_failed()) {
    observed.child_failed = true;
    return;
  }
  const RunView view = monitor_->View();
  const double elapsed = Elapsed();
  observed.elapsed_s = elapsed;
  for (const std::string& c : view.Conflicts(std::chrono::seconds(5))) {
    if (reported_conflicts_.insert(c).second) Say("softarm train: error: " + c);
  }
  ShowProgress(view, elapsed);
  observed.env_steps = view.env_steps();
  if (view.best) {
    observed.best_meets_paper_bars = view.best->meets_paper_bars();
    observed.best_goal_tier = eval::GoalTier(*view.best);
    if (observed.best_meets_paper_bars && !solved_at_) solved_at_ = elapsed;
    if (observed.best_goal_tier == 2 && !precise_at_) precise_at_ = elapsed;
  }
}

void TrainApp::ShowProgress(const RunView& view, double elapsed) {
  if (options_.quiet) return;
  if (!options_.tty && Clock::now() - last_line_ < std::chrono::seconds(10)) return;
  ProgressFields fields = Progress(view, elapsed, config_);
  fields.seconds_left = eta_.Update(SecondsLeft(fields), elapsed);
  if (options_.tty) {
    // One column spare: a line that fills the last column wraps on some terminals.
    // Clearing after the text (not before) keeps the redraw from flickering.
    out_ << "\r" << FitProgressLine(fields, columns_->Columns() - 1) << "\033[K" << std::flush;
  } else {
    out_ << FullProgressLine(fields) << std::endl;
  }
  last_line_ = Clock::now();
}

void TrainApp::StopChildren(StopReason reason) {
  if (options_.tty) out_ << "\n";
  out_ << Wrap("softarm train: " + StopMessage(reason) + " after " +
               std::to_string(static_cast<int>(stopped_after_s_)) + " s; stopping the processes")
       << std::endl;
  supervisor_.StopAll(options_.stop_grace);
}

Summary TrainApp::Summarise(StopReason reason) {
  const RunView view = monitor_->View();
  // What went wrong, from the children's exits and their last metrics: any of it makes
  // the run failed, whatever stopped it.
  PostMortemInputs in;
  in.child_failures = supervisor_.Failures();
  for (const std::string& f : supervisor_.StopFailures()) in.child_failures.push_back(f);
  in.checkpoint_failures =
      view.CounterOf(services::metric::kRoleLearner, services::metric::kCheckpointFailures);
  in.best_write_failures =
      view.CounterOf(services::metric::kRoleEvaluator, services::metric::kBestWriteFailures);
  in.best_path = best_path_;
  in.stopped_early = ResultOf(reason) == Result::kStopped;
  if (view.best) in.best_reported_version = view.best->policy_version();
  // The best policy is what is on disk, not what was reported.
  std::optional<policy::LoadedPolicy> on_disk;
  in.best_exists = fs::exists(best_path_);
  if (in.best_exists) {
    std::string load_error;
    on_disk = policy::LoadPolicyFile(best_path_, &load_error);
    if (on_disk) {
      in.best_on_disk_version = on_disk->file.policy_version();
    } else {
      in.best_load_error = load_error;
    }
  }
  Summary s;
  s.failures = PostMortem(in);
  s.result = FinalResult(reason, s.failures);
  s.elapsed_s = stopped_after_s_;
  s.time_to_paper_bars_s = solved_at_;
  s.time_to_precision_goal_s = precise_at_;
  s.env_steps = view.env_steps();
  if (on_disk && on_disk->file.has_report()) s.best = BestOf(on_disk->file);
  s.checkpoint_failures = in.checkpoint_failures;
  s.best_policy_write_failures = in.best_write_failures;
  s.restarts = supervisor_.restarts();
  if (on_disk) s.best_policy = best_path_;
  const fs::path run_dir = run_dir_;
  s.checkpoints = (run_dir / "checkpoints").string();
  s.metrics_log = metrics_log_;
  s.logs = (run_dir / "logs").string();
  s.plots = (run_dir / "plots").string();
  if (options_.plots) DrawPlots(view, s);
  return s;
}

// plots/training.svg: the evaluation curve as the run saw it; with a best policy on disk,
// plots/position_*.svg and tracking_*.svg: that policy on the paper's tasks.
void TrainApp::DrawPlots(const RunView& view, const Summary& summary) {
  std::string error;
  if (!plot::WriteSvg((fs::path(summary.plots) / "training.svg").string(),
                      report::TrainProgressFigure(view.reports, start_ns_), &error)) {
    err_ << "softarm train: " << error << "\n";
  }
  if (!summary.best_policy) return;
  auto loaded = policy::LoadPolicyFile(*summary.best_policy, &error);
  if (!loaded) return;
  if (!report::WriteEndOfRunFigures(loaded->env, policy::PolicyController(loaded->actor),
                                    summary.plots, &error)) {
    err_ << "softarm train: " << error << "\n";
  }
}

void TrainApp::Say(const std::string& text) {
  out_ << (options_.tty ? "\r\033[K" : "") << Wrap(text) << std::endl;
}

// One-off messages on a terminal wrap at spaces, not mid-word.
std::string TrainApp::Wrap(const std::string& text) {
  return options_.tty ? WrapForTerminal(text, columns_->Columns() - 1) : text;
}

double TrainApp::Elapsed() const {
  return std::chrono::duration<double>(Clock::now() - start_).count();
}

}  // namespace softarm::train
