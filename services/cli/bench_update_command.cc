// `softarm bench update`: DDPG updates per second on one thread against the machine's
// single-thread sgemm roofline (libs/rl/update_benchmark.h). Prints key=value lines.
#include <iostream>

#include "libs/rl/update_benchmark.h"
#include "libs/util/flags.h"
#include "services/cli/commands.h"

namespace softarm::cli {

int RunBenchUpdateCommand(std::span<const std::string> args) {
  util::Flags flags;
  flags.Add("preset", "NAME", "learner preset: paper or default", "paper")
      .Add("seconds", "S", "measurement time", "10")
      .Add("batch", "N", "minibatch size", "256")
      .AddBool("help", "show this help");
  rl::UpdateBenchmarkOptions options;
  try {
    flags.Parse(args);
    options.preset = flags.GetOr("preset", "paper");
    options.seconds = flags.GetDouble("seconds", 10);
    options.batch = static_cast<int>(flags.GetInt("batch", 256));
  } catch (const util::FlagError& e) {
    std::cerr << "softarm bench update: " << e.what() << "\n";
    return kExitUsage;
  }
  if (flags.GetBool("help")) {
    std::cout << "usage: softarm bench update [flags]\n\nTimes DDPG updates (sample + "
                 "critic step + actor step + soft target update) on one thread, then "
                 "single-thread sgemm at the update's shapes.\nPrints updates_per_s=, "
                 "gflops=, sgemm_gflops=, roofline_fraction=, blas=, openblas_core=\n\n"
                 "flags:\n"
              << flags.Help();
    return kExitOk;
  }
  if (!(options.seconds > 0) || options.batch < 1 || options.batch > 65536) {
    std::cerr << "softarm bench update: --seconds must be > 0 and --batch in [1, 65536]\n";
    return kExitUsage;
  }
  return rl::RunUpdateBenchmark(options, std::cout);
}

}  // namespace softarm::cli
