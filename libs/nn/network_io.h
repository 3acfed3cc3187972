// Conversion between nn::Mlp and proto::Network (proto/network.proto).
//
// Contract: MlpToProto() then MlpFromProto() reproduces the network bit for bit.
// MlpFromProto() validates everything before building (known format_version, layer
// shapes chained from input_size, weight/bias/scale counts, known activations, every
// value finite, sizes below kMaxLayerWidth) and returns false with a message naming the
// first problem, leaving *out untouched. No I/O, no blocking.
#ifndef SOFTARM_LIBS_NN_NETWORK_IO_H_
#define SOFTARM_LIBS_NN_NETWORK_IO_H_

#include <string>

#include "libs/nn/mlp.h"
#include "proto/network.pb.h"

namespace softarm::nn {

// The proto::Network layout this code writes and the only one it reads.
inline constexpr unsigned kNetworkFormatVersion = 1;
// Bound on any layer width a file may declare, so a corrupt size cannot ask for
// gigabytes before the counts are checked.
inline constexpr unsigned kMaxLayerWidth = 1u << 16;

proto::Network MlpToProto(const Mlp& mlp);
bool MlpFromProto(const proto::Network& network, Mlp* out, std::string* error);

}  // namespace softarm::nn

#endif  // SOFTARM_LIBS_NN_NETWORK_IO_H_
