// Two-process transport benchmark over loopback: worker->learner transition throughput
// and 2 MB weight-broadcast latency.
// Part of softarm::transport_testing: only tests and `softarm bench transport` link it.
//
// Contract
// - RunTransportBenchmark() forks once: the child is the receiving side (a "learner"
//   subscribing transitions and a "worker" subscribing weights), the parent the sending
//   side. Phase 1 streams TransitionBatch messages of `batch` transitions as fast as
//   back-pressure allows for `seconds`; phase 2 sends `weights_samples` ActorWeights of
//   ~`weights_bytes`, one at a time, each acknowledged by the child on the metrics
//   topic. The one-way latency is measured by the child from ActorWeights.publish_time_ns
//   (same host, same clock) and covers serialization, transfer, reassembly, parsing and
//   validation. Results go to `out` as key=value lines (backend=, transitions_per_s=,
//   weights_p50_ms=, weights_p99_ms=, ...). Returns 0 on success, 1 when the run failed
//   (no match, child died, ...; a line error=... says why).
// - Blocks for about seconds + weights phase + discovery (a few seconds).
// - Must be called before the calling process creates any DDS participant or other
//   threads (fork() copies only the calling thread); the `softarm bench transport`
//   command is such a caller.
#ifndef SOFTARM_LIBS_TRANSPORT_BENCHMARK_H_
#define SOFTARM_LIBS_TRANSPORT_BENCHMARK_H_

#include <cstddef>
#include <cstdint>
#include <ostream>
#include <string>

#include "libs/transport/transport.h"

namespace softarm::transport {

struct TransportBenchmarkOptions {
  Backend backend = Backend::kCycloneDds;
  // Length of the transition phase.
  double seconds = 5.0;
  // Transitions per TransitionBatch, and their widths (those of libs/env's MDP:
  // 9 observations, 6 chamber increments; transport does not depend on env).
  std::uint32_t batch = 1000;
  std::uint32_t obs_dim = 9;
  std::uint32_t action_dim = 6;
  // Serialized size of one ActorWeights and how many to send.
  std::size_t weights_bytes = 2u << 20;
  std::uint32_t weights_samples = 200;
  // Domain and run id (empty: "bench<pid>") of the loopback-only participants.
  std::uint32_t domain_id = 97;
  std::string run_id;
};

int RunTransportBenchmark(const TransportBenchmarkOptions& options, std::ostream& out);

}  // namespace softarm::transport

#endif  // SOFTARM_LIBS_TRANSPORT_BENCHMARK_H_
