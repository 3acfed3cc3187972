#include "libs/nn/network_codec.h"

#include <algorithm>
#include <cstddef>
#include <utility>
#include <vector>

#include "libs/wire/limits.h"
#include "libs/wire/weights.h"

namespace softarm::nn {
namespace {

proto::Activation ToProto(Activation a) {
  switch (a) {
    case Activation::kIdentity:
      return proto::ACTIVATION_IDENTITY;
    case Activation::kRelu:
      return proto::ACTIVATION_RELU;
    case Activation::kTanh:
      return proto::ACTIVATION_TANH;
  }
  return proto::ACTIVATION_UNSPECIFIED;
}

// Only called on validated networks, whose activations are known.
Activation FromProto(proto::Activation a) {
  switch (a) {
    case proto::ACTIVATION_RELU:
      return Activation::kRelu;
    case proto::ACTIVATION_TANH:
      return Activation::kTanh;
    default:
      return Activation::kIdentity;
  }
}

}  // namespace

proto::Network MlpToProto(const Mlp& mlp) {
  proto::Network network;
  network.set_format_version(wire::kNetworkFormatVersion);
  network.set_input_size(static_cast<unsigned>(mlp.input_size()));
  for (int i = 0; i < mlp.num_layers(); ++i) {
    const LayerLayout& layout = mlp.layer(i);
    proto::DenseLayer* layer = network.add_layers();
    layer->set_inputs(static_cast<unsigned>(layout.inputs));
    layer->set_outputs(static_cast<unsigned>(layout.outputs));
    layer->set_activation(ToProto(layout.activation));
    const float* w = mlp.weights(i);
    layer->mutable_weights()->Add(w,
                                  w + static_cast<std::ptrdiff_t>(layout.inputs) * layout.outputs);
    const float* b = mlp.biases(i);
    layer->mutable_biases()->Add(b, b + layout.outputs);
  }
  network.mutable_output_scale()->Add(mlp.output_scale().begin(), mlp.output_scale().end());
  network.mutable_output_bias()->Add(mlp.output_bias().begin(), mlp.output_bias().end());
  if (mlp.anchored()) {
    network.set_format_version(wire::kAnchoredNetworkFormatVersion);
    network.mutable_anchor_keep()->Add(mlp.anchor_keep().begin(), mlp.anchor_keep().end());
  }
  return network;
}

util::Result<Mlp> MlpFromProto(const proto::Network& network) {
  if (util::Status valid = wire::ValidateNetwork(network).ToStatus(); !valid.ok()) {
    return std::move(valid).error().WithContext("invalid network");
  }
  return MlpFromValidatedProto(network);
}

Mlp MlpFromValidatedProto(const proto::Network& network) {
  std::vector<LayerDef> defs;
  defs.reserve(static_cast<std::size_t>(network.layers_size()));
  for (const proto::DenseLayer& layer : network.layers()) {
    defs.push_back({static_cast<int>(layer.inputs()), static_cast<int>(layer.outputs()),
                    FromProto(layer.activation())});
  }
  Mlp mlp(static_cast<int>(network.input_size()), std::move(defs),
          std::vector<float>(network.output_scale().begin(), network.output_scale().end()),
          std::vector<float>(network.output_bias().begin(), network.output_bias().end()),
          std::vector<float>(network.anchor_keep().begin(), network.anchor_keep().end()));
  std::span<float> params = mlp.mutable_params();
  for (int i = 0; i < network.layers_size(); ++i) {
    const proto::DenseLayer& layer = network.layers(i);
    std::copy(layer.weights().begin(), layer.weights().end(),
              params.begin() + static_cast<std::ptrdiff_t>(mlp.layer(i).weight_offset));
    std::copy(layer.biases().begin(), layer.biases().end(),
              params.begin() + static_cast<std::ptrdiff_t>(mlp.layer(i).bias_offset));
  }
  return mlp;
}

}  // namespace softarm::nn
