// Every knob of the learner (its algorithm, networks, optimisers, replay), and the named
// presets.
//
// Contract: plain data. Preset() returns the named settings or nullopt for an unknown
// name; Validate() returns an empty string for usable settings, else the first problem
// naming the learner.* key (an unknown algorithm names the registered ones,
// rl::AlgorithmNames(); then the algorithm's own checks). ToText() renders key=value lines (stored
// in checkpoints, printed by benchmarks).
#ifndef SOFTARM_LIBS_RL_LEARNER_SETTINGS_H_
#define SOFTARM_LIBS_RL_LEARNER_SETTINGS_H_

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "libs/config/keys.h"
#include "libs/nn/adam.h"
#include "libs/nn/gemm.h"
#include "libs/rl/replay_buffer.h"

namespace softarm::rl {

struct LearnerSettings {
  // The update rule, a name registered in libs/rl/algorithm_registry.h: "ddpg" (the
  // paper's) or "td3" (which reads twin_critics, target_noise_* and actor_delay below).
  std::string algorithm = "ddpg";
  // Observation length: the paper's tip error (3) plus the previous action (6).
  int obs_dim = 9;
  // Action length: six chamber-length increments.
  int action_dim = 6;
  // Actor hidden widths (ReLU); the output is tanh then the action scaling.
  std::vector<int> actor_hidden = {256, 256};
  // Critic hidden widths (ReLU) over concat(obs, action); identity output.
  std::vector<int> critic_hidden = {256, 256};
  // Zero-anchored actor (nn::Mlp::anchor_keep()): the action is exactly action_bias
  // when the observation is at rest (no error, no previous action, a still target), so
  // a converged arm sits on its target with no steady-state bias.
  bool actor_anchor = false;
  // The observation rows the anchor keeps (1) or zeroes (0), obs_dim values; derived
  // from the observation layout (env::AnchorKeep()) where obs_dim is, not a key.
  std::vector<float> actor_anchor_keep;
  // Actions are action_bias + action_scale * tanh(.): the paper's [-1, 1] mm range.
  float action_scale = 1.0f;
  // Centre of the action range (see action_scale).
  float action_bias = 0.0f;
  // Output layers start in U(-r, r) so early actions and Q values sit near zero.
  float final_layer_init = 3e-3f;
  // Optimiser of the actor (learning rate, betas, epsilon, L2 weight decay).
  nn::AdamSettings actor_optimizer = {1e-3f, 0.9f, 0.999f, 1e-8f, 0.0f};
  // Optimiser of the critic(s).
  nn::AdamSettings critic_optimizer = {1e-3f, 0.9f, 0.999f, 1e-8f, 0.0f};
  // Discount per environment step; an n-step transition bootstraps with gamma^n.
  float gamma = 0.99f;
  // Soft target update rate: target = (1 - tau) target + tau online.
  float tau = 0.005f;
  // Minibatch size of each update (the paper: 256).
  int batch_size = 256;
  // Horizon of the n-step adder that feeds the replay (1 = plain one-step DDPG). The
  // learner itself reads n from each transition; this is for the code building adders.
  int n_step = 1;
  // TD3 (Fujimoto et al. 2018; algorithm "td3" only): two critics, the target takes
  // their minimum.
  bool twin_critics = false;
  // TD3 target policy smoothing: N(0, std) noise clipped to +-clip added to the target
  // action (in action units); std 0 disables it.
  float target_noise_std = 0.0f;
  // Bound on that noise before it is added (TD3: 0.5).
  float target_noise_clip = 0.5f;
  // Update the actor and the targets every actor_delay critic updates (TD3: 2).
  int actor_delay = 1;
  // Weight of the teacher term in the actor loss: the loss is -mean Q(s, mu(s)) +
  // teacher_coeff * mean over samples with a teacher action of |mu(s) - a_teacher|^2
  // (DDPG from demonstrations, with the model-based IK baseline as the demonstrator:
  // rollout.teacher_actions). 0: off, and the replay stores no teacher actions.
  float teacher_coeff = 0.0f;
  // Rescale each network's gradient to this global L2 norm when above it; 0: off.
  float max_grad_norm = 0.0f;
  // Replay ring; its obs/action dims are overwritten from the fields above.
  ReplaySettings replay;
  // Shrink replay.capacity to what fits in replay.max_memory_fraction of MemAvailable
  // instead of refusing ("as large as the machine allows").
  bool fit_replay_to_memory = false;
  // Seed of every random stream (initialisation, sampling, target noise).
  std::uint64_t seed = 1;
  // Input precision of the networks' GEMMs: "fp32", "bf16" (inputs rounded to bf16,
  // fp32 accumulation; weights, gradients and Adam state stay fp32), or "auto" (bf16
  // where the CPU has AVX512_BF16, else fp32). The configuration key accepts bf16 only
  // where the CPU has AVX512_BF16 (nn::CpuFeatures()); a learner built in code with bf16
  // elsewhere runs an exact but slower fp32 emulation of the same numerics (for tests).
  std::string precision = "fp32";
  // Threads of the update's GEMMs (column blocks of each product, nn::SetGemmThreads()).
  // The weights are bit-identical for any value, so it is not part of a checkpoint's
  // settings. More than 1 pays only where that many cores are free beside the workers
  // and the evaluator.
  int threads = 1;
  // GEMM kernel of the process that runs this learner (nn::SetGemmKernel(), process-wide):
  // "auto" (per shape, the kernel measured fastest on this CPU: nn::SetGemmTuning), "packed"
  // (the widest packed family), "packed_avx2", "packed_avx512" (refused where the CPU
  // lacks it), or "reference" (the build's Eigen/OpenBLAS backend, as before the packed
  // kernel: for comparisons and as a fallback). Results agree up to float rounding, so like threads
  // it is not part of a checkpoint's settings.
  std::string gemm = "auto";
};

// The nn::Precision of settings.precision: kBf16 for "bf16", and for "auto" on a CPU
// with AVX512_BF16; kFp32 otherwise.
nn::Precision LearnerPrecision(const LearnerSettings& settings);
// The nn::GemmKernel of settings.gemm (kAuto for anything but "packed" and "reference").
nn::GemmKernel LearnerGemmKernel(const LearnerSettings& settings);

// "paper": exactly the paper's DDPG (algorithm ddpg, actor 4x400, critic 2x400, lr 1e-4 /
// 1e-3, gamma 0.99, batch 256, tau 1e-3, replay 1e8 shrunk to fit the machine).
// "default": algorithm td3 with all three fixes, smaller networks and faster targets,
// meant to learn quickly on two cores.
std::optional<LearnerSettings> Preset(std::string_view name);
std::vector<std::string> PresetNames();

std::string Validate(const LearnerSettings& settings);

// The replay's settings as a learner builds its ring: settings.replay with the learner's
// observation and action sizes, storing teacher actions when teacher_coeff > 0.
ReplaySettings LearnerReplaySettings(const LearnerSettings& settings);

// What a learner with these settings will allocate, estimated from the sizes alone
// (bytes): the replay ring (0 when fit_replay_to_memory: it is shrunk to fit), the
// networks (weights, targets, gradients and Adam's two moments of the actor and every
// critic) and one minibatch's activations and gradients. An estimate from below: the
// process needs somewhat more.
struct LearnerMemory {
  std::uint64_t replay = 0;
  std::uint64_t networks = 0;
  std::uint64_t batch = 0;
  std::uint64_t total() const { return replay + networks + batch; }
};
LearnerMemory EstimateLearnerMemory(const LearnerSettings& settings);
// Empty when the estimate fits in `available` bytes, else the problem naming the key
// (learner.replay_capacity, learner.actor_hidden / critic_hidden or learner.batch_size)
// whose part is largest.
std::string CheckLearnerMemory(const LearnerSettings& settings, std::uint64_t available);

// The configuration keys of LearnerSettings (mounted as "learner.*"), each with its
// range (bf16 and the GEMM kernels only where this CPU has them), one check of the rules
// no key states (fields without a key, the algorithm's own) and CheckLearnerMemory()
// against this machine's MemAvailable. Validate() repeats the ranges for learners built
// in code, where bf16 and every kernel are accepted on any CPU.
config::Keys<LearnerSettings> LearnerSettingsKeys();
std::string ToText(const LearnerSettings& settings);

}  // namespace softarm::rl

#endif  // SOFTARM_LIBS_RL_LEARNER_SETTINGS_H_
