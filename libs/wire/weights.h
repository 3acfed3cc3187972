// Networks (proto/network.proto) and the weights broadcast (proto/weights.proto): what a
// proto::Network and an ActorWeights must look like to be used. Conversion to and from
// nn::Mlp is libs/nn/network_codec.h.
//
// Contract: pure functions, never throw (except std::bad_alloc); the first problem
// found is the Verdict.
// - ValidateNetwork(): format_version 1 (plain) or 2 (anchor_keep, one 0/1 per input),
//   1..max_layers layers, input_size and every layer's outputs in 1..max_layer_width,
//   each layer's inputs equal to the previous width, inputs x outputs weights and
//   outputs biases, a known activation, output_scale and output_bias both absent or both
//   one per output, every value finite. A network that passes can be built into an
//   nn::Mlp without further checks (MlpFromValidatedProto).
// - ValidateActorWeights(): schema_version, version > 0, an actor that passes
//   ValidateNetwork, at most max_acks acks each with a worker id.
#ifndef SOFTARM_LIBS_WIRE_WEIGHTS_H_
#define SOFTARM_LIBS_WIRE_WEIGHTS_H_

#include "libs/wire/limits.h"
#include "libs/wire/verdict.h"
#include "proto/network.pb.h"
#include "proto/weights.pb.h"

namespace softarm::wire {

Verdict ValidateNetwork(const proto::Network& network, const Limits& limits = {});
Verdict ValidateActorWeights(const proto::ActorWeights& weights, const Limits& limits);

}  // namespace softarm::wire

#endif  // SOFTARM_LIBS_WIRE_WEIGHTS_H_
