#include "services/cli/cli_app.h"

#include <exception>
#include <iostream>

#include "services/cli/commands.h"

namespace softarm::cli {

CliApp::CliApp() {
  commands_ = {
      {"train", "run a training on this host: learner, workers, evaluator (the main job)",
       RunTrainCommand},
      {"watch", "live table of a run's processes and evaluation reports", RunWatchCommand},
      {"pull", "fetch the best policy of a run from its evaluator", RunPullCommand},
      {"fk", "forward kinematics: six chamber lengths -> tip position", RunFkCommand},
      {"ik", "inverse kinematics: tip position -> six chamber lengths", RunIkCommand},
      {"train-local", "train in one process without DDS (the reference trainer)",
       RunTrainLocalCommand},
      {"play", "run a policy on the arm model: chamber-length schedule as CSV", RunPlayCommand},
      {"plot-eval", "evaluate a policy file: paper figures (SVG) and summary tables",
       RunPlotEvalCommand},
      {"report", "compare finished runs: the reproduction tables and figures (docs/)",
       RunReportCommand},
  };
  bench_commands_ = {
      {"env", "batched environment steps per second on one core", RunBenchEnvCommand},
      {"update", "DDPG updates per second (batch 256) on one core", RunBenchUpdateCommand},
      {"transport", "transitions/s and 2 MB weight latency over loopback DDS",
       RunBenchTransportCommand},
  };
}

int CliApp::Dispatch(const std::vector<Command>& table, const std::string& prefix,
                     std::span<const std::string> args) {
  auto usage = [&](std::ostream& out) {
    out << "usage: " << prefix << " <command> [args]   (" << prefix
        << " <command> --help for details)\n\ncommands:\n";
    for (const Command& c : table) {
      out << "  " << c.name
          << std::string(12 - std::min<size_t>(11, std::string(c.name).size()), ' ') << c.summary
          << "\n";
    }
  };
  if (args.empty()) {
    usage(std::cerr);
    return kExitUsage;
  }
  if (args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
    usage(std::cout);
    return kExitOk;
  }
  for (const Command& c : table) {
    if (args[0] == c.name) {
      try {
        return c.run(args.subspan(1));
      } catch (const std::exception& e) {
        std::cerr << prefix << " " << c.name << ": error: " << e.what() << "\n";
        return kExitFailure;
      }
    }
  }
  std::cerr << prefix << ": unknown command '" << args[0] << "'\n";
  usage(std::cerr);
  return kExitUsage;
}

int CliApp::Run(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (!args.empty() && args[0] == "bench") {
    return Dispatch(bench_commands_, "softarm bench", std::span(args).subspan(1));
  }
  if (!args.empty() && args[0] == "--version") {
    std::cout << "softarm 0.1.0\n";
    return kExitOk;
  }
  std::vector<Command> table = commands_;
  table.push_back({"bench", "benchmarks: softarm bench --help", nullptr});
  for (Command& c : table) {
    if (c.run == nullptr) c.run = [](std::span<const std::string>) { return kExitUsage; };
  }
  return Dispatch(table, "softarm", args);
}

}  // namespace softarm::cli
