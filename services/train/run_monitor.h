// Follows a run from the outside: subscribes to its metrics and evaluation-report topics
// and keeps the latest snapshot per process, the report history and the best report.
// Used by `softarm train` (progress line, stop condition, curves) and `softarm watch`.
//
// Contract: callbacks arrive on the transport's subscriber threads; every accessor
// returns a copy under a mutex, so callers on any thread see a consistent view. When
// `jsonl_path` is non-empty every metrics message and report is appended to it as one
// JSON line (flushed per line; the format is libs/report/metrics_log.h's). Construction
// joins DDS and throws TransportError when it cannot.
//
// Every sender's identity (proto/identity.proto) is tracked whether or not `accept`
// takes its messages: Conflicts() names two learners or two evaluators of the run (or two
// processes under one worker name) whose lifetimes overlap, which a healthy run never
// has (the run locks and restarts are sequential). When `accept` is set, only messages
// it accepts reach the view and the log (`softarm train` accepts its own children).
#ifndef SOFTARM_SERVICES_TRAIN_RUN_MONITOR_H_
#define SOFTARM_SERVICES_TRAIN_RUN_MONITOR_H_

#include <chrono>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "libs/report/metrics_log.h"
#include "libs/transport/pubsub.h"
#include "proto/evaluation.pb.h"
#include "proto/metrics.pb.h"

namespace softarm::train {

struct ProcessView {
  proto::Metrics metrics;
  std::chrono::steady_clock::time_point received;
  // The counters as received over the last kRateWindow (oldest first), for rates that
  // a process's pauses between snapshots do not make jump.
  struct CounterSample {
    std::chrono::steady_clock::time_point at;
    std::map<std::string, double> counters;
  };
  std::deque<CounterSample> history;
  // Per second over the history when it spans at least a few seconds; otherwise the
  // process's own gauge `fallback_gauge` (its last metrics window).
  double SmoothedRate(const std::string& counter, const std::string& fallback_gauge) const;
  double Gauge(const std::string& name, double fallback = 0) const;
  double Counter(const std::string& name, double fallback = 0) const;
};

// Span of the env-step history a rate is taken over.
inline constexpr std::chrono::seconds kRateWindow(20);

struct RunView {
  std::map<std::string, ProcessView> processes;  // by source
  std::vector<proto::EvaluationReport> reports;  // learned policies, arrival order
  std::optional<proto::EvaluationReport> best;
  std::optional<proto::EvaluationReport> baseline;
  struct Sender {
    proto::ProcessIdentity identity;
    std::chrono::steady_clock::time_point first, last;
  };
  // By role + name, then by incarnation.
  std::map<std::string, std::map<std::string, Sender>> senders;
  // Two senders for one learner, evaluator or worker name, both heard within `within`
  // and overlapping by more than two metrics periods: one line each.
  std::vector<std::string> Conflicts(std::chrono::seconds within) const;
  // The counter of the (first) process with `role`, 0 when none.
  double CounterOf(const std::string& role, const std::string& name) const;
  // Sums over the workers (the rate over the live ones, smoothed over kRateWindow).
  double env_steps() const;
  double env_steps_per_s() const;
  // The live workers' mean share of time spent waiting for the learner (0 when none).
  double workers_waiting_fraction() const;
  // The live workers' mean training success, and the age of the oldest episodes behind
  // it; nullopt before any episode ended.
  struct TrainSuccess {
    double rate = 0;
    double age_s = 0;
  };
  std::optional<TrainSuccess> train_success() const;
  int live(const std::string& role, std::chrono::seconds within) const;
};

class RunMonitor {
 public:
  using Accept = std::function<bool(const proto::ProcessIdentity& sender)>;
  RunMonitor(transport::Participant& participant, const std::string& jsonl_path,
             Accept accept = {});
  ~RunMonitor();
  RunView View() const;

 private:
  void OnMetrics(proto::Metrics&& m);
  void OnReport(proto::EvaluationReport&& r);
  void Log(const std::string& line);
  void Saw(const proto::ProcessIdentity& sender, const std::string& fallback_role,
           const std::string& fallback_name);

  Accept accept_;
  mutable std::mutex mu_;
  RunView view_;
  std::unique_ptr<report::MetricsLogWriter> log_;  // null: no log
  std::unique_ptr<transport::Subscriber<proto::Metrics>> metrics_;
  std::unique_ptr<transport::Subscriber<proto::EvaluationReport>> reports_;
};

// One-line JSON renderings (for --json and the metrics log): the metrics log's own.
using report::ToJson;

}  // namespace softarm::train

#endif  // SOFTARM_SERVICES_TRAIN_RUN_MONITOR_H_
