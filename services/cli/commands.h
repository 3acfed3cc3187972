// The subcommands of the `softarm` CLI. Each takes the arguments after its own name and
// returns the process exit code: 0 success, 1 the command ran but failed (for example an
// unreachable target), 2 usage or configuration error. Each prints its own --help.
#ifndef SOFTARM_SERVICES_CLI_COMMANDS_H_
#define SOFTARM_SERVICES_CLI_COMMANDS_H_

#include <span>
#include <string>

namespace softarm::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitUsage = 2;

int RunFkCommand(std::span<const std::string> args);
int RunIkCommand(std::span<const std::string> args);
int RunBenchEnvCommand(std::span<const std::string> args);
int RunTrainLocalCommand(std::span<const std::string> args);
int RunTrainCommand(std::span<const std::string> args);
int RunWatchCommand(std::span<const std::string> args);
int RunPullCommand(std::span<const std::string> args);
int RunBenchUpdateCommand(std::span<const std::string> args);
int RunBenchTransportCommand(std::span<const std::string> args);
int RunPlayCommand(std::span<const std::string> args);
int RunPlotEvalCommand(std::span<const std::string> args);
int RunReportCommand(std::span<const std::string> args);

}  // namespace softarm::cli

#endif  // SOFTARM_SERVICES_CLI_COMMANDS_H_
