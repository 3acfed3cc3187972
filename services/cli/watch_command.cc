// `softarm watch`: a live table of a run's processes (metrics topic) and its evaluation
// reports; `--once` prints one snapshot, `--json` prints JSON for scripts.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <thread>

#include "services/cli/commands.h"
#include "services/cli/prometheus_exporter.h"
#include "services/common/metric_names.h"
#include "services/common/run_config.h"
#include "services/common/service_runtime.h"
#include "services/train/progress_line.h"
#include "services/train/run_monitor.h"
#include "services/train/watch_table.h"

namespace softarm::cli {
namespace {

namespace m = services::metric;
using report::ToJson;  // the metrics log's one-line JSON (services/train/run_monitor.h)

// Senders heard within this window count for conflicts.
constexpr std::chrono::seconds kConflictWindow(5);

// The table fitted to `columns`, then the conflicts (never shortened: they are errors).
void PrintTable(const RunView& v, std::ostream& out, int columns) {
  out << train::FormatWatchTable(v, columns, std::chrono::steady_clock::now());
  for (const std::string& c : v.Conflicts(kConflictWindow)) out << "\nERROR: " << c << "\n";
}

// JSON string literal of `text` (quotes, backslashes and control characters escaped).
std::string JsonString(const std::string& text) {
  std::string out = "\"";
  for (char c : text) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof(buf), "\\u%04x", c);
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

struct WatchOptions {
  double seconds = 3;
  bool once = false;
  bool json = false;
  std::string prometheus;
  std::unique_ptr<services::ConfigOptions> config;
};

// --prometheus: serves /metrics until SIGINT/SIGTERM, printing nothing else.
int ServePrometheus(const WatchOptions& options, const services::RunConfig& config,
                    const RunMonitor& monitor) {
  std::unique_ptr<PrometheusEndpoint> endpoint;
  try {
    endpoint = std::make_unique<PrometheusEndpoint>(options.prometheus, monitor, config.run_id);
  } catch (const std::exception& e) {
    std::cerr << "softarm watch: cannot serve Prometheus metrics on " << options.prometheus << ": "
              << e.what() << "\n";
    return kExitFailure;
  }
  const std::vector<int> ports = endpoint->Ports();
  std::cerr << "softarm watch: serving run " << config.run_id << " at http://"
            << options.prometheus.substr(0, options.prometheus.rfind(':')) << ":"
            << (ports.empty() ? 0 : ports.front()) << "/metrics (Ctrl-C to stop)" << std::endl;
  while (!services::StopRequested()) {
    services::WaitForStop(std::chrono::milliseconds(1000));
  }
  return kExitOk;
}

int RunWatch(const WatchOptions& options) {
  const std::optional<services::RunConfig> loaded = options.config->LoadOrReport("softarm watch");
  if (!loaded) return kExitUsage;
  const services::RunConfig& config = *loaded;
  const bool once = options.once;
  const bool json = options.json;
  const double seconds = options.seconds;
  services::InstallStopSignals();
  auto participant = transport::CreateParticipant(config.Transport("operator"));
  RunMonitor monitor(*participant, "");
  if (!options.prometheus.empty()) return ServePrometheus(options, config, monitor);
  if (once) {
    services::WaitForStop(std::chrono::milliseconds(static_cast<int>(seconds * 1000)));
    const RunView v = monitor.View();
    if (json) {
      std::cout << "{\"run_id\":\"" << config.run_id
                << "\",\"env_steps\":" << static_cast<long long>(v.env_steps())
                << ",\"processes\":[";
      bool first = true;
      for (const auto& [source, p] : v.processes) {
        std::cout << (first ? "" : ",") << ToJson(p.metrics);
        first = false;
      }
      std::cout << "],\"best\":" << (v.best ? ToJson(*v.best) : "null")
                << ",\"baseline\":" << (v.baseline ? ToJson(*v.baseline) : "null")
                << ",\"conflicts\":[";
      first = true;
      for (const std::string& c : v.Conflicts(kConflictWindow)) {
        std::cout << (first ? "" : ",") << JsonString(c);
        first = false;
      }
      std::cout << "]}\n";
    } else {
      // A pipe or a file gets the rows at their longest (as the progress line's log does).
      PrintTable(v, std::cout,
                 ::isatty(STDOUT_FILENO) ? train::TerminalColumns(STDOUT_FILENO).Columns() - 1 : 1000);
    }
    // A run with two learners or evaluators is in error, whatever else it shows.
    if (!v.Conflicts(kConflictWindow).empty()) return kExitFailure;
    return v.processes.empty() ? kExitFailure : kExitOk;
  }
  const bool tty = ::isatty(STDOUT_FILENO);
  std::optional<train::TerminalColumns> columns;
  if (tty) columns.emplace(STDOUT_FILENO);
  size_t printed_reports = 0;
  std::map<std::string, std::uint64_t> printed_seq;
  std::set<std::string> printed_conflicts;
  while (!services::StopRequested()) {
    const RunView v = monitor.View();
    if (json) {
      for (const auto& [source, p] : v.processes) {
        if (printed_seq[source] != p.metrics.seq()) {
          std::cout << ToJson(p.metrics) << "\n";
          printed_seq[source] = p.metrics.seq();
        }
      }
      for (; printed_reports < v.reports.size(); ++printed_reports) {
        std::cout << ToJson(v.reports[printed_reports]) << "\n";
      }
      for (const std::string& c : v.Conflicts(kConflictWindow)) {
        if (printed_conflicts.insert(c).second)
          std::cout << "{\"error\":" << JsonString(c) << "}\n";
      }
      std::cout << std::flush;
    } else {
      if (tty) std::cout << "\033[H\033[2J";
      std::cout << "softarm watch: run " << config.run_id << "\n\n";
      // One column spare: a row that fills the last column wraps on some terminals.
      PrintTable(v, std::cout, columns ? columns->Columns() - 1 : 1000);
      std::cout << std::flush;
    }
    services::WaitForStop(std::chrono::milliseconds(1000));
  }
  return kExitOk;
}

}  // namespace

void AddWatchCommand(CLI::App& root, CommandTable& table) {
  auto options = std::make_shared<WatchOptions>();
  CLI::App* app = AddSubcommand(
      root, "watch", "live table of a run's processes and evaluation reports",
      "Subscribes to a run's metrics and evaluation reports and shows a table per process,\n"
      "refreshed every second (Ctrl-C to quit). --once: collect for SECONDS and print one\n"
      "snapshot; --json: print JSON (one object per message live, or one snapshot with\n"
      "--once). Two learners or two evaluators heard on one run are shown as an ERROR\n"
      "(\"conflicts\" in JSON; --once then exits 1). --prometheus HOST:PORT: serve the run's\n"
      "metrics for Prometheus at http://HOST:PORT/metrics (labels run, role, process, and\n"
      "worker, reason or kind where a series has one) until SIGINT/SIGTERM. Use the same\n"
      "transport settings as the run (softarm train uses loopback).");
  app->add_option("seconds", options->seconds, "with --once: how long to collect")
      ->capture_default_str()
      ->check(CLI::Range(1e-3, 1e6));
  app->add_flag("--once", options->once, "print one snapshot and exit");
  app->add_flag("--json", options->json, "print JSON for scripts");
  app->add_option("--prometheus", options->prometheus,
                  "serve the run's metrics at http://HOST:PORT/metrics in the Prometheus text "
                  "format instead of printing (e.g. 127.0.0.1:9464; port 0 picks a free one)")
      ->type_name("HOST:PORT")
      ->check([](const std::string& v) -> std::string {
        const size_t colon = v.rfind(':');
        if (colon == std::string::npos || colon == 0 || colon + 1 == v.size()) {
          return "must be HOST:PORT, e.g. 127.0.0.1:9464";
        }
        for (size_t i = colon + 1; i < v.size(); ++i) {
          if (v[i] < '0' || v[i] > '9') return "port must be a number 0..65535";
        }
        if (v.size() - colon - 1 > 5 || std::stoi(v.substr(colon + 1)) > 65535) {
          return "port must be a number 0..65535";
        }
        return "";
      })
      ->excludes("--once")
      ->excludes("--json");
  options->config = std::make_unique<services::ConfigOptions>(*app);
  table.Bind(app, [options] { return RunWatch(*options); });
}

}  // namespace softarm::cli
