// `softarm bench env`: batched environment steps (model + reward + state) per second on
// one core. Prints key=value lines for scripts.
#include <sched.h>

#include <chrono>
#include <iostream>
#include <memory>
#include <optional>
#include <vector>

#include "libs/env/reach_env.h"
#include "services/cli/arm_options.h"
#include "services/cli/commands.h"

namespace softarm::cli {

namespace {

struct BenchEnvOptions {
  long long envs = 1024;
  double seconds = 3;
  std::uint64_t seed = 1;
  bool no_pin = false;
  std::unique_ptr<ArmOptions> arm;
};

int RunBenchEnv(const BenchEnvOptions& options) {
  const long long envs = options.envs;
  const double seconds = options.seconds;
  const std::uint64_t seed = options.seed;
  // A calibrated arm (offsets, base pose) is stepped as the workers would step it.
  env::EnvSettings env_settings;
  if (options.arm->Given()) {
    const std::optional<services::RunConfig> config = options.arm->Load("bench env");
    if (!config) return kExitUsage;
    env_settings = config->trainer.env;
  }
  if (!options.no_pin) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(sched_getcpu(), &set);
    sched_setaffinity(0, sizeof(set), &set);
  }
  env::BatchedReachEnv batch(env_settings, static_cast<int>(envs), seed);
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

}  // namespace

void AddBenchEnvCommand(CLI::App& bench, CommandTable& table) {
  auto options = std::make_shared<BenchEnvOptions>();
  CLI::App* app = AddSubcommand(bench, "env", "batched environment steps per second on one core",
                                "Times BatchedReachEnv::Step + ResetFinished with random actions "
                                "on one core, on the default arm or the one --config FILE or\n"
                                "--arm.* flags give.\nPrints env_steps_per_s=...");
  app->add_option("--rollout.num_envs", options->envs, "environments stepped together")
      ->capture_default_str()
      ->check(CLI::Range(1LL, 1LL << 24));
  app->add_option("--seconds", options->seconds, "measurement time")
      ->capture_default_str()
      ->check(CLI::Range(1e-3, 3600.0));
  app->add_option("--rollout.seed", options->seed, "environment seed")->capture_default_str();
  app->add_flag("--no-pin", options->no_pin, "do not pin the process to one CPU");
  options->arm = std::make_unique<ArmOptions>(*app);
  table.Bind(app, [options] { return RunBenchEnv(*options); });
}

}  // namespace softarm::cli
