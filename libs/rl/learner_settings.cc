#include "libs/rl/learner_settings.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "libs/nn/cpu_features.h"
#include "libs/nn/gemm.h"
#include "libs/rl/algorithm_registry.h"

namespace softarm::rl {
namespace {

std::string Join(const std::vector<int>& v) {
  return config::ValueCodec<std::vector<int>>::Format(v);
}

// Parameters of an MLP in -> hidden... -> out (weights and biases).
std::uint64_t MlpParams(std::uint64_t in, const std::vector<int>& hidden, std::uint64_t out) {
  std::uint64_t params = 0, width = in;
  for (int h : hidden) {
    const auto w = static_cast<std::uint64_t>(std::max(h, 0));
    params += width * w + w;
    width = w;
  }
  return params + width * out + out;
}

std::uint64_t SumWidths(const std::vector<int>& hidden) {
  std::uint64_t sum = 0;
  for (int h : hidden) sum += static_cast<std::uint64_t>(std::max(h, 0));
  return sum;
}

std::string GiB(std::uint64_t bytes) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.2f GiB", static_cast<double>(bytes) / (1ull << 30));
  return buf;
}

}  // namespace

ReplaySettings LearnerReplaySettings(const LearnerSettings& s) {
  ReplaySettings replay = s.replay;
  replay.obs_dim = s.obs_dim;
  replay.action_dim = s.action_dim;
  replay.teacher_actions = s.teacher_coeff > 0.0f;
  return replay;
}

LearnerMemory EstimateLearnerMemory(const LearnerSettings& s) {
  LearnerMemory m;
  if (!s.fit_replay_to_memory) m.replay = ReplayBytesNeeded(LearnerReplaySettings(s));
  const auto obs = static_cast<std::uint64_t>(std::max(s.obs_dim, 0));
  const auto act = static_cast<std::uint64_t>(std::max(s.action_dim, 0));
  const std::uint64_t critics = s.twin_critics ? 2 : 1;
  const std::uint64_t params =
      MlpParams(obs, s.actor_hidden, act) + critics * MlpParams(obs + act, s.critic_hidden, 1);
  // Weights, target copy, gradient, Adam m and v: five floats per parameter.
  m.networks = 5 * sizeof(float) * params;
  // Per sample: the actor's and every critic's activations (online and target), with
  // their gradients: about four floats per unit, plus the sample itself.
  const std::uint64_t units = SumWidths(s.actor_hidden) + critics * SumWidths(s.critic_hidden);
  const auto batch = static_cast<std::uint64_t>(std::max(s.batch_size, 0));
  m.batch = sizeof(float) * batch * (4 * 2 * units + 2 * obs + act + 2);
  return m;
}

std::string CheckLearnerMemory(const LearnerSettings& s, std::uint64_t available) {
  const LearnerMemory m = EstimateLearnerMemory(s);
  if (m.total() <= available) return {};
  const char* key = "learner.replay_capacity";
  if (m.networks >= m.replay && m.networks >= m.batch) {
    key = "learner.actor_hidden / learner.critic_hidden";
  } else if (m.batch >= m.replay) {
    key = "learner.batch_size";
  }
  return std::string(key) + ": the learner would need at least " + GiB(m.total()) + " (replay " +
         GiB(m.replay) + ", networks " + GiB(m.networks) + ", minibatch " + GiB(m.batch) +
         ") but this machine has " + GiB(available) + " available";
}

std::optional<LearnerSettings> Preset(std::string_view name) {
  LearnerSettings s;
  if (name == "paper") {
    s.algorithm = "ddpg";
    s.actor_hidden = {400, 400, 400, 400};
    s.critic_hidden = {400, 400};
    s.actor_optimizer.learning_rate = 1e-4f;
    s.critic_optimizer.learning_rate = 1e-3f;
    s.gamma = 0.99f;
    s.batch_size = 256;
    s.tau = 1e-3f;
    s.replay.capacity = 100'000'000;
    s.fit_replay_to_memory = true;
    s.n_step = 1;
    s.twin_critics = false;
    s.target_noise_std = 0.0f;
    s.actor_delay = 1;
    return s;
  }
  if (name == "default") {
    s.algorithm = "td3";
    s.actor_hidden = {256, 256};
    s.critic_hidden = {256, 256};
    s.actor_optimizer.learning_rate = 3e-4f;
    s.critic_optimizer.learning_rate = 1e-3f;
    s.gamma = 0.99f;
    s.batch_size = 256;
    s.tau = 0.005f;
    s.replay.capacity = 1'000'000;
    s.n_step = 3;
    s.twin_critics = true;
    s.target_noise_std = 0.2f;
    s.target_noise_clip = 0.5f;
    s.actor_delay = 2;
    return s;
  }
  return std::nullopt;
}

std::vector<std::string> PresetNames() { return {"default", "paper"}; }

nn::Precision LearnerPrecision(const LearnerSettings& settings) {
  if (settings.precision == "auto") {
    return nn::CpuFeatures().avx512bf16 ? nn::Precision::kBf16 : nn::Precision::kFp32;
  }
  return settings.precision == "bf16" ? nn::Precision::kBf16 : nn::Precision::kFp32;
}

nn::GemmKernel LearnerGemmKernel(const LearnerSettings& settings) {
  return nn::ParseGemmKernel(settings.gemm).value_or(nn::GemmKernel::kAuto);
}

namespace {

// The rules no key states: fields without a key (derived, or fixed in code) and the
// algorithm's own rules on combinations. The one cross-field check of the learner's keys.
std::string CrossFieldProblem(const LearnerSettings& s) {
  if (s.obs_dim <= 0 || s.action_dim <= 0) {
    return "learner: obs_dim and action_dim must be > 0 (obs_dim is env.observation's size)";
  }
  if (s.actor_anchor && s.actor_anchor_keep.size() != static_cast<std::size_t>(s.obs_dim)) {
    return "learner.actor_anchor needs the observation's anchor mask (obs_dim values)";
  }
  if (!(s.action_scale > 0.0f) || !std::isfinite(s.action_bias)) {
    return "learner: action_scale must be > 0 and action_bias finite";
  }
  if (!(s.target_noise_clip >= 0.0f)) return "learner: target noise clip must be >= 0";
  const AlgorithmRegistration* algorithm = FindAlgorithm(s.algorithm);
  if (algorithm == nullptr) {
    return "learner.algorithm: unknown algorithm '" + s.algorithm +
           "' (known: " + AlgorithmNameList() + ")";
  }
  const std::string problem = algorithm->validate(s);
  return problem.empty() ? problem : "learner: " + problem;
}

}  // namespace

std::string Validate(const LearnerSettings& s) {
  // The keys' ranges again, for learners built in code (the Learner checks its settings);
  // unlike the keys, bf16 and every GEMM kernel are accepted on any CPU (emulated).
  for (int w : s.actor_hidden) {
    if (w <= 0) return "learner.actor_hidden: widths must be > 0";
  }
  for (int w : s.critic_hidden) {
    if (w <= 0) return "learner.critic_hidden: widths must be > 0";
  }
  if (!(s.gamma >= 0.0f && s.gamma <= 1.0f)) return "learner.gamma must be in [0, 1]";
  if (!(s.tau > 0.0f && s.tau <= 1.0f)) return "learner.tau must be in (0, 1]";
  if (s.batch_size <= 0) return "learner.batch_size must be > 0";
  if (s.n_step < 1 || s.n_step > 255) return "learner.n_step must be in [1, 255]";
  if (s.actor_delay < 1) return "learner.actor_delay must be >= 1";
  if (!(s.target_noise_std >= 0.0f)) return "learner.target_noise_std must be >= 0";
  if (!(s.max_grad_norm >= 0.0f)) return "learner.max_grad_norm must be >= 0";
  if (!(s.teacher_coeff >= 0.0f && s.teacher_coeff <= 1e6f)) {
    return "learner.teacher_coeff must be in [0, 1e6]";
  }
  if (!(s.actor_optimizer.learning_rate > 0.0f) || !(s.critic_optimizer.learning_rate > 0.0f)) {
    return "learner.lr_actor and learner.lr_critic must be > 0";
  }
  if (s.replay.capacity <= 0) return "learner.replay_capacity must be > 0";
  if (s.precision != "fp32" && s.precision != "bf16" && s.precision != "auto") {
    return "learner.precision must be fp32 or bf16 (or auto)";
  }
  if (s.threads < 1 || s.threads > nn::kMaxGemmThreads) {
    return "learner.threads must be in [1, " + std::to_string(nn::kMaxGemmThreads) + "]";
  }
  if (!nn::ParseGemmKernel(s.gemm)) {
    return "learner.gemm must be auto, packed, packed_avx2, packed_avx512 or reference";
  }
  return CrossFieldProblem(s);
}

config::Keys<LearnerSettings> LearnerSettingsKeys() {
  using S = LearnerSettings;
  config::Keys<S> keys;
  keys.Add("algorithm", &S::algorithm,
           "update rule: " + AlgorithmNameList() +
               " (td3's fixes: twin_critics, "
               "target_noise_std, actor_delay)",
           [](const std::string& name) -> std::optional<std::string> {
             if (FindAlgorithm(name) != nullptr) return std::nullopt;
             return "unknown algorithm '" + name + "' (known: " + AlgorithmNameList() + ")";
           })
      .Add("actor_hidden", &S::actor_hidden, "actor hidden widths, e.g. 400,400,400,400",
           config::Widths(1, 65536))
      .Add("actor_anchor", &S::actor_anchor,
           "zero-anchored actor: no action at zero error with a still target, exactly")
      .Add("critic_hidden", &S::critic_hidden, "critic hidden widths, e.g. 400,400",
           config::Widths(1, 65536))
      .Add(
          "lr_actor", [](S& s) -> float& { return s.actor_optimizer.learning_rate; },
          "actor learning rate", config::InRange(1e-12f, 1.0f))
      .Add(
          "lr_critic", [](S& s) -> float& { return s.critic_optimizer.learning_rate; },
          "critic learning rate", config::InRange(1e-12f, 1.0f))
      .Add("gamma", &S::gamma, "discount per env step", config::InRange(0.0f, 1.0f))
      .Add("tau", &S::tau, "soft target update rate", config::InRange(1e-9f, 1.0f))
      .Add("batch_size", &S::batch_size, "minibatch size", config::InRange(1, 65536))
      .Add("n_step", &S::n_step, "n-step return horizon", config::InRange(1, 255))
      .Add("twin_critics", &S::twin_critics, "TD3 twin critics")
      .Add("target_noise_std", &S::target_noise_std, "TD3 target policy smoothing noise (0: off)",
           config::InRange(0.0f, 10.0f))
      .Add("actor_delay", &S::actor_delay, "TD3 delayed actor updates", config::InRange(1, 1000))
      .Add("max_grad_norm", &S::max_grad_norm, "global gradient-norm clip (0: off)",
           config::AtLeast(0.0f))
      .Add("teacher_coeff", &S::teacher_coeff,
           "weight of |mu(s) - teacher action|^2 in the actor loss (0: off; needs "
           "rollout.teacher_actions)",
           config::InRange(0.0f, 1e6f))
      .Add(
          "replay_capacity", [](S& s) -> std::int64_t& { return s.replay.capacity; },
          "replay transitions", config::InRange<std::int64_t>(1, 4'000'000'000))
      .Add(
          "prioritized", [](S& s) -> bool& { return s.replay.prioritized; }, "prioritized replay")
      .Add("seed", &S::seed, "seed of the learner's random streams")
      .Add("threads", &S::threads,
           "threads of the update's GEMMs (bit-identical results for any value)",
           config::InRange(1, nn::kMaxGemmThreads))
      .Add("gemm", &S::gemm,
           "GEMM kernel: auto (the fastest per shape, measured at start and kept in the run "
           "folder), packed (the widest packed family), packed_avx2, packed_avx512, or "
           "reference (the build's Eigen/OpenBLAS, as before the packed kernel)",
           [](const std::string& g) -> std::optional<std::string> {
             const std::optional<nn::GemmKernel> kernel = nn::ParseGemmKernel(g);
             if (!kernel) {
               return "must be auto, packed, packed_avx2, packed_avx512 or reference, got '" + g +
                      "'";
             }
             if (nn::GemmKernelAvailable(*kernel)) return std::nullopt;
             return g + " needs an instruction set this CPU lacks (cpu features: " +
                    nn::CpuFeatureList() + "); use learner.gemm auto";
           })
      .Add("precision", &S::precision,
           "GEMM input precision: fp32, bf16 (fp32 accumulation and master weights; "
           "needs a CPU with AVX512_BF16), or auto (bf16 where the CPU has AVX512_BF16, "
           "else fp32)",
           [](const std::string& p) -> std::optional<std::string> {
             if (p == "fp32" || p == "auto") return std::nullopt;
             if (p != "bf16") {
               return "must be fp32 or bf16 (or auto: bf16 where the CPU has AVX512_BF16), got '" +
                      p + "'";
             }
             if (nn::CpuFeatures().avx512bf16) return std::nullopt;
             return "bf16 needs a CPU with AVX512_BF16 (vdpbf16ps), and this one has none "
                    "(cpu features: " +
                    nn::CpuFeatureList() + "); use learner.precision fp32";
           })
      .AddCheck([](const S& s) -> std::optional<std::string> {
        std::string problem = CrossFieldProblem(s);
        if (problem.empty()) return std::nullopt;
        return problem;
      })
      .AddCheck([](const S& s) -> std::optional<std::string> {
        // Checked where it loads, before anything starts: a learner that cannot hold
        // its replay, networks or minibatch would only crash-loop.
        const std::optional<std::uint64_t> available = MemAvailableBytes();
        if (!available) return std::nullopt;  // cannot tell (no /proc/meminfo)
        const std::string problem = CheckLearnerMemory(s, *available);
        if (problem.empty()) return std::nullopt;
        return problem;
      });
  return keys;
}

std::string ToText(const LearnerSettings& s) {
  std::ostringstream out;
  out << "algorithm=" << s.algorithm << "\nobs_dim=" << s.obs_dim << "\naction_dim=" << s.action_dim
      << "\nactor_hidden=" << Join(s.actor_hidden) << "\nactor_anchor=" << s.actor_anchor
      << "\ncritic_hidden=" << Join(s.critic_hidden) << "\naction_scale=" << s.action_scale
      << "\naction_bias=" << s.action_bias << "\nfinal_layer_init=" << s.final_layer_init
      << "\nactor_lr=" << s.actor_optimizer.learning_rate
      << "\nactor_weight_decay=" << s.actor_optimizer.weight_decay
      << "\ncritic_lr=" << s.critic_optimizer.learning_rate
      << "\ncritic_weight_decay=" << s.critic_optimizer.weight_decay << "\ngamma=" << s.gamma
      << "\ntau=" << s.tau << "\nbatch_size=" << s.batch_size << "\nn_step=" << s.n_step
      << "\ntwin_critics=" << s.twin_critics << "\ntarget_noise_std=" << s.target_noise_std
      << "\ntarget_noise_clip=" << s.target_noise_clip << "\nactor_delay=" << s.actor_delay
      << "\nmax_grad_norm=" << s.max_grad_norm << "\nreplay_capacity=" << s.replay.capacity
      << "\nreplay_prioritized=" << s.replay.prioritized << "\nreplay_alpha=" << s.replay.alpha
      << "\nreplay_beta0=" << s.replay.beta0 << "\nseed=" << s.seed << "\nprecision=" << s.precision
      << "\n";
  // Only when on, so that the text of a learner without it reads as before.
  if (s.teacher_coeff > 0.0f) out << "teacher_coeff=" << s.teacher_coeff << "\n";
  return out.str();
}

}  // namespace softarm::rl
