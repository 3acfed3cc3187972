// The `softarm` command-line front end: one CLI11 tree of every subcommand
// (commands.h), `softarm bench <what>` included.
//
// Contract: Run() never throws; it returns the selected subcommand's exit code, 0 for
// --help/--version, or 2 for a usage error (unknown command or flag, stray argument),
// printing the message to stderr. An exception escaping a command gives exit 1.
#ifndef SOFTARM_SERVICES_CLI_CLI_APP_H_
#define SOFTARM_SERVICES_CLI_CLI_APP_H_

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "services/cli/commands.h"

namespace softarm::cli {

class CliApp {
 public:
  CliApp();
  int Run(int argc, char** argv);
  // Every command as typed after `softarm` ("train", "bench", "bench env"), walked from the
  // command tree in --help order, so that tests cover each command without a list of them.
  std::vector<std::string> CommandPaths() const;

 private:
  CLI::App app_;
  CommandTable table_;
};

}  // namespace softarm::cli

#endif  // SOFTARM_SERVICES_CLI_CLI_APP_H_
