// `softarm bench transport`: two-process loopback benchmark of libs/transport
// (libs/transport/benchmark.h): transitions/s worker->learner and 2 MB weight latency.
// Prints key=value lines.
#include <iostream>
#include <memory>

#include "libs/transport/benchmark.h"
#include "services/cli/commands.h"

namespace softarm::cli {

void AddBenchTransportCommand(CLI::App& bench, CommandTable& table) {
  auto options = std::make_shared<transport::TransportBenchmarkOptions>();
  auto dds = std::make_shared<std::string>("cyclonedds");
  CLI::App* app = AddSubcommand(
      bench, "transport", "transitions/s and 2 MB weight latency over loopback DDS",
      "Forks a receiver and streams transition batches to it over DDS on 127.0.0.1 for\n"
      "--seconds, then times weight broadcasts one at a time. Prints backend=,\n"
      "transitions_per_s=, weights_p50_ms=, weights_p99_ms= (one-way, same host clock)\n"
      "and more.");
  app->add_option("--transport.dds", *dds, "DDS vendor: fastdds or cyclonedds")
      ->capture_default_str()
      ->check(CLI::IsMember({"fastdds", "cyclonedds"}));
  app->add_option("--seconds", options->seconds, "length of the transition phase")
      ->capture_default_str()
      ->check(CLI::Range(1e-3, 3600.0));
  app->add_option("--worker.batch_transitions", options->batch, "transitions per batch")
      ->capture_default_str()
      ->check(CLI::Range(1u, 100000u));
  app->add_option("--weights-bytes", options->weights_bytes,
                  "serialized size of one weight message")
      ->capture_default_str()
      ->check(CLI::Range(std::size_t{1024}, std::size_t{32} << 20));
  app->add_option("--weights-samples", options->weights_samples, "weight messages to time")
      ->capture_default_str()
      ->check(CLI::Range(1u, 1000000u));
  app->add_option("--transport.domain_id", options->domain_id, "DDS domain id (loopback only)")
      ->capture_default_str()
      ->check(CLI::Range(0u, 232u));
  table.Bind(app, [options, dds] {
    options->backend = *transport::ParseBackend(*dds);
    return transport::RunTransportBenchmark(*options, std::cout);
  });
}

}  // namespace softarm::cli
