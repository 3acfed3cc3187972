// `softarm bench update`: the preset's learner updates per second on one thread, as
// `softarm train --preset NAME` builds that learner, against the machine's single-thread
// sgemm roofline and FMA peak (libs/rl/update_benchmark.h). Prints key=value lines.
#include <iostream>
#include <memory>

#include "libs/agent/trainer_settings.h"
#include "libs/nn/gemm.h"
#include "libs/rl/update_benchmark.h"
#include "services/cli/commands.h"

namespace softarm::cli {

void AddBenchUpdateCommand(CLI::App& bench, CommandTable& table) {
  auto options = std::make_shared<rl::UpdateBenchmarkOptions>();
  options->preset = "paper";
  options->seconds = 10;
  options->batch = 0;  // the preset's
  CLI::App* app = AddSubcommand(
      bench, "update", "learner updates per second on one core, the preset's update",
      "Times the preset's learner update as `softarm train --preset NAME` runs it (sample +\n"
      "critic step + actor step + soft target update) on one thread, then single-thread\n"
      "sgemm at the update's shapes and the core's register-only FMA peak. Prints\n"
      "updates_per_s=, gflops=, sgemm_gflops=, roofline_fraction=, peak_gflops=,\n"
      "peak_fraction=, sgemm_peak_fraction=, gemm_kernel=, blas=, openblas_core=, obs_dim=,\n"
      "actor_anchor=");
  app->add_option("--preset", options->preset, "learner preset: paper or default")
      ->capture_default_str()
      ->check(CLI::IsMember({"paper", "default"}));
  app->add_option("--seconds", options->seconds, "measurement time")
      ->capture_default_str()
      ->check(CLI::Range(1e-3, 3600.0));
  app->add_option("--learner.batch_size", options->batch, "minibatch size (default: the preset's)")
      ->check(CLI::Range(1, 65536));
  app->add_option("--gemm", options->gemm,
                  "GEMM kernel: auto (the fastest per shape, measured first), packed (the "
                  "widest packed family), packed_avx2, packed_avx512, reference (the build's "
                  "Eigen/OpenBLAS backend), or all (auto against each kernel the CPU can run, "
                  "interleaved in one run)")
      ->capture_default_str()
      ->check(
          CLI::IsMember({"auto", "packed", "packed_avx2", "packed_avx512", "reference", "all"}));
  app->add_option("--learner.precision", options->precision,
                  "GEMM input precision: fp32, bf16 (needs AVX512_BF16), or auto (bf16 where "
                  "the CPU has it)")
      ->capture_default_str()
      ->check(CLI::IsMember({"fp32", "bf16", "auto"}));
  app->add_option("--learner.threads", options->threads,
                  "GEMM threads of the update (bit-identical results for any value)")
      ->capture_default_str()
      ->check(CLI::Range(1, nn::kMaxGemmThreads));
  app->add_option("--peak-seconds", options->peak_seconds,
                  "seconds of the register-only FMA peak measurement (0: skip)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 3600.0));
  table.Bind(app, [options] {
    rl::UpdateBenchmarkOptions run = *options;
    // The trainer preset knows the observation layout's size, the anchored actor and
    // gamma, which rl::Preset() alone does not.
    if (std::optional<agent::TrainerSettings> trainer = agent::TrainerPreset(run.preset)) {
      run.learner = trainer->learner;
    }
    return rl::RunUpdateBenchmark(run, std::cout);
  });
}

}  // namespace softarm::cli
