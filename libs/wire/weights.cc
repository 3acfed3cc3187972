#include "libs/wire/weights.h"

#include <cstddef>
#include <string>

#include "libs/wire/checks.h"

namespace softarm::wire {
namespace {

using internal::AllFinite;

bool KnownActivation(int activation) {
  return activation == proto::ACTIVATION_IDENTITY || activation == proto::ACTIVATION_RELU ||
         activation == proto::ACTIVATION_TANH;
}

}  // namespace

Verdict ValidateNetwork(const proto::Network& network, const Limits& limits) {
  auto shape = [](std::string detail) {
    return Verdict::Reject(RejectReason::kBadShape, std::move(detail));
  };
  if (network.format_version() != kNetworkFormatVersion &&
      network.format_version() != kAnchoredNetworkFormatVersion) {
    return Verdict::Reject(RejectReason::kBadSchemaVersion,
                           "network format_version " + std::to_string(network.format_version()) +
                               " is not known (this build reads " +
                               std::to_string(kNetworkFormatVersion) + " and " +
                               std::to_string(kAnchoredNetworkFormatVersion) + ")");
  }
  const bool anchored = network.format_version() == kAnchoredNetworkFormatVersion;
  if (anchored != (network.anchor_keep_size() > 0)) {
    return shape(anchored ? "network format_version 2 needs anchor_keep"
                          : "network anchor_keep needs format_version 2");
  }
  if (anchored) {
    if (static_cast<std::uint32_t>(network.anchor_keep_size()) != network.input_size()) {
      return shape("network anchor_keep has " + std::to_string(network.anchor_keep_size()) +
                   " values, expected input_size " + std::to_string(network.input_size()));
    }
    for (float k : network.anchor_keep()) {
      if (k != 0.0f && k != 1.0f) return shape("network anchor_keep values must be 0 or 1");
    }
  }
  if (network.input_size() == 0 || network.input_size() > limits.max_layer_width) {
    return shape("network input_size " + std::to_string(network.input_size()) +
                 " out of range (1.." + std::to_string(limits.max_layer_width) + ")");
  }
  if (network.layers_size() == 0 ||
      static_cast<std::uint32_t>(network.layers_size()) > limits.max_layers) {
    return shape("network has " + std::to_string(network.layers_size()) + " layers (1.." +
                 std::to_string(limits.max_layers) + ")");
  }
  std::uint32_t width = network.input_size();
  for (int i = 0; i < network.layers_size(); ++i) {
    const proto::DenseLayer& layer = network.layers(i);
    const std::string where = "layer " + std::to_string(i) + ": ";
    if (layer.inputs() != width) {
      return shape(where + "inputs " + std::to_string(layer.inputs()) + " != previous width " +
                   std::to_string(width));
    }
    if (layer.outputs() == 0 || layer.outputs() > limits.max_layer_width) {
      return shape(where + "outputs " + std::to_string(layer.outputs()) + " out of range (1.." +
                   std::to_string(limits.max_layer_width) + ")");
    }
    const std::size_t weights = std::size_t{layer.inputs()} * layer.outputs();
    if (static_cast<std::size_t>(layer.weights_size()) != weights) {
      return shape(where + std::to_string(layer.weights_size()) + " weights, expected " +
                   std::to_string(weights));
    }
    if (static_cast<std::uint32_t>(layer.biases_size()) != layer.outputs()) {
      return shape(where + std::to_string(layer.biases_size()) + " biases, expected " +
                   std::to_string(layer.outputs()));
    }
    if (!KnownActivation(layer.activation())) {
      return shape(where + "unknown activation " + std::to_string(layer.activation()));
    }
    if (!AllFinite(layer.weights()) || !AllFinite(layer.biases())) {
      return Verdict::Reject(RejectReason::kNonFinite, where + "non-finite weight or bias");
    }
    width = layer.outputs();
  }
  // The scaling is all or nothing: an nn::Mlp has either both vectors or neither.
  const bool scaled = network.output_scale_size() > 0 || network.output_bias_size() > 0;
  if (scaled && (static_cast<std::uint32_t>(network.output_scale_size()) != width ||
                 static_cast<std::uint32_t>(network.output_bias_size()) != width)) {
    return shape("output scale/bias have " + std::to_string(network.output_scale_size()) + "/" +
                 std::to_string(network.output_bias_size()) + " values, expected " +
                 std::to_string(width));
  }
  if (!AllFinite(network.output_scale()) || !AllFinite(network.output_bias())) {
    return Verdict::Reject(RejectReason::kNonFinite, "non-finite output scale or bias");
  }
  return Verdict::Ok();
}

Verdict ValidateActorWeights(const proto::ActorWeights& weights, const Limits& limits) {
  if (Verdict v = internal::CheckSchema(weights.schema_version()); !v.ok) return v;
  if (weights.version() == 0) return Verdict::Reject(RejectReason::kBadShape, "weights version 0");
  if (!weights.has_actor()) return Verdict::Reject(RejectReason::kBadShape, "no actor network");
  if (Verdict v = internal::CheckIdentity(weights.sender(), limits); !v.ok) return v;
  if (weights.previous_incarnation().size() > limits.max_identity_field_bytes) {
    return Verdict::Reject(RejectReason::kBadShape, "previous_incarnation too long");
  }
  if (static_cast<std::uint32_t>(weights.acks_size()) > limits.max_acks) {
    return Verdict::Reject(RejectReason::kBadShape,
                           "too many acks (" + std::to_string(weights.acks_size()) + ")");
  }
  for (const proto::WorkerAck& a : weights.acks()) {
    if (a.worker_id().empty() || a.worker_id().size() > limits.max_worker_id_bytes) {
      return Verdict::Reject(RejectReason::kBadShape, "ack without a valid worker id");
    }
  }
  return ValidateNetwork(weights.actor(), limits);
}

}  // namespace softarm::wire
