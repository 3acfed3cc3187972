// Runs `softarm bench update`'s code (services/cli/bench_update_command.cc) as its own
// binary, so the benchmark can be run before and apart from the full CLI:
//   build-rl/tests/rl/rl_bench_update_cli_bench --preset paper --seconds 10
#include <span>
#include <string>
#include <vector>

namespace softarm::cli {
int RunBenchUpdateCommand(std::span<const std::string> args);
}

int main(int argc, char** argv) {
  const std::vector<std::string> args(argv + 1, argv + argc);
  return softarm::cli::RunBenchUpdateCommand(args);
}
