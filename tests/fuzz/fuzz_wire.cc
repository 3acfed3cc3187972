// libFuzzer target of one wire message decoder (libs/wire/decode.h), chosen at compile
// time by SOFTARM_FUZZ_MESSAGE (1 TransitionBatch, 2 ActorWeights, 3 Metrics,
// 4 EvaluationReport, 5 PolicyRequest, 6 PolicyReply). What a subscriber would do with
// an accepted message runs too (the weights' actor is built, a batch of the
// environment's widths is inserted into a replay), because that code trusts the
// validator.
#include <cstddef>
#include <cstdint>
#include <span>

#include "libs/nn/network_codec.h"
#include "libs/rl/replay_buffer.h"
#include "libs/rl/transitions_codec.h"
#include "libs/wire/decode.h"
#include "libs/wire/sample_messages.h"
#include "tests/fuzz/fuzz_support.h"

namespace {

using namespace softarm;

#if SOFTARM_FUZZ_MESSAGE == 1
using Msg = proto::TransitionBatch;
#elif SOFTARM_FUZZ_MESSAGE == 2
using Msg = proto::ActorWeights;
#elif SOFTARM_FUZZ_MESSAGE == 3
using Msg = proto::Metrics;
#elif SOFTARM_FUZZ_MESSAGE == 4
using Msg = proto::EvaluationReport;
#elif SOFTARM_FUZZ_MESSAGE == 5
using Msg = proto::PolicyRequest;
#elif SOFTARM_FUZZ_MESSAGE == 6
using Msg = proto::PolicyReply;
#else
#error "SOFTARM_FUZZ_MESSAGE must be 1..6"
#endif

std::vector<std::string> Seeds() {
  std::vector<std::string> out;
#if SOFTARM_FUZZ_MESSAGE == 1
  out.push_back(wire::SampleTransitionBatch("worker-0", 1, 4, 9, 6).SerializeAsString());
  out.push_back(wire::SampleTransitionBatch("worker-1", 7, 1).SerializeAsString());
#elif SOFTARM_FUZZ_MESSAGE == 2
  out.push_back(wire::SampleActorWeights(1, 2000).SerializeAsString());
#elif SOFTARM_FUZZ_MESSAGE == 3
  out.push_back(wire::SampleMetrics("learner", 1).SerializeAsString());
#elif SOFTARM_FUZZ_MESSAGE == 4
  out.push_back(wire::SampleEvaluationReport(3).SerializeAsString());
#elif SOFTARM_FUZZ_MESSAGE == 5
  proto::PolicyRequest r;
  r.set_schema_version(wire::kSchemaVersion);
  r.set_request_id(1);
  r.set_client_id("pull-1");
  out.push_back(r.SerializeAsString());
#elif SOFTARM_FUZZ_MESSAGE == 6
  proto::PolicyReply r;
  r.set_schema_version(wire::kSchemaVersion);
  r.set_request_id(1);
  r.set_client_id("pull-1");
  r.set_found(true);
  *r.mutable_policy() = wire::SampleActorWeights(2, 1000);
  *r.mutable_report() = wire::SampleEvaluationReport(2);
  out.push_back(r.SerializeAsString());
#endif
  return out;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv) {
  fuzz::WriteSeeds(fuzz::SeedDir(*argc, *argv), Seeds());
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Msg msg;
  const wire::Verdict v =
      wire::Decode(std::span<const std::uint8_t>(data, size), wire::Limits{}, &msg);
  if (!v.ok) return 0;
#if SOFTARM_FUZZ_MESSAGE == 1
  if (msg.obs_dim() == 9 && msg.action_dim() == 6) {
    static rl::ReplayBuffer* replay = [] {
      rl::ReplaySettings s;
      s.capacity = 4096;
      s.obs_dim = 9;
      s.action_dim = 6;
      return new rl::ReplayBuffer(s, /*seed=*/1);
    }();
    rl::InsertBatch(msg, replay);
  }
#elif SOFTARM_FUZZ_MESSAGE == 2
  const nn::Mlp actor = nn::MlpFromValidatedProto(msg.actor());
  (void)actor.input_size();
#elif SOFTARM_FUZZ_MESSAGE == 6
  if (msg.found()) (void)nn::MlpFromValidatedProto(msg.policy().actor());
#endif
  return 0;
}
