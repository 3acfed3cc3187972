#include "libs/nn/network_io.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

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

bool FromProto(proto::Activation a, Activation* out) {
  switch (a) {
    case proto::ACTIVATION_IDENTITY:
      *out = Activation::kIdentity;
      return true;
    case proto::ACTIVATION_RELU:
      *out = Activation::kRelu;
      return true;
    case proto::ACTIVATION_TANH:
      *out = Activation::kTanh;
      return true;
    default:
      return false;
  }
}

template <typename Repeated>
bool AllFinite(const Repeated& values) {
  return std::all_of(values.begin(), values.end(), [](float x) { return std::isfinite(x); });
}

}  // namespace

proto::Network MlpToProto(const Mlp& mlp) {
  proto::Network network;
  network.set_format_version(kNetworkFormatVersion);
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
  return network;
}

bool MlpFromProto(const proto::Network& network, Mlp* out, std::string* error) {
  auto fail = [error](std::string message) {
    *error = "invalid network: " + std::move(message);
    return false;
  };
  if (network.format_version() != kNetworkFormatVersion) {
    return fail("format_version " + std::to_string(network.format_version()) +
                " is not known (this build reads " + std::to_string(kNetworkFormatVersion) + ")");
  }
  if (network.input_size() == 0 || network.input_size() > kMaxLayerWidth) {
    return fail("input_size " + std::to_string(network.input_size()) + " out of range");
  }
  if (network.layers_size() == 0) return fail("no layers");
  std::vector<LayerDef> defs;
  unsigned width = network.input_size();
  for (int i = 0; i < network.layers_size(); ++i) {
    const proto::DenseLayer& layer = network.layers(i);
    const std::string name = "layer " + std::to_string(i) + ": ";
    if (layer.inputs() != width) {
      return fail(name + "inputs " + std::to_string(layer.inputs()) + " != previous width " +
                  std::to_string(width));
    }
    if (layer.outputs() == 0 || layer.outputs() > kMaxLayerWidth) {
      return fail(name + "outputs " + std::to_string(layer.outputs()) + " out of range");
    }
    const std::size_t weights = static_cast<std::size_t>(layer.inputs()) * layer.outputs();
    if (static_cast<std::size_t>(layer.weights_size()) != weights) {
      return fail(name + std::to_string(layer.weights_size()) + " weights, expected " +
                  std::to_string(weights));
    }
    if (layer.biases_size() != static_cast<int>(layer.outputs())) {
      return fail(name + std::to_string(layer.biases_size()) + " biases, expected " +
                  std::to_string(layer.outputs()));
    }
    Activation activation;
    if (!FromProto(layer.activation(), &activation)) {
      return fail(name + "unknown activation " + std::to_string(layer.activation()));
    }
    if (!AllFinite(layer.weights()) || !AllFinite(layer.biases())) {
      return fail(name + "non-finite weight or bias");
    }
    defs.push_back(
        {static_cast<int>(layer.inputs()), static_cast<int>(layer.outputs()), activation});
    width = layer.outputs();
  }
  const bool scaled = network.output_scale_size() > 0 || network.output_bias_size() > 0;
  if (scaled && (network.output_scale_size() != static_cast<int>(width) ||
                 network.output_bias_size() != static_cast<int>(width))) {
    return fail("output scale/bias have " + std::to_string(network.output_scale_size()) + "/" +
                std::to_string(network.output_bias_size()) + " values, expected " +
                std::to_string(width));
  }
  if (!AllFinite(network.output_scale()) || !AllFinite(network.output_bias())) {
    return fail("non-finite output scale or bias");
  }
  Mlp mlp(static_cast<int>(network.input_size()), std::move(defs),
          std::vector<float>(network.output_scale().begin(), network.output_scale().end()),
          std::vector<float>(network.output_bias().begin(), network.output_bias().end()));
  std::span<float> params = mlp.mutable_params();
  for (int i = 0; i < network.layers_size(); ++i) {
    const proto::DenseLayer& layer = network.layers(i);
    std::copy(layer.weights().begin(), layer.weights().end(),
              params.begin() + static_cast<std::ptrdiff_t>(mlp.layer(i).weight_offset));
    std::copy(layer.biases().begin(), layer.biases().end(),
              params.begin() + static_cast<std::ptrdiff_t>(mlp.layer(i).bias_offset));
  }
  *out = std::move(mlp);
  return true;
}

}  // namespace softarm::nn
