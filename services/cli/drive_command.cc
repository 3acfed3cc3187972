// `softarm drive`: runs a policy live against the run's rig (`softarm-rig`, through
// services/common/rig_client.h), one command per control step, open loop (the policy
// observes its own model of the arm, stepped with the same commands, as `play` does) or
// --closed-loop (the observation's tip is the rig's measured one). Takes play's task
// flags (services/cli/task_flags.h), records every step to --out (atomically, also when
// the run ends early) and prints the steady-state error of the held targets, the
// tracking error, the loop's timing and a result= line.
#include <unistd.h>

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "libs/env/reach_env.h"
#include "libs/eval/evaluation.h"
#include "libs/policy/policy_controller.h"
#include "libs/policy/policy_file.h"
#include "libs/util/atomic_file.h"
#include "services/cli/commands.h"
#include "services/cli/rig_session.h"
#include "services/cli/task_flags.h"
#include "services/common/rig_client.h"
#include "services/common/service_runtime.h"

namespace softarm::cli {
namespace {

constexpr const char* kCsvHeader =
    "step,time_s,target_x,target_y,target_z,c1,c2,c3,c4,c5,c6,a1,a2,a3,a4,a5,a6,x,y,z,"
    "model_x,model_y,model_z,error_mm,model_error_mm,latency_ms,driver_latency_ms,status";
// The steady-state window of a held target (the evaluation suite's), shortened for
// short holds; a hold shorter than kMinHoldSteps is a trajectory's pause, not a target.
constexpr int kSteadyStateWindow = 50;
constexpr int kMinHoldSteps = 10;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct DriveOptions {
  std::string policy;
  TaskFlags task;
  bool closed_loop = false;
  std::string out;
  double timeout_s = 2.0;
  std::unique_ptr<services::ConfigOptions> config;
};

struct Row {
  int step = 0;
  double time_s = kNaN;
  Eigen::Vector3d target;
  arm::Lengths commands;
  std::vector<double> applied;  // empty: no answer
  Eigen::Vector3d measured{kNaN, kNaN, kNaN};
  Eigen::Vector3d model;
  double error_mm = kNaN;
  double model_error_mm = kNaN;
  double latency_ms = kNaN;
  double driver_latency_ms = kNaN;
  std::string status;
};

std::string Num(double v, const char* format = "%.4f") {
  if (!std::isfinite(v)) return "";
  char buf[48];
  std::snprintf(buf, sizeof(buf), format, v);
  return buf;
}

std::string Csv(const std::vector<Row>& rows) {
  std::string out = std::string(kCsvHeader) + "\n";
  for (const Row& r : rows) {
    out += std::to_string(r.step) + "," + Num(r.time_s, "%.6f");
    for (int k = 0; k < 3; ++k) out += "," + Num(r.target[k]);
    for (int k = 0; k < 6; ++k) out += "," + Num(r.commands[k]);
    for (int k = 0; k < 6; ++k) out += "," + (r.applied.empty() ? "" : Num(r.applied[k]));
    for (int k = 0; k < 3; ++k) out += "," + Num(r.measured[k]);
    for (int k = 0; k < 3; ++k) out += "," + Num(r.model[k]);
    out += "," + Num(r.error_mm) + "," + Num(r.model_error_mm) + "," + Num(r.latency_ms, "%.3f") +
           "," + Num(r.driver_latency_ms, "%.3f") + "," + r.status + "\n";
  }
  return out;
}

// Mean of the finite values of err[begin, end); NaN when none.
double MeanOf(const std::vector<Row>& rows, int begin, int end, double* worst = nullptr) {
  double sum = 0, max = 0;
  int n = 0;
  for (int s = begin; s < end; ++s) {
    if (!std::isfinite(rows[s].error_mm)) continue;
    sum += rows[s].error_mm;
    max = std::max(max, rows[s].error_mm);
    ++n;
  }
  if (worst) *worst = n ? max : kNaN;
  return n ? sum / n : kNaN;
}

struct Errors {
  int held = 0;  // held targets scored
  double steady_state_mean_mm = kNaN;
  double steady_state_max_mm = kNaN;
  double tracking_mean_mm = kNaN;
  double tracking_max_mm = kNaN;
};

// Steady state: for each run of one target held at least kMinHoldSteps (a --target run
// is one), the mean measured error over its last min(50, its length) steps (a
// trajectory's holds: half of them at most, the other half is the approach). Tracking:
// over the steps after the settle period, as the evaluation suite's.
Errors Score(const Task& task, const std::vector<Row>& rows) {
  Errors e;
  const int n = static_cast<int>(rows.size());
  std::vector<double> means;
  for (int begin = 0; begin < n;) {
    int end = begin + 1;
    while (end < n && task.TargetAt(end) == task.TargetAt(begin)) ++end;
    const int length = end - begin;
    if (length >= kMinHoldSteps || (!task.trajectory && end == n)) {
      const int window = task.trajectory ? std::min(kSteadyStateWindow, std::max(1, length / 2))
                                         : std::min(kSteadyStateWindow, length);
      const double mean = MeanOf(rows, end - window, end);
      if (std::isfinite(mean)) means.push_back(mean);
    }
    begin = end;
  }
  e.held = static_cast<int>(means.size());
  if (!means.empty()) {
    double sum = 0;
    for (double m : means) sum += m;
    e.steady_state_mean_mm = sum / means.size();
    e.steady_state_max_mm = *std::max_element(means.begin(), means.end());
  }
  if (task.trajectory) {
    e.tracking_mean_mm =
        MeanOf(rows, std::min(task.trajectory->settle_steps(), n), n, &e.tracking_max_mm);
  }
  return e;
}

// The loop's timing from the answered states: intervals between consecutive steps'
// sent_time_ns, and how far each is from the control step.
std::string TimingLine(const std::vector<std::int64_t>& sent_ns, double control_step_s) {
  if (sent_ns.size() < 3 || control_step_s <= 0) return "timing: too few steps\n";
  std::vector<double> interval_ms, jitter_ms;
  for (size_t i = 1; i < sent_ns.size(); ++i) {
    const double ms = (sent_ns[i] - sent_ns[i - 1]) * 1e-6;
    interval_ms.push_back(ms);
    jitter_ms.push_back(std::abs(ms - control_step_s * 1e3));
  }
  const double p50 = eval::Percentile(interval_ms, 0.5);
  char line[320];
  if (std::abs(p50 - control_step_s * 1e3) > 0.5 * control_step_s * 1e3) {
    std::snprintf(line, sizeof(line),
                  "timing: the rig stepped on each command (lock-step, not paced at its %.1f ms "
                  "control step): interval_ms p50=%.3f max=%.3f\n",
                  control_step_s * 1e3, p50,
                  *std::max_element(interval_ms.begin(), interval_ms.end()));
    return line;
  }
  std::snprintf(line, sizeof(line),
                "timing: %zu intervals at the %.1f ms control step: interval_ms p50=%.3f "
                "p99=%.3f max=%.3f jitter_ms p50=%.3f p99=%.3f max=%.3f\n",
                interval_ms.size(), control_step_s * 1e3, p50, eval::Percentile(interval_ms, 0.99),
                *std::max_element(interval_ms.begin(), interval_ms.end()),
                eval::Percentile(jitter_ms, 0.5), eval::Percentile(jitter_ms, 0.99),
                *std::max_element(jitter_ms.begin(), jitter_ms.end()));
  return line;
}

// result= of an error from the rig, from what the rig last said.
std::string ResultOf(const util::Error& error, const std::optional<proto::RigState>& latest) {
  if (latest && latest->status() == proto::RigState::ESTOPPED) return "estopped";
  if (latest && latest->status() == proto::RigState::FAULT) return "fault";
  if (latest && latest->status() == proto::RigState::HOLDING &&
      latest->status_text().starts_with("watchdog")) {
    return "watchdog";
  }
  if (error.code() == util::ErrorCode::kBusy) return "busy";
  if (error.code() == util::ErrorCode::kUnavailable) return "lost";
  return "failed";
}

int RunDrive(const DriveOptions& o) {
  const std::optional<services::RunConfig> config = o.config->LoadOrReport("softarm drive");
  if (!config) return kExitUsage;
  if (util::Status run = CheckRunIdGiven(*o.config); !run.ok()) {
    std::cerr << "softarm drive: " << run.error().message() << "\n";
    return kExitUsage;
  }
  std::optional<Task> task;
  try {
    task = ResolveTask(o.task);
  } catch (const TaskUsageError& e) {
    std::cerr << "softarm drive: " << e.what() << "\n";
    return kExitUsage;
  } catch (const std::invalid_argument& e) {
    std::cerr << "softarm drive: " << e.what() << "\n";
    return kExitUsage;
  }
  const util::Result<policy::LoadedPolicy> loaded = policy::LoadPolicyFile(o.policy);
  if (!loaded.ok()) {
    std::cerr << "softarm drive: --policy: " << loaded.error().message() << "\n";
    return kExitFailure;
  }
  const util::Result<arm::Lengths> start = StartLengths(o.task, loaded->env);
  if (!start.ok()) {
    std::cerr << "softarm drive: " << start.error().message() << "\n";
    return kExitUsage;
  }
  const int steps = task->num_steps();
  // The policy's own environment, as the evaluation runs it: reaching does not end the
  // run and no time limit intervenes.
  env::EnvSettings settings = loaded->env;
  settings.terminate_on_success = false;
  // No time limit within the run (drive never resets the model; env.max_steps' bound).
  settings.max_steps = static_cast<int>(std::min<long long>(steps + 1LL, kMaxTaskSteps));
  settings.start = env::StartMode::kStraight;
  settings.motion.moving_fraction = 0;
  env::BatchedReachEnv model(settings, 1, 1);
  model.ResetTo(0, *start, task->TargetAt(0));
  const env::Controller controller = policy::PolicyController(loaded->actor);
  const std::chrono::milliseconds timeout = TimeoutOf(o.timeout_s);
  util::Result<RigSession> session =
      OpenRig(*config, "drive-" + std::to_string(::getpid()), timeout);
  if (!session.ok()) {
    std::cerr << "softarm drive: " << session.error().message() << "\n";
    std::cout << "result=lost\n";
    return session.error().exit_code();
  }
  services::RigClient& rig = *session->client;
  services::InstallStopSignals();

  std::vector<Row> rows;
  rows.reserve(steps);
  std::vector<std::int64_t> sent_ns;
  double control_step_s = 0;
  int stale = 0;
  std::optional<util::Error> failure;
  bool stopped = false;
  std::vector<float> action(env::kActionDim);
  for (int step = 0; step < steps; ++step) {
    if (services::StopRequested()) {
      stopped = true;
      break;
    }
    controller(model, action);
    model.Step(action);
    Row row;
    row.step = step + 1;
    row.target = model.target(0);
    row.commands = model.commands(0);
    row.model = model.tip(0);
    row.model_error_mm = model.distances()[0];
    const auto t0 = std::chrono::steady_clock::now();
    util::Result<proto::RigState> state =
        rig.Step(std::span<const double>(row.commands.data(), 6), timeout);
    row.latency_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (!state.ok()) {
      row.status = "ERROR";
      row.latency_ms = kNaN;
      rows.push_back(row);
      failure = std::move(state).error();
      break;
    }
    const proto::RigState& s = *state;
    row.applied.assign(s.applied_mm().begin(), s.applied_mm().end());
    row.status = services::RigStatusName(s.status());
    row.driver_latency_ms = s.driver_latency_s() * 1e3;
    if (sent_ns.empty()) sent_ns.reserve(steps);
    sent_ns.push_back(s.sent_time_ns());
    row.time_s = (s.sent_time_ns() - sent_ns.front()) * 1e-9;
    control_step_s = s.control_step_s();
    if (s.tip_mm_size() == 3) {
      row.measured = {s.tip_mm(0), s.tip_mm(1), s.tip_mm(2)};
      row.error_mm = (row.measured - row.target).norm();
      // Closed loop, the policy's next observation is built on the measured tip.
      if (o.closed_loop) model.SetMeasuredTip(0, row.measured);
    } else {
      ++stale;  // closed loop falls back to the model's tip for this step
    }
    rows.push_back(row);
    if (step + 1 < steps) model.SetTarget(0, task->TargetAt(step + 1));
  }
  // Release the rig at once, whatever happened (a faulted or e-stopped rig ignores it).
  const util::Status finished = rig.Finish();

  const std::string csv = Csv(rows);
  if (const util::Status written = util::WriteFileAtomically(o.out, csv); !written.ok()) {
    std::cerr << "softarm drive: --out: " << written.error().message() << "\n";
    if (!failure) failure = written.error().WithContext("--out");
  }

  const Errors e = Score(*task, rows);
  char line[400];
  const std::string title = task->trajectory ? "trajectory " + task->trajectory->name()
                                             : "target (" + Num(task->target->x(), "%g") + ", " +
                                                   Num(task->target->y(), "%g") + ", " +
                                                   Num(task->target->z(), "%g") + ") mm";
  std::snprintf(line, sizeof(line),
                "drive: policy, %s, %s, %zu of %d steps on the rig (run '%s'): "
                "steady_state_error_mm=%s (mean of %d held targets, max %s) "
                "final_error_mm=%s stale_measurements=%d\n",
                title.c_str(), o.closed_loop ? "closed loop" : "open loop", rows.size(), steps,
                config->run_id.c_str(), Num(e.steady_state_mean_mm).c_str(), e.held,
                Num(e.steady_state_max_mm).c_str(),
                Num(rows.empty() ? kNaN : rows.back().error_mm).c_str(), stale);
  std::cout << line;
  if (task->trajectory) {
    std::snprintf(line, sizeof(line),
                  "tracking: mean_tracking_error_mm=%s max_tracking_error_mm=%s (after %d settle "
                  "steps)\n",
                  Num(e.tracking_mean_mm).c_str(), Num(e.tracking_max_mm).c_str(),
                  task->trajectory->settle_steps());
    std::cout << line;
  }
  std::cout << TimingLine(sent_ns, control_step_s) << "wrote " << o.out << "\n";
  if (!finished.ok()) {
    std::cerr << "softarm drive: warning: releasing the rig: " << finished.error().message()
              << "\n";
  }
  if (failure) {
    std::cerr << "softarm drive: stopped after " << rows.size() << " of " << steps
              << " steps: " << failure->message() << "\n";
    std::cout << "result=" << ResultOf(*failure, rig.stopped_by() ? rig.stopped_by() : rig.Latest())
              << "\n";
    return kExitFailure;
  }
  if (stopped) {
    std::cerr << "softarm drive: stopped by signal after " << rows.size() << " of " << steps
              << " steps; the rig was released\n";
    std::cout << "result=stopped\n";
    return kExitStopped;
  }
  std::cout << "result=ok\n";
  return kExitOk;
}

constexpr const char* kDescription =
    "TASK is one of: --target X Y Z | --trajectory NAME | --trajectory-file FILE (the task\n"
    "flags of `softarm play`).\n\n"
    "Runs a policy file live on the run's rig (softarm-rig --run.id RUN), one command per\n"
    "control step, each sent after the rig answered the last. Open loop (default) the\n"
    "policy observes its own model of the arm stepped with the same commands, as `play`;\n"
    "--closed-loop its observation's tip is the rig's measured tip (the model's where a\n"
    "measurement is missing). Every step goes to --out as CSV:\n"
    "  step,time_s,target_x,target_y,target_z,c1..c6,a1..a6,x,y,z,model_x,model_y,model_z,\n"
    "  error_mm,model_error_mm,latency_ms,driver_latency_ms,status\n"
    "c: the commands sent, a: what the rig applied after its envelope, x,y,z: the measured\n"
    "tip (empty when stale), model_*: the model's tip, error_mm: measured tip to target,\n"
    "latency_ms: command to answer, status: the rig's (ACTIVE, ...; ERROR for a step the\n"
    "rig did not answer). Prints the steady-state error of the held targets, the\n"
    "tracking error after the settle period, the loop's timing (interval and jitter\n"
    "p50/p99/max against the rig's control step when the rig paces the loop) and\n"
    "result=ok|stopped|estopped|fault|watchdog|lost|busy|failed.\n\n"
    "Exit codes: 0 done, 1 the rig faulted, was e-stopped, let drive go (its watchdog,\n"
    "after a stall), vanished (no answer within\n"
    "--timeout) or no rig answered (the CSV holds the steps done), 2 usage or\n"
    "configuration error, 3 the rig serves another client, 130 SIGINT/SIGTERM (the rig is\n"
    "released with a last command first).";

}  // namespace

void AddDriveCommand(CLI::App& root, CommandTable& table) {
  auto o = std::make_shared<DriveOptions>();
  CLI::App* app = AddSubcommand(root, "drive", "run a policy live on the run's rig (softarm-rig)",
                                kDescription);
  app->add_option("--policy", o->policy, "policy file (softarm.proto.PolicyFile) to run")
      ->required()
      ->type_name("FILE");
  AddTaskFlags(*app, o->task);
  app->add_flag("--closed-loop", o->closed_loop,
                "observe the measured tip instead of the model's (closed loop)");
  app->add_option("--out", o->out, "CSV of every step (written atomically, also on failure)")
      ->required()
      ->type_name("FILE.csv");
  app->add_option("--timeout", o->timeout_s, "seconds to wait for the rig's answer to a step")
      ->capture_default_str()
      ->check(CLI::Range(0.001, 600.0));
  o->config = std::make_unique<services::ConfigOptions>(*app);
  table.Bind(app, [o] { return RunDrive(*o); });
}

}  // namespace softarm::cli
