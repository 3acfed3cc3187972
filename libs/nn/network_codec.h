// nn::Mlp to and from proto::Network (proto/network.proto), the form networks take on
// the wire, in policy files and in checkpoints. Its own target (softarm::nn_codec), so
// that the network code itself knows no protobuf; what a network message must look
// like is libs/wire/weights.h.
//
// Contract: MlpToProto() then MlpFromProto() reproduces the network bit for bit, and
// MlpToProto() stamps wire::kNetworkFormatVersion, or wire::kAnchoredNetworkFormatVersion
// with the anchor mask for a zero-anchored network.
// - MlpFromProto() is for networks that did not pass a boundary check yet (files,
//   checkpoints): it runs wire::ValidateNetwork() with default Limits and fails with a
//   BadInput "invalid network: <detail>" on the first problem.
// - MlpFromValidatedProto() builds from a network that already passed
//   wire::ValidateNetwork(), e.g. inside an ActorWeights or PolicyReply delivered by a
//   transport Subscriber; it checks nothing (behaviour on an unvalidated network is
//   undefined).
// No I/O, no blocking, no throwing (except std::bad_alloc).
#ifndef SOFTARM_LIBS_NN_NETWORK_CODEC_H_
#define SOFTARM_LIBS_NN_NETWORK_CODEC_H_

#include <string>

#include "libs/nn/mlp.h"
#include "libs/util/result.h"
#include "proto/network.pb.h"

namespace softarm::nn {

proto::Network MlpToProto(const Mlp& mlp);
util::Result<Mlp> MlpFromProto(const proto::Network& network);
Mlp MlpFromValidatedProto(const proto::Network& network);

}  // namespace softarm::nn

#endif  // SOFTARM_LIBS_NN_NETWORK_CODEC_H_
