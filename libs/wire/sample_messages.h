// Synthetic, valid messages of every topic type, deterministic in their arguments, for
// the tests, the transport benchmark and the cross-vendor peer helper (tests/transport/).
// Part of softarm::wire_testing: production targets do not link it.
//
// Contract: pure functions; nothing blocks, nothing fails. Every message returned passes
// its validator (decode.h) with default Limits, and the same arguments give the same
// bytes in every process, so a receiver can check content exactly.
#ifndef SOFTARM_LIBS_WIRE_SAMPLE_MESSAGES_H_
#define SOFTARM_LIBS_WIRE_SAMPLE_MESSAGES_H_

#include <cstddef>
#include <cstdint>
#include <string>

#include "proto/evaluation.pb.h"
#include "proto/metrics.pb.h"
#include "proto/policy.pb.h"
#include "proto/transitions.pb.h"
#include "proto/weights.pb.h"

namespace softarm::wire {

// `count` transitions of width obs_dim / action_dim from `worker_id`, batch `seq`.
proto::TransitionBatch SampleTransitionBatch(const std::string& worker_id, std::uint64_t seq,
                                             std::uint32_t count, std::uint32_t obs_dim = 12,
                                             std::uint32_t action_dim = 3);

// Weights `version` of a 2-hidden-layer tanh actor whose serialized size is about
// `approx_bytes` (at least a tiny network).
proto::ActorWeights SampleActorWeights(std::uint64_t version, std::size_t approx_bytes);

proto::Metrics SampleMetrics(const std::string& source, std::uint64_t seq);
proto::EvaluationReport SampleEvaluationReport(std::uint64_t policy_version);

}  // namespace softarm::wire

#endif  // SOFTARM_LIBS_WIRE_SAMPLE_MESSAGES_H_
