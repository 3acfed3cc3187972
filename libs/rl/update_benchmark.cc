#include "libs/rl/update_benchmark.h"

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "libs/config/keys.h"
#include "libs/nn/cpu_features.h"
#include "libs/nn/fma_peak.h"
#include "libs/nn/gemm.h"
#include "libs/rl/learner.h"

namespace softarm::rl {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

std::string Join(const std::vector<int>& v) {
  return config::ValueCodec<std::vector<int>>::Format(v);
}

// CPU time of this thread: on a shared machine it shows how much of the wall-clock rate
// was lost to other processes.
double CpuSeconds(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double ThreadCpuSeconds() { return CpuSeconds(CLOCK_THREAD_CPUTIME_ID); }

// GFLOPS of repeated C = op(A) op(B) at one shape on this thread, per second of this
// thread's CPU time (like the update rate it is compared with).
double TimeSgemm(nn::Trans ta, nn::Trans tb, int m, int n, int k, double seconds) {
  std::vector<float> a(static_cast<std::size_t>(m) * k, 0.5f),
      b(static_cast<std::size_t>(k) * n, 0.25f), c(static_cast<std::size_t>(m) * n, 0.0f);
  const int lda = ta == nn::Trans::kNo ? m : k;
  const int ldb = tb == nn::Trans::kNo ? k : n;
  for (int i = 0; i < 3; ++i)
    nn::Gemm(ta, tb, m, n, k, 1.0f, a.data(), lda, b.data(), ldb, 0.0f, c.data(), m);
  std::int64_t calls = 0;
  const double start = ThreadCpuSeconds();
  double elapsed = 0.0;
  do {
    for (int i = 0; i < 10; ++i) {
      nn::Gemm(ta, tb, m, n, k, 1.0f, a.data(), lda, b.data(), ldb, 0.0f, c.data(), m);
    }
    calls += 10;
    elapsed = ThreadCpuSeconds() - start;
  } while (elapsed < seconds);
  return 2.0 * m * n * k * static_cast<double>(calls) / elapsed * 1e-9;
}

struct KernelRate {
  std::string name;
  double updates_per_s = 0.0;  // median over the rounds
};

// `--gemm all`: the same learner's updates on auto (its plan made in the warm-up) and on
// each kernel the CPU can run, in interleaved rounds of equal slices of `seconds`, so
// that drifts in the machine's speed fall on every kernel alike; medians per kernel.
std::vector<KernelRate> CompareKernels(Learner& learner, Batch& batch, int actor_delay,
                                       double seconds) {
  std::vector<std::pair<std::string, nn::GemmKernel>> kernels{{"auto", nn::GemmKernel::kAuto}};
  for (const auto& [name, k] : {std::pair{"packed_avx512", nn::GemmKernel::kPackedAvx512},
                                std::pair{"packed_avx2", nn::GemmKernel::kPackedAvx2},
                                std::pair{"reference", nn::GemmKernel::kReference}}) {
    if (nn::GemmKernelAvailable(k)) kernels.emplace_back(name, k);
  }
  constexpr int kRounds = 5;
  const double slice = seconds / (kRounds * static_cast<double>(kernels.size()));
  std::vector<std::vector<double>> samples(kernels.size());
  for (int round = 0; round < kRounds; ++round) {
    for (std::size_t i = 0; i < kernels.size(); ++i) {
      nn::SetGemmKernel(kernels[i].second);
      for (int w = 0; w < actor_delay; ++w) learner.Step(&batch);  // caches of this kernel
      std::int64_t updates = 0;
      const Clock::time_point start = Clock::now();
      double elapsed = 0.0;
      do {
        for (int w = 0; w < actor_delay; ++w) learner.Step(&batch);
        updates += actor_delay;
        elapsed = Seconds(start);
      } while (elapsed < slice);
      samples[i].push_back(static_cast<double>(updates) / elapsed);
    }
  }
  std::vector<KernelRate> rates;
  for (std::size_t i = 0; i < kernels.size(); ++i) {
    std::vector<double>& v = samples[i];
    std::sort(v.begin(), v.end());
    rates.push_back({kernels[i].first, v[v.size() / 2]});
  }
  return rates;
}

// The refusals, before anything process-wide is set; empty when the options can run.
std::string OptionsProblem(const UpdateBenchmarkOptions& options, bool has_preset) {
  if (!has_preset) return "unknown preset '" + options.preset + "' (paper, default)";
  if (options.seconds <= 0.0 || options.batch < 0) return "--seconds must be > 0 and --batch >= 0";
  if (options.precision != "fp32" && options.precision != "bf16" && options.precision != "auto") {
    return "learner.precision must be fp32, bf16 or auto";
  }
  if (options.precision == "bf16" && !nn::CpuFeatures().avx512bf16) {
    return "learner.precision: bf16 needs a CPU with AVX512_BF16, and this one has none (cpu "
           "features: " +
           nn::CpuFeatureList() + ")";
  }
  const std::optional<nn::GemmKernel> kernel =
      options.gemm == "all" ? nn::GemmKernel::kAuto : nn::ParseGemmKernel(options.gemm);
  if (!kernel) {
    return "--gemm must be auto, packed, packed_avx2, packed_avx512, reference or all, not '" +
           options.gemm + "'";
  }
  if (!nn::GemmKernelAvailable(*kernel)) {
    return "--gemm " + options.gemm +
           " needs an instruction set this CPU lacks (cpu features: " + nn::CpuFeatureList() + ")";
  }
  return "";
}

LearnerSettings BenchSettings(LearnerSettings settings, const UpdateBenchmarkOptions& options) {
  if (options.batch > 0) settings.batch_size = options.batch;
  settings.precision = options.precision;
  // "auto" is timed, and reported, as what it resolves to on this CPU.
  if (settings.precision == "auto") {
    settings.precision = LearnerPrecision(settings) == nn::Precision::kBf16 ? "bf16" : "fp32";
  }
  settings.seed = options.seed;
  settings.threads = options.threads;
  settings.fit_replay_to_memory = false;
  settings.replay.capacity = 1 << 16;
  return settings;
}

// A ring of random transitions: only the update is timed.
void FillReplay(Learner& learner, const LearnerSettings& settings, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<float> obs(static_cast<std::size_t>(settings.obs_dim)), next_obs(obs.size()),
      action(static_cast<std::size_t>(settings.action_dim));
  for (std::int64_t i = 0; i < settings.replay.capacity; ++i) {
    for (float& x : obs) x = static_cast<float>(rng.Normal());
    for (float& x : next_obs) x = static_cast<float>(rng.Normal());
    for (float& x : action) x = static_cast<float>(2.0 * rng.Uniform01() - 1.0);
    TransitionView t{obs,      action, static_cast<float>(rng.Normal()),
                     next_obs, false,  settings.n_step};
    learner.replay().Add(t);
  }
}

struct TimedUpdates {
  std::int64_t updates = 0;
  double seconds = 0.0;
  double cpu_seconds = 0.0;
};

// Whole actor_delay cycles for at least `seconds`.
TimedUpdates TimeUpdates(Learner& learner, Batch& batch, const LearnerSettings& settings,
                         double seconds) {
  TimedUpdates t;
  // With helper threads their CPU time counts too: the process's clock.
  const clockid_t cpu_clock =
      settings.threads > 1 ? CLOCK_PROCESS_CPUTIME_ID : CLOCK_THREAD_CPUTIME_ID;
  const double cpu_start = CpuSeconds(cpu_clock);
  const Clock::time_point start = Clock::now();
  do {
    for (int i = 0; i < settings.actor_delay; ++i) learner.Step(&batch);
    t.updates += settings.actor_delay;
    t.seconds = Seconds(start);
  } while (t.seconds < seconds);
  t.cpu_seconds = CpuSeconds(cpu_clock) - cpu_start;
  return t;
}

void PrintPlan(const std::vector<nn::GemmPlanEntry>& plan, double tuning_seconds,
               std::ostream& out) {
  int measured = 0;
  for (const nn::GemmPlanEntry& e : plan) measured += e.measured ? 1 : 0;
  out << "gemm_tuning_seconds=" << tuning_seconds << "\n"
      << "gemm_plan_shapes=" << plan.size() << "\n"
      << "gemm_plan_measured=" << measured << "\n";
  for (const nn::GemmPlanEntry& e : plan) {
    out << "gemm_plan_" << nn::GemmShapeName(e.shape) << "=" << nn::GemmChoiceName(e.choice)
        << "\n";
  }
}

void PrintComparison(const std::vector<KernelRate>& rates, std::ostream& out) {
  double best_single = 0.0;
  double auto_rate = 0.0;
  std::string best_name;
  for (const KernelRate& r : rates) {
    out << "updates_per_s_" << r.name << "=" << r.updates_per_s << "\n";
    if (r.name == "auto") {
      auto_rate = r.updates_per_s;
    } else if (r.updates_per_s > best_single) {
      best_single = r.updates_per_s;
      best_name = r.name;
    }
  }
  out << "best_single_kernel=" << best_name << "\n"
      << "auto_over_best_single=" << (best_single > 0.0 ? auto_rate / best_single : 0.0) << "\n";
}

// The sgemm roofline at the update's three big shapes and the register-only peak, both
// single-thread and per CPU second, against the update's `gflops`.
void PrintRooflineAndPeak(const LearnerSettings& settings, const UpdateBenchmarkOptions& options,
                          double gflops, std::ostream& out) {
  const int b = settings.batch_size;
  const int w = std::max(settings.actor_hidden.empty() ? 1 : settings.actor_hidden.front(),
                         settings.critic_hidden.empty() ? 1 : settings.critic_hidden.front());
  struct Shape {
    const char* name;
    nn::Trans ta, tb;
    int m, n, k;
  };
  // Forward (W x), input gradient (W^T delta) and weight gradient (delta x^T).
  const Shape shapes[] = {{"nn", nn::Trans::kNo, nn::Trans::kNo, w, b, w},
                          {"tn", nn::Trans::kYes, nn::Trans::kNo, w, b, w},
                          {"nt", nn::Trans::kNo, nn::Trans::kYes, w, w, b}};
  double best = 0.0;
  for (const Shape& s : shapes) {
    const double g = TimeSgemm(s.ta, s.tb, s.m, s.n, s.k, options.roofline_seconds);
    best = std::max(best, g);
    out << "sgemm_" << s.name << "_" << s.m << "x" << s.n << "x" << s.k << "_gflops=" << g << "\n";
  }
  out << "sgemm_gflops=" << best << "\n"
      << "roofline_fraction=" << (best > 0.0 ? gflops / best : 0.0) << "\n";
  if (options.peak_seconds > 0.0) {
    const nn::PeakResult peak = nn::MeasureFp32Peak(options.peak_seconds);
    out << "peak_kernel=" << peak.kernel << "\n"
        << "peak_gflops=" << peak.gflops << "\n"
        << "peak_fraction=" << gflops / peak.gflops << "\n"
        << "sgemm_peak_fraction=" << best / peak.gflops << "\n";
  }
}

}  // namespace

int RunUpdateBenchmark(const UpdateBenchmarkOptions& options, std::ostream& out) {
  const std::optional<LearnerSettings> preset =
      options.learner ? options.learner : Preset(options.preset);
  if (const std::string problem = OptionsProblem(options, preset.has_value()); !problem.empty()) {
    out << "error: " << problem << "\n";
    return 2;  // nothing was set
  }
  // The kernel choice and the tuning are process-wide and reset at the end.
  const bool compare = options.gemm == "all";
  const nn::GemmKernel kernel =
      compare ? nn::GemmKernel::kAuto : *nn::ParseGemmKernel(options.gemm);
  nn::SetGemmKernel(kernel);
  nn::GemmTuning tuning;
  tuning.enabled = kernel == nn::GemmKernel::kAuto;
  nn::ClearGemmPlan();
  nn::SetGemmTuning(tuning);
  nn::SetBlasThreads(1);
  const LearnerSettings settings = BenchSettings(*preset, options);
  Learner learner(settings);
  FillReplay(learner, settings, options.seed);
  Batch batch = learner.MakeBatch();
  // The actor step runs every actor_delay updates, so count over a whole cycle.
  const std::uint64_t flops_before = nn::GemmFlopsThisThread();
  for (int i = 0; i < settings.actor_delay; ++i) learner.Step(&batch);
  const double flops_per_update =
      static_cast<double>(nn::GemmFlopsThisThread() - flops_before) / settings.actor_delay;
  for (int i = 0; i < 10; ++i) learner.Step(&batch);
  // The plan auto made in the warm-up (tuning ran in its first steps).
  const std::vector<nn::GemmPlanEntry> plan = nn::GemmPlan();
  const double tuning_seconds = nn::GemmTuningSeconds();
  const std::vector<KernelRate> rates =
      compare ? CompareKernels(learner, batch, settings.actor_delay, options.seconds)
              : std::vector<KernelRate>{};
  nn::SetGemmKernel(kernel);
  const TimedUpdates t = TimeUpdates(learner, batch, settings, options.seconds);
  // The roofline and the peak below are single-thread figures.
  nn::SetGemmThreads(1);
  const double updates_per_cpu_s = static_cast<double>(t.updates) / t.cpu_seconds;
  // Both GFLOPS figures and the roofline use CPU time: on a shared machine the wall clock
  // measures the neighbours as much as the code.
  const double gflops = updates_per_cpu_s * flops_per_update * 1e-9;
  out << "preset=" << options.preset << "\n"
      << "algorithm=" << settings.algorithm << "\n"
      << "blas=" << nn::BlasBackendName() << "\n"
      << "openblas_core=" << nn::BlasCoreName() << "\n"
      << "gemm_kernel=" << nn::GemmKernelName() << "\n"
      << "precision=" << settings.precision << "\n"
      << "cpu_features=" << nn::CpuFeatureList() << "\n"
      << "threads=" << settings.threads << "\n"
      << "batch=" << settings.batch_size << "\n"
      << "obs_dim=" << settings.obs_dim << "\n"
      << "actor_anchor=" << (settings.actor_anchor ? 1 : 0) << "\n"
      << "actor=" << Join(settings.actor_hidden) << "\n"
      << "critic=" << Join(settings.critic_hidden) << "\n"
      << "twin_critics=" << (settings.twin_critics ? 1 : 0) << "\n"
      << "actor_delay=" << settings.actor_delay << "\n"
      << "flops_per_update=" << static_cast<std::uint64_t>(flops_per_update) << "\n"
      << "updates=" << t.updates << "\n"
      << "seconds=" << t.seconds << "\n"
      << "cpu_seconds=" << t.cpu_seconds << "\n"
      << "updates_per_s=" << static_cast<double>(t.updates) / t.seconds << "\n"
      << "updates_per_cpu_s=" << updates_per_cpu_s << "\n"
      << "gflops=" << gflops << "\n"
      << "skipped_updates=" << learner.stats().skipped_updates << "\n";
  if (tuning.enabled) PrintPlan(plan, tuning_seconds, out);
  if (compare) PrintComparison(rates, out);
  PrintRooflineAndPeak(settings, options, gflops, out);
  nn::SetGemmKernel(nn::GemmKernel::kAuto);
  nn::SetGemmTuning(nn::GemmTuning{});
  nn::ClearGemmPlan();
  return 0;
}

}  // namespace softarm::rl
