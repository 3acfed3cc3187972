// `softarm bench transport`: two-process loopback benchmark of libs/transport
// (libs/transport/benchmark.h): transitions/s worker->learner and 2 MB weight latency.
// Prints key=value lines.
#include <iostream>

#include "libs/transport/benchmark.h"
#include "libs/util/flags.h"
#include "services/cli/commands.h"

namespace softarm::cli {

int RunBenchTransportCommand(std::span<const std::string> args) {
  util::Flags flags;
  flags.Add("dds", "BACKEND", "DDS implementation: fastdds or cyclonedds", "cyclonedds")
      .Add("seconds", "S", "length of the transition phase", "5")
      .Add("batch", "N", "transitions per batch", "1000")
      .Add("weights-bytes", "N", "serialized size of one weight message", "2097152")
      .Add("weights-samples", "N", "weight messages to time", "200")
      .Add("domain", "N", "DDS domain id (loopback only)", "97")
      .AddBool("help", "show this help");
  transport::TransportBenchmarkOptions options;
  try {
    flags.Parse(args);
    const auto backend = transport::ParseBackend(flags.GetOr("dds", "cyclonedds"));
    if (!backend) throw util::FlagError("--dds must be fastdds or cyclonedds");
    options.backend = *backend;
    options.seconds = flags.GetDouble("seconds", 5);
    options.batch = static_cast<std::uint32_t>(flags.GetInt("batch", 1000));
    options.weights_bytes = static_cast<std::size_t>(flags.GetInt("weights-bytes", 2 << 20));
    options.weights_samples = static_cast<std::uint32_t>(flags.GetInt("weights-samples", 200));
    options.domain_id = static_cast<std::uint32_t>(flags.GetInt("domain", 97));
  } catch (const util::FlagError& e) {
    std::cerr << "softarm bench transport: " << e.what() << "\n";
    return kExitUsage;
  }
  if (flags.GetBool("help")) {
    std::cout << "usage: softarm bench transport [flags]\n\nForks a receiver and streams "
                 "transition batches to it over DDS on 127.0.0.1 for --seconds, then "
                 "times weight broadcasts one at a time.\nPrints backend=, "
                 "transitions_per_s=, weights_p50_ms=, weights_p99_ms= (one-way, same "
                 "host clock) and more.\n\nflags:\n"
              << flags.Help();
    return kExitOk;
  }
  if (!(options.seconds > 0) || options.batch < 1 || options.batch > 100000 ||
      options.weights_bytes < 1024 || options.weights_bytes > (32u << 20) ||
      options.domain_id > 232) {
    std::cerr << "softarm bench transport: --seconds > 0, --batch in [1, 100000], "
                 "--weights-bytes in [1024, 32 MiB], --domain in [0, 232]\n";
    return kExitUsage;
  }
  return transport::RunTransportBenchmark(options, std::cout);
}

}  // namespace softarm::cli
