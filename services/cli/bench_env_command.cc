// `softarm bench env`: batched environment steps (model + reward + state) per second on
// one core. Prints key=value lines for scripts.
#include <sched.h>

#include <chrono>
#include <iostream>
#include <vector>

#include "libs/env/reach_env.h"
#include "libs/util/flags.h"
#include "services/cli/commands.h"

namespace softarm::cli {

int RunBenchEnvCommand(std::span<const std::string> args) {
  util::Flags flags;
  flags.Add("envs", "N", "environments stepped together", "1024")
      .Add("seconds", "S", "measurement time", "3")
      .Add("seed", "N", "environment seed", "1")
      .AddBool("no-pin", "do not pin the process to one CPU")
      .AddBool("help", "show this help");
  long long envs = 0, seed = 0;
  double seconds = 0;
  try {
    flags.Parse(args);
    envs = flags.GetInt("envs", 1024);
    seconds = flags.GetDouble("seconds", 3);
    seed = flags.GetInt("seed", 1);
  } catch (const util::FlagError& e) {
    std::cerr << "softarm bench env: " << e.what() << "\n";
    return kExitUsage;
  }
  if (flags.GetBool("help")) {
    std::cout << "usage: softarm bench env [flags]\n\nTimes BatchedReachEnv::Step + "
                 "ResetFinished with random actions on one core.\nPrints env_steps_per_s=...\n\n"
                 "flags:\n"
              << flags.Help();
    return kExitOk;
  }
  if (envs < 1 || envs > (1 << 24) || !(seconds > 0)) {
    std::cerr << "softarm bench env: --envs must be in [1, 16777216] and --seconds > 0\n";
    return kExitUsage;
  }
  if (!flags.GetBool("no-pin")) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(sched_getcpu(), &set);
    sched_setaffinity(0, sizeof(set), &set);
  }
  env::BatchedReachEnv batch(env::EnvSettings(), static_cast<int>(envs), seed);
  // A few pre-drawn action sets, cycled, so the RNG is not what is measured.
  constexpr int kActionSets = 8;
  std::vector<std::vector<float>> actions(kActionSets, std::vector<float>(envs * env::kActionDim));
  env::SplitMix64 rng(seed);
  for (auto& set : actions) {
    for (float& a : set) a = static_cast<float>(rng.Uniform() * 2.0 - 1.0);
  }
  using Clock = std::chrono::steady_clock;
  for (int i = 0; i < 20; ++i) batch.Step(actions[i % kActionSets]);  // warm-up
  long long steps = 0, resets = 0, iterations = 0;
  const auto start = Clock::now();
  const auto deadline = start + std::chrono::duration<double>(seconds);
  auto now = start;
  while (now < deadline) {
    for (int i = 0; i < 16; ++i, ++iterations) {
      batch.Step(actions[iterations % kActionSets]);
      resets += batch.ResetFinished();
    }
    steps += 16 * envs;
    now = Clock::now();
  }
  const double elapsed = std::chrono::duration<double>(now - start).count();
  std::cout << "bench=env\nnum_envs=" << envs << "\nseconds=" << elapsed << "\nenv_steps=" << steps
            << "\nresets=" << resets
            << "\nenv_steps_per_s=" << static_cast<long long>(steps / elapsed)
            << "\nns_per_step=" << elapsed * 1e9 / steps << "\n";
  return kExitOk;
}

}  // namespace softarm::cli
