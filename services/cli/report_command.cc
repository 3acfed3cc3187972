// `softarm report`: compares finished training runs (their best policies and metrics logs)
// with each other and with the IK baseline, and writes what docs/reproduction.md quotes
// (libs/report/comparison.h does the study). The same numbers go to stdout as key=value
// lines.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "libs/agent/policy_file.h"
#include "libs/agent/trainer.h"
#include "libs/report/comparison.h"
#include "libs/report/metrics_log.h"
#include "libs/report/training_history.h"
#include "libs/util/flags.h"
#include "services/cli/command_text.h"
#include "services/cli/commands.h"

namespace softarm::cli {
namespace {

namespace fs = std::filesystem;

// What the report takes from a run's config.txt; "?" for a key it does not set (or a
// missing file), "" for a key set to nothing.
struct RunConfigValues {
  std::string preset = "?";
  std::string hold = "?";  // env.hold
};

// The one reader of config.txt here (the first "KEY VALUE" or "KEY = VALUE" line of each
// key counts; a " #" starts a comment).
RunConfigValues ReadRunConfigValues(const fs::path& config) {
  RunConfigValues values;
  bool have_preset = false, have_hold = false;
  auto match = [](const std::string& line, const std::string& key, std::string* value) {
    if (line.rfind(key + " ", 0) != 0 && line.rfind(key + "=", 0) != 0) return false;
    std::string v = line.substr(key.size());
    const size_t start = v.find_first_not_of(" =");
    if (start == std::string::npos) {
      *value = "";
      return true;
    }
    v = v.substr(start);
    const size_t hash = v.find(" #");
    if (hash != std::string::npos) v = v.substr(0, hash);
    while (!v.empty() && v.back() == ' ') v.pop_back();
    *value = v;
    return true;
  };
  std::ifstream in(config);
  std::string line;
  while (std::getline(in, line) && !(have_preset && have_hold)) {
    if (!have_preset) have_preset = match(line, "preset", &values.preset);
    if (!have_hold) have_hold = match(line, "env.hold", &values.hold);
  }
  return values;
}

// Reads DIR/best_policy.pb (required), DIR/metrics.jsonl and DIR/config.txt (optional).
std::optional<report::ComparedRun> ReadRun(const std::string& name, const fs::path& dir,
                                           std::string* error) {
  auto policy = agent::LoadPolicyFile((dir / "best_policy.pb").string(), error);
  if (!policy) return std::nullopt;
  report::ComparedRun run;
  run.name = name;
  const RunConfigValues config = ReadRunConfigValues(dir / "config.txt");
  run.preset = config.preset;
  run.hold = config.hold;
  run.policy_version = policy->file.policy_version();
  run.env = policy->env;
  run.policy = agent::PolicyController(policy->actor);
  const report::MetricsLog log = report::ReadMetricsLog(dir / "metrics.jsonl");
  if (log.malformed_lines > 0) {
    std::cerr << "softarm report: --run " << name << ": skipped " << log.malformed_lines
              << " malformed lines of " << (dir / "metrics.jsonl").string() << " ("
              << log.first_error << ")\n";
  }
  run.history = report::HistoryFromLog(log);
  return run;
}

std::vector<double> ParseList(const std::string& text) {
  std::vector<double> out;
  size_t start = 0;
  while (start <= text.size()) {
    const size_t comma = std::min(text.find(',', start), text.size());
    const std::optional<double> v = util::ParseDouble(text.substr(start, comma - start));
    if (!v || *v <= 0)
      throw util::FlagError("--speeds: expected positive numbers, got '" + text + "'");
    out.push_back(*v);
    start = comma + 1;
  }
  return out;
}

constexpr const char* kDefaultSpeeds = "0.25,0.5,1,2,3,4,5";

constexpr const char* kHelp =
    "usage: softarm report --run NAME=DIR [--run NAME=DIR ...] --out-dir DIR [--speeds LIST]\n"
    "                      [--no-robustness]\n\n"
    "Compares finished runs of `softarm train` (each DIR holds best_policy.pb, metrics.jsonl\n"
    "and config.txt) with each other and with the IK baseline, and writes into --out-dir:\n"
    "  results.md            the runs, the held-out table, the paper's targets and lines,\n"
    "                        the speed sweep and (for the first run) the robustness table\n"
    "  position_<task>.svg   Fig. 2 style: tip x, y, z vs target for the first run, and the\n"
    "                        error over time of every run and the IK baseline\n"
    "  tracking_<line>.svg   Fig. 3 style, the same for the paper's two lines\n"
    "  training_curves.svg   evaluation errors vs wall time and vs transitions, every run\n"
    "  speed_sweep.svg       tracking error vs target speed, and the chamber rate needed\n"
    "The figures quoted in results.md are also printed as key=value lines.\n\n"
    "Exit codes: 0 ok, 1 a run cannot be read or the output cannot be written, 2 usage.\n\n"
    "flags:\n";

}  // namespace

int RunReportCommand(std::span<const std::string> args) {
  util::Flags flags;
  flags.Add("run", "NAME=DIR", "a run to compare (repeat; the first is the main one)")
      .Add("out-dir", "DIR", "folder for results.md and the figures")
      .Add("speeds", "LIST", "target speeds of the sweep, mm per step", kDefaultSpeeds)
      .AddBool("no-robustness", "skip the robustness table")
      .AddBool("help", "show this help");
  std::vector<std::pair<std::string, fs::path>> run_args;
  std::vector<double> speeds;
  try {
    flags.Parse(args);
    if (flags.GetBool("help")) {
      std::cout << kHelp << flags.Help();
      return kExitOk;
    }
    if (!flags.positionals().empty()) {
      throw util::FlagError("unexpected argument '" + flags.positionals()[0] + "'");
    }
    for (const auto& [key, value] : flags.given()) {
      if (key != "run") continue;
      const size_t eq = value.find('=');
      if (eq == 0 || eq == std::string::npos || eq + 1 == value.size()) {
        throw util::FlagError("--run: expected NAME=DIR, got '" + value + "'");
      }
      run_args.emplace_back(value.substr(0, eq), fs::path(value.substr(eq + 1)));
    }
    if (run_args.empty()) throw util::FlagError("--run NAME=DIR is required");
    if (!flags.Get("out-dir")) throw util::FlagError("--out-dir DIR is required");
    speeds = ParseList(flags.GetOr("speeds", kDefaultSpeeds));
  } catch (const util::FlagError& e) {
    std::cerr << "softarm report: " << e.what() << " (see --help)\n";
    return kExitUsage;
  }
  const fs::path out(*flags.Get("out-dir"));
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec || !fs::is_directory(out)) {
    std::cerr << "softarm report: --out-dir: cannot create folder " << out.string() << "\n";
    return kExitFailure;
  }
  std::vector<report::ComparedRun> runs;
  for (const auto& [name, dir] : run_args) {
    std::string error;
    std::optional<report::ComparedRun> run = ReadRun(name, dir, &error);
    if (!run) {
      std::cerr << "softarm report: --run " << name << ": " << error << "\n";
      return kExitFailure;
    }
    runs.push_back(std::move(*run));
  }
  report::ComparisonSettings settings;
  settings.command = CommandLine("report", args);
  settings.speeds = speeds;
  settings.robustness = !flags.GetBool("no-robustness");
  settings.progress = [](const std::string& line) {
    std::cerr << "softarm report: " << line << "\n";
  };
  report::ComparisonOutput output;
  std::string error;
  if (!report::WriteComparison(runs, settings, out, &output, &error)) {
    std::cerr << "softarm report: " << error << "\n";
    return kExitFailure;
  }
  std::cout << output.key_values << "wrote " << output.figures.size()
            << " figures and results.md to " << out.string() << "\n";
  return kExitOk;
}

}  // namespace softarm::cli
