#include "services/common/service_runtime.h"

#include <poll.h>
#include <signal.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <iostream>
#include <vector>

#include "libs/wire/limits.h"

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

transport::TransportSettings TransportFor(const RunConfig& config) {
  transport::TransportSettings t = config.transport;
  t.run_id = config.run_id;
  return t;
}

int ServiceMain(int argc, char** argv, const ServiceInfo& info,
                const std::function<int(const RunConfig&)>& run) {
  std::vector<std::string> args(argv + 1, argv + argc);
  RunConfig config;
  try {
    CommandLine cl = ParseCommandLine(args);
    if (cl.help) {
      std::cout << "usage: " << info.name << " [--config FILE] [--KEY VALUE ...]\n\n"
                << info.description << "\n\nExit codes: 0 stopped cleanly, 1 failed, 2 bad "
                << "configuration.\n\n"
                << ConfigHelp();
      return 0;
    }
    if (!cl.positionals.empty())
      throw ConfigError("unexpected argument '" + cl.positionals[0] + "'");
    config = LoadRunConfig(cl.config_file, cl.overrides);
  } catch (const ConfigError& e) {
    std::cerr << info.name << ": configuration error: " << e.what() << "\n";
    return 2;
  }
  InstallStopSignals();
  spdlog::set_pattern("[%Y-%m-%d %H:%M:%S.%e] [%n] [%l] %v");
  try {
    return run(config);
  } catch (const std::exception& e) {
    spdlog::critical("{}: {}", info.name, e.what());
    return 1;
  }
}

}  // namespace softarm::services
