#include "services/common/service_runtime.h"

#include <poll.h>
#include <signal.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <iostream>
#include <vector>

#include "libs/wire/limits.h"
#include "services/common/command_line.h"
#include "services/common/json_log_formatter.h"

namespace softarm::services {
namespace {

std::atomic<bool> g_stop{false};
int g_pipe[2] = {-1, -1};

void OnSignal(int) {
  g_stop.store(true);
  if (g_pipe[1] >= 0) {
    const char c = 1;
    [[maybe_unused]] ssize_t n = ::write(g_pipe[1], &c, 1);
  }
}

}  // namespace

void InstallStopSignals() {
  if (g_pipe[0] < 0 && ::pipe(g_pipe) != 0) g_pipe[0] = g_pipe[1] = -1;
  struct sigaction sa {};
  sa.sa_handler = OnSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  signal(SIGPIPE, SIG_IGN);
}

bool StopRequested() { return g_stop.load(); }

void RequestStop() { OnSignal(0); }

bool WaitForStop(std::chrono::milliseconds timeout) {
  if (g_stop.load()) return true;
  if (g_pipe[0] < 0) {
    ::usleep(static_cast<useconds_t>(timeout.count() * 1000));
    return g_stop.load();
  }
  pollfd p{g_pipe[0], POLLIN, 0};
  ::poll(&p, 1, static_cast<int>(timeout.count()));
  return g_stop.load();
}

void StopSource::Stop() {
  {
    std::lock_guard lock(mu_);
    stopped_.store(true);
  }
  cv_.notify_all();
}

bool StopSource::WaitFor(std::chrono::nanoseconds timeout) const {
  std::unique_lock lock(mu_);
  return cv_.wait_for(lock, timeout, [this] { return stopped_.load(); });
}

StopOnSignal::StopOnSignal(std::function<void()> stop)
    : thread_([this, stop = std::move(stop)] {
        // Short waits so that the destructor need not wait for a signal.
        while (!done_.load()) {
          if (WaitForStop(std::chrono::milliseconds(50))) {
            stop();
            return;
          }
        }
      }) {}

StopOnSignal::~StopOnSignal() {
  done_.store(true);
  thread_.join();
}

std::int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

MetricsBuilder::MetricsBuilder(std::string source, std::string role) {
  current_.set_source(std::move(source));
  current_.set_role(std::move(role));
}

MetricsBuilder& MetricsBuilder::Counter(const std::string& name, const std::string& unit,
                                        std::uint64_t value) {
  proto::Counter* c = current_.add_counters();
  c->set_name(name);
  c->set_unit(unit);
  c->set_value(value);
  return *this;
}

MetricsBuilder& MetricsBuilder::Gauge(const std::string& name, const std::string& unit,
                                      double value) {
  proto::Gauge* g = current_.add_gauges();
  g->set_name(name);
  g->set_unit(unit);
  // Metrics validation rejects non-finite gauges; report them as 0 rather than lose all.
  g->set_value(std::isfinite(value) ? value : 0.0);
  return *this;
}

proto::Metrics MetricsBuilder::Take() {
  proto::Metrics out = current_;
  out.set_schema_version(wire::kSchemaVersion);
  out.set_time_ns(NowNs());
  out.set_seq(++seq_);
  current_.clear_counters();
  current_.clear_gauges();
  return out;
}

void SetUpLogging(const RunConfig& config, const std::string& process) {
  auto logger = std::make_shared<spdlog::logger>(
      process, std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
  spdlog::set_default_logger(logger);
  if (config.log_format == "json") {
    spdlog::set_formatter(std::make_unique<JsonLogFormatter>());
  } else {
    spdlog::set_pattern("[%Y-%m-%d %H:%M:%S.%e] [%n] [%l] %v");
  }
  spdlog::set_level(spdlog::level::from_str(config.log_level));
  // Warnings and errors reach the log file at once, even if the process is killed.
  spdlog::flush_on(spdlog::level::warn);
}

int ServiceMain(int argc, char** argv, const ServiceInfo& info,
                const std::function<int(const RunConfig&)>& run) {
  CLI::App app(std::string(info.description) +
                   "\n\nExit codes: 0 stopped cleanly, 1 failed, 2 bad flags or configuration.",
               info.name);
  ApplyConvention(app, info.name);
  ConfigOptions options(app);
  if (std::optional<int> code = Parse(app, argc, argv)) return *code;
  util::Result<RunConfig> loaded = options.Load();
  if (!loaded.ok()) {
    return ExitWith(std::cerr, info.name,
                    std::move(loaded).error().WithContext("configuration error"));
  }
  const RunConfig config = std::move(loaded).value();
  InstallStopSignals();
  // "softarm-learner" logs as "learner", a worker as its id.
  constexpr std::string_view kPrefix = "softarm-";
  std::string process = info.name;
  if (process.starts_with(kPrefix)) process.erase(0, kPrefix.size());
  if (process == "worker") process = config.worker.id;
  SetUpLogging(config, process);
  spdlog::debug("{} starting: run {} in {}, {} via {}", VersionLine(info.name), config.run_id,
                config.RunDir(), config.preset, transport::BackendName(config.transport.backend));
  try {
    return run(config);
  } catch (const ConfigError& e) {
    // E.g. security.* files missing, found when the participant is about to be made.
    spdlog::critical("{}: configuration error: {}", info.name, e.what());
    return kExitUsage;
  } catch (const std::exception& e) {
    spdlog::critical("{}: {}", info.name, e.what());
    return kExitFailure;
  }
}

}  // namespace softarm::services
