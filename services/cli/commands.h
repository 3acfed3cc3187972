// The subcommands of the `softarm` CLI, on the one command-line convention of
// services/common/command_line.h. Each Add*Command() registers a subcommand (its flags,
// help and the action that runs after a successful parse) under `parent`; the action
// returns the process exit code: 0 success, 1 the command ran but failed (for example an
// unreachable target), 2 usage or configuration error (nothing was done).
#ifndef SOFTARM_SERVICES_CLI_COMMANDS_H_
#define SOFTARM_SERVICES_CLI_COMMANDS_H_

#include <CLI/CLI.hpp>
#include <functional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "services/common/command_line.h"

namespace softarm::cli {

using services::kExitFailure;
using services::kExitOk;
using services::kExitStopped;
using services::kExitUsage;

// What runs when a subcommand was selected.
using Action = std::function<int()>;

// The actions of the registered subcommands, looked up by the parsed leaf.
class CommandTable {
 public:
  void Bind(const CLI::App* command, Action action) {
    actions_.emplace_back(command, std::move(action));
  }
  const Action* Find(const CLI::App* command) const {
    for (const auto& [c, a] : actions_) {
      if (c == command) return &a;
    }
    return nullptr;
  }
  // The command line as given (without the program name), for commands that quote it.
  void set_args(std::vector<std::string> args) { args_ = std::move(args); }
  // The arguments after `command`'s name.
  std::vector<std::string> ArgsOf(const CLI::App* command) const {
    for (size_t i = 0; i < args_.size(); ++i) {
      if (args_[i] == command->get_name()) {
        return std::vector<std::string>(args_.begin() + static_cast<long>(i) + 1, args_.end());
      }
    }
    return {};
  }

 private:
  std::vector<std::pair<const CLI::App*, Action>> actions_;
  std::vector<std::string> args_;
};

// A subcommand with the convention applied (help flag, no stray arguments).
CLI::App* AddSubcommand(CLI::App& parent, const std::string& name, const std::string& summary,
                        const std::string& description = "");

void AddArmCommands(CLI::App& root, CommandTable& table);  // fk, ik
void AddConfigCommand(CLI::App& root, CommandTable& table);
void AddTrainCommand(CLI::App& root, CommandTable& table);
void AddTrainLocalCommand(CLI::App& root, CommandTable& table);
void AddWatchCommand(CLI::App& root, CommandTable& table);
void AddPullCommand(CLI::App& root, CommandTable& table);
void AddPlayCommand(CLI::App& root, CommandTable& table);
void AddDriveCommand(CLI::App& root, CommandTable& table);  // drive (a policy on the rig)
void AddRigCommands(CLI::App& root, CommandTable& table);   // rig jog|estop|release|status
void AddPlotEvalCommand(CLI::App& root, CommandTable& table);
void AddReportCommand(CLI::App& root, CommandTable& table);
void AddCalibrateCommand(CLI::App& root, CommandTable& table);  // calibrate (libs/calib)
void AddExportCommand(CLI::App& root, CommandTable& table);     // export (libs/export)
void AddSecurityCommands(CLI::App& root, CommandTable& table);  // security init
void AddBenchEnvCommand(CLI::App& bench, CommandTable& table);
void AddBenchUpdateCommand(CLI::App& bench, CommandTable& table);
void AddBenchPeakCommand(CLI::App& bench, CommandTable& table);
void AddBenchTransportCommand(CLI::App& bench, CommandTable& table);

}  // namespace softarm::cli

#endif  // SOFTARM_SERVICES_CLI_COMMANDS_H_
