// The C++ side of tests/python: what the environment and a policy do in C++, written as
// raw arrays for the pytest suite to compare with softarm's Python API.
//
//   python_env_trace trace DIR NUM_ENVS STEPS SEED [--key value ...]
//     BatchedReachEnv(settings of the configuration, NUM_ENVS, SEED), stepped STEPS times
//     with seeded random actions, each step Step() then ResetFinished() (a rollout
//     worker's loop). Writes DIR/{actions,obs0,obs,final_obs,rewards}.f32 and
//     DIR/{terminated,truncated}.u8, row-major, and DIR/dims.txt "NUM_ENVS OBS_DIM STEPS".
//   python_env_trace policy FILE SEED [--key value ...]
//     Writes a policy file with a randomly initialised actor (RunConfig::InitialActor) for
//     the configuration's environment, then FILE.obs.f32 (64 observations of the env) and
//     FILE.act.f32 (what policy::PolicyController gives for them).
//
// Exit 0, or 2 with the loader's message on a bad key.
#include <cstdint>
#include <fstream>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include "libs/env/reach_env.h"
#include "libs/nn/network_codec.h"
#include "libs/policy/policy_controller.h"
#include "libs/policy/policy_file.h"
#include "services/common/run_config.h"

namespace {

using softarm::env::BatchedReachEnv;

template <typename T>
void Append(std::ofstream& out, std::span<const T> values) {
  out.write(reinterpret_cast<const char*>(values.data()),
            static_cast<std::streamsize>(values.size() * sizeof(T)));
}

int Trace(const std::string& dir, int n, int steps, std::uint64_t seed,
          const softarm::services::RunConfig& config) {
  BatchedReachEnv env(config.trainer.env, n, seed);
  std::ofstream actions(dir + "/actions.f32", std::ios::binary);
  std::ofstream obs0(dir + "/obs0.f32", std::ios::binary);
  std::ofstream obs(dir + "/obs.f32", std::ios::binary);
  std::ofstream final_obs(dir + "/final_obs.f32", std::ios::binary);
  std::ofstream rewards(dir + "/rewards.f32", std::ios::binary);
  std::ofstream terminated(dir + "/terminated.u8", std::ios::binary);
  std::ofstream truncated(dir + "/truncated.u8", std::ios::binary);
  Append(obs0, env.observations());
  softarm::env::SplitMix64 rng(seed * 31 + 7);
  std::vector<float> a(static_cast<std::size_t>(n) * softarm::env::kActionDim);
  for (int t = 0; t < steps; ++t) {
    for (float& v : a) v = static_cast<float>(rng.Uniform() * 2.0 - 1.0);
    env.Step(a);
    Append(actions, std::span<const float>(a));
    Append(final_obs, env.next_observations());
    Append(rewards, env.rewards());
    Append(terminated, env.terminated());
    Append(truncated, env.truncated());
    env.ResetFinished();
    Append(obs, env.observations());
  }
  std::ofstream(dir + "/dims.txt") << n << " " << env.obs_dim() << " " << steps << "\n";
  return 0;
}

int Policy(const std::string& file, std::uint64_t seed,
           const softarm::services::RunConfig& config) {
  const softarm::nn::Mlp actor = config.InitialActor(seed);
  const softarm::proto::PolicyFile pf = softarm::policy::MakePolicyFile(
      softarm::nn::MlpToProto(actor), softarm::policy::ToProto(config.trainer.env),
      {.run_id = "python-test"});
  if (const softarm::util::Status saved = softarm::policy::SavePolicyFile(file, pf); !saved.ok()) {
    std::cerr << saved.error().message() << "\n";
    return 1;
  }
  // Observations of a real env, a few steps in, so that every block is non-zero.
  BatchedReachEnv env(config.trainer.env, 64, seed);
  softarm::env::SplitMix64 rng(seed);
  std::vector<float> a(64 * softarm::env::kActionDim);
  for (int t = 0; t < 3; ++t) {
    for (float& v : a) v = static_cast<float>(rng.Uniform() * 2.0 - 1.0);
    env.Step(a);
  }
  softarm::policy::PolicyController(actor)(env, a);
  std::ofstream obs(file + ".obs.f32", std::ios::binary);
  Append(obs, env.observations());
  std::ofstream act(file + ".act.f32", std::ios::binary);
  Append(act, std::span<const float>(a));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string> args(argv + 1, argv + argc);
  const bool trace = !args.empty() && args[0] == "trace";
  const std::size_t fixed = trace ? 5 : 3;
  if (args.size() < fixed || (args[0] != "trace" && args[0] != "policy") ||
      (args.size() - fixed) % 2 != 0) {
    std::cerr << "usage: python_env_trace trace DIR NUM_ENVS STEPS SEED [--key value ...]\n"
                 "       python_env_trace policy FILE SEED [--key value ...]\n";
    return 2;
  }
  std::vector<std::pair<std::string, std::string>> flags;
  for (std::size_t i = fixed; i < args.size(); i += 2) {
    flags.emplace_back(args[i].starts_with("--") ? args[i].substr(2) : args[i], args[i + 1]);
  }
  softarm::services::RunConfig config;
  try {
    config = softarm::services::LoadRunConfig("", softarm::services::FlagAssignments(flags));
  } catch (const softarm::config::ConfigError& e) {
    std::cerr << e.what() << "\n";
    return 2;
  }
  if (trace) {
    return Trace(args[1], std::stoi(args[2]), std::stoi(args[3]), std::stoull(args[4]), config);
  }
  return Policy(args[1], std::stoull(args[2]), config);
}
