// What every softarm process shares: the stop signal, metrics snapshots, the standard
// command-line handling (--help, --config, exit codes) and logging set-up.
//
// Contract: InstallStopSignals() makes SIGINT and SIGTERM set a flag that StopRequested()
// reads and WaitForStop() sleeps on (async-signal-safe: the handler only writes an atomic
// and a pipe). ServiceMain() parses the command line, loads and validates the
// configuration before anything joins DDS (exit 2 with the message naming the key),
// then calls `run`; an exception escaping `run` is logged and gives exit 1.
//
// The service apps (LearnerApp, WorkerApp, EvaluatorApp) do not read the process-wide
// flag: each owns a StopSource and a Stop() method, and main.cc ties the signals to it
// with StopOnSignal, so tests can run and stop several apps in one process.
#ifndef SOFTARM_SERVICES_COMMON_SERVICE_RUNTIME_H_
#define SOFTARM_SERVICES_COMMON_SERVICE_RUNTIME_H_

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <thread>

#include "proto/metrics.pb.h"
#include "services/common/run_config.h"

namespace softarm::services {

void InstallStopSignals();
bool StopRequested();
void RequestStop();
// Sleeps up to `timeout`; returns early (true) when a stop was requested.
bool WaitForStop(std::chrono::milliseconds timeout);

// A stop request for one app: any thread may Stop(); the app's loop polls
// stop_requested() and sleeps in WaitFor(), which Stop() cuts short. Not for signal
// handlers (it takes a mutex); see StopOnSignal.
class StopSource {
 public:
  void Stop();
  bool stop_requested() const { return stopped_.load(); }
  // Sleeps up to `timeout`; returns true (early) once stopped.
  bool WaitFor(std::chrono::nanoseconds timeout) const;

 private:
  std::atomic<bool> stopped_{false};
  mutable std::mutex mu_;
  mutable std::condition_variable cv_;
};

// While alive, calls `stop` once, from a helper thread, when SIGINT/SIGTERM arrives (or
// arrived before: InstallStopSignals' flag is checked first). The destructor joins the
// helper within about 50 ms.
class StopOnSignal {
 public:
  explicit StopOnSignal(std::function<void()> stop);
  ~StopOnSignal();
  StopOnSignal(const StopOnSignal&) = delete;
  StopOnSignal& operator=(const StopOnSignal&) = delete;

 private:
  std::atomic<bool> done_{false};
  std::thread thread_;
};

std::int64_t NowNs();

// `now` plus a period given in seconds (the metrics.period_s of every service loop).
inline std::chrono::steady_clock::time_point After(std::chrono::steady_clock::time_point now,
                                                   double seconds) {
  return now + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                   std::chrono::duration<double>(seconds));
}

// Accumulates one Metrics snapshot.
class MetricsBuilder {
 public:
  MetricsBuilder(std::string source, std::string role);
  // Every snapshot carries `sender` (proto/identity.proto).
  void SetSender(const proto::ProcessIdentity& sender) { *current_.mutable_sender() = sender; }
  MetricsBuilder& Counter(const std::string& name, const std::string& unit, std::uint64_t value);
  MetricsBuilder& Gauge(const std::string& name, const std::string& unit, double value);
  // The snapshot with time and sequence set; the builder starts the next one empty.
  proto::Metrics Take();

 private:
  proto::Metrics current_;
  std::uint64_t seq_ = 0;
};

// Makes the default spdlog logger one named `process` (e.g. "learner", "worker-1") on
// stderr, at config.log_level, so that every line says which process wrote it.
void SetUpLogging(const RunConfig& config, const std::string& process);

struct ServiceInfo {
  const char* name;         // e.g. "softarm-learner"
  const char* description;  // one paragraph for --help
};
int ServiceMain(int argc, char** argv, const ServiceInfo& info,
                const std::function<int(const RunConfig&)>& run);

}  // namespace softarm::services

#endif  // SOFTARM_SERVICES_COMMON_SERVICE_RUNTIME_H_
