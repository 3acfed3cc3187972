// nn::Mlp to and from proto::Network (proto/network.proto), the form networks take on
// the wire, in policy files and in checkpoints.
//
// Contract: MlpToProto() then MlpFromProto() reproduces the network bit for bit, and
// MlpToProto() stamps kNetworkFormatVersion, or kAnchoredNetworkFormatVersion with the
// anchor mask for a zero-anchored network.
// - MlpFromProto() is for networks that did not pass a boundary check yet (files,
//   checkpoints): it runs ValidateNetwork() (weights.h) with default Limits and returns
//   false with "invalid network: <detail>" on the first problem, leaving *out untouched.
// - MlpFromValidatedProto() builds from a network that already passed ValidateNetwork(),
//   e.g. inside an ActorWeights or PolicyReply delivered by a transport Subscriber; it
//   checks nothing (behaviour on an unvalidated network is undefined).
// No I/O, no blocking, no throwing (except std::bad_alloc).
#ifndef SOFTARM_LIBS_WIRE_NETWORK_CODEC_H_
#define SOFTARM_LIBS_WIRE_NETWORK_CODEC_H_

#include <string>

#include "libs/nn/mlp.h"
#include "proto/network.pb.h"

namespace softarm::wire {

proto::Network MlpToProto(const nn::Mlp& mlp);
bool MlpFromProto(const proto::Network& network, nn::Mlp* out, std::string* error);
nn::Mlp MlpFromValidatedProto(const proto::Network& network);

}  // namespace softarm::wire

#endif  // SOFTARM_LIBS_WIRE_NETWORK_CODEC_H_
