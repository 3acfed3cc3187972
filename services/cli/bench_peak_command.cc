// `softarm bench peak`: the core's fp32 FMA peak (and bf16 vdpbf16ps where the CPU has
// AVX512_BF16) from register-only kernels (libs/nn/fma_peak.h). Prints key=value lines.
#include <iostream>
#include <memory>

#include "libs/nn/fma_peak.h"
#include "services/cli/commands.h"

namespace softarm::cli {

void AddBenchPeakCommand(CLI::App& bench, CommandTable& table) {
  auto seconds = std::make_shared<double>(2.0);
  CLI::App* app = AddSubcommand(
      bench, "peak", "the core's fp32 (and bf16) FMA peak, GFLOPS on one thread",
      "Times fused multiply-adds on 12 independent accumulator registers (no memory\n"
      "traffic) on one thread, per second of its CPU time. Prints fp32_peak_gflops=,\n"
      "fp32_kernel=, cpu_features=, and bf16_peak_gflops= where the CPU has AVX512_BF16\n"
      "(else bf16=unavailable).");
  app->add_option("--seconds", *seconds, "measurement time per kernel")
      ->capture_default_str()
      ->check(CLI::Range(1e-3, 3600.0));
  table.Bind(app, [seconds] { return nn::RunPeakBenchmark(*seconds, std::cout); });
}

}  // namespace softarm::cli
