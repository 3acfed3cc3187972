// `softarm train` as an app: a whole training run on this host. Launches the learner, N
// workers and the evaluator as child processes, supervises them, shows progress, stops
// at the goal, the budget or a stop request, and prints where everything is.
//
// Steps of Run(), in order:
//   PrepareRun()     refuses a run whose learner or evaluator is running (exit 1), makes
//                    <run>/logs and <run>/plots, writes <run>/config.txt (exit 1 when it
//                    cannot) and prints the header line.
//   StartChildren()  joins the run's metrics and reports (services/train/run_monitor.h),
//                    then starts every child (services/train/supervisor.h).
//   Supervise()      polls children, monitor and progress every 250 ms (500 ms off a
//                    terminal) until DecideStop() (services/train/stop_policy.h) says why
//                    to stop.
//   StopChildren()   says why and stops every child (SIGTERM, SIGKILL after the grace).
//   Summarise()      the post-mortem and the Summary (services/train/train_summary.h),
//                    the end-of-run figures, then the summary lines.
// Run() returns the summary's exit code: 0 goal or budget, 130 stopped, 1 failed.
//
// Contract: the caller owns the transport (a DDS participant as the "operator" role in
// the CLI, the in-process one in tests) and keeps it alive while the app runs; only
// messages from this process's own children count. `config` must have passed
// PrepareTrainConfig(). Run() blocks for the whole run; call it once. Stop() may be called
// from any thread (the CLI ties SIGINT/SIGTERM to it). Run() throws TransportError when
// the monitor cannot join the transport. Progress and the summary go to `out`, problems
// of the run folder and the figures to `err`.
#ifndef SOFTARM_SERVICES_TRAIN_TRAIN_APP_H_
#define SOFTARM_SERVICES_TRAIN_TRAIN_APP_H_

#include <chrono>
#include <cstdint>
#include <iostream>
#include <optional>
#include <set>
#include <string>

#include "libs/transport/pubsub.h"
#include "services/common/run_config.h"
#include "services/common/service_runtime.h"
#include "services/train/progress_line.h"
#include "services/train/run_monitor.h"
#include "services/train/stop_policy.h"
#include "services/train/supervisor.h"
#include "services/train/train_summary.h"

namespace softarm::train {

// What `softarm train` knows besides the loaded configuration.
struct TrainFlags {
  bool sets_run_id = false;         // run.id given as a flag or in the --config file
  bool sets_loopback_only = false;  // likewise transport.loopback_only
  std::string security_dir;         // --security DIR; empty: not given
};

// Train's own configuration rules, applied to a loaded configuration: a new run id
// (run_YYYYmmdd_HHMMSS) unless one is set, transport.loopback_only true unless set,
// run.root and security.dir made absolute, --security DIR turning security on; then the
// refusals: security.identity set, secure workers on another DDS vendor, a missing
// identity of any role the run uses, a run.root that is not local. Returns the problem
// (the caller prints "softarm train: configuration error: <problem>" and exits 2), or
// nullopt.
std::optional<std::string> PrepareTrainConfig(services::RunConfig& config, const TrainFlags& flags);

struct TrainAppOptions {
  bool quiet = false;  // no progress line, only messages and the summary
  bool plots = true;   // draw plots/training.svg and the best policy's figures
  bool tty = false;    // `out` is a terminal: redraw the progress line, wrap messages
  // Folder of softarm-learner, softarm-worker and softarm-evaluator; empty: this
  // executable's folder.
  std::string bin_dir;
  // How long StopChildren() waits before SIGKILL.
  std::chrono::milliseconds stop_grace{15000};
  std::ostream* out = &std::cout;
  std::ostream* err = &std::cerr;
};

class TrainApp {
 public:
  TrainApp(services::RunConfig config, TrainAppOptions options,
           transport::Participant& participant);
  TrainApp(const TrainApp&) = delete;
  TrainApp& operator=(const TrainApp&) = delete;

  int Run();
  void Stop() { stop_.Stop(); }
  // The summary Run() printed; nullopt before it ends (or when it refused to start).
  const std::optional<Summary>& summary() const { return summary_; }

 private:
  using Clock = std::chrono::steady_clock;

  std::optional<int> PrepareRun();  // an exit code when the run cannot start
  void StartChildren();
  StopReason Supervise();
  void Tick(RunObservation& observed);  // polls children and monitor, shows progress
  void ShowProgress(const RunView& view, double elapsed);
  void StopChildren(StopReason reason);
  Summary Summarise(StopReason reason);
  void DrawPlots(const RunView& view, const Summary& summary);
  void Say(const std::string& text);  // a one-off line, over the progress line
  std::string Wrap(const std::string& text);
  double Elapsed() const;

  const services::RunConfig config_;
  const TrainAppOptions options_;
  transport::Participant& participant_;
  std::ostream& out_;
  std::ostream& err_;
  const std::string run_dir_;
  const std::string config_path_;
  const std::string metrics_log_;
  const std::string best_path_;
  services::StopSource stop_;
  Supervisor supervisor_;
  std::optional<RunMonitor> monitor_;
  std::optional<TerminalColumns> columns_;  // on a terminal only
  EtaSmoother eta_;
  std::optional<Summary> summary_;

  Clock::time_point start_;
  std::int64_t start_ns_ = 0;
  Clock::time_point last_line_;
  std::optional<double> solved_at_, precise_at_;  // seconds to the paper's bars, the goal
  double stopped_after_s_ = 0;
  std::set<std::string> reported_conflicts_;
};

}  // namespace softarm::train

#endif  // SOFTARM_SERVICES_TRAIN_TRAIN_APP_H_
