// The `softarm` command-line front end: dispatches `softarm <command> [args]` (and
// `softarm bench <what>`) to the subcommands in commands.h.
//
// Contract: Run() never throws; it returns the subcommand's exit code, or 2 for an
// unknown command, printing the usage to stderr.
#ifndef SOFTARM_SERVICES_CLI_CLI_APP_H_
#define SOFTARM_SERVICES_CLI_CLI_APP_H_

#include <span>
#include <string>
#include <vector>

namespace softarm::cli {

using CommandFn = int (*)(std::span<const std::string> args);

struct Command {
  const char* name;
  const char* summary;
  CommandFn run;
};

class CliApp {
 public:
  CliApp();
  int Run(int argc, char** argv);

 private:
  int Dispatch(const std::vector<Command>& table, const std::string& prefix,
               std::span<const std::string> args);

  std::vector<Command> commands_;
  std::vector<Command> bench_commands_;
};

}  // namespace softarm::cli

#endif  // SOFTARM_SERVICES_CLI_CLI_APP_H_
