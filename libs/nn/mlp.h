// Dense multilayer perceptron in float32 with minibatch forward and backward passes.
//
// Contract: an Mlp owns its parameters in ONE contiguous vector (every layer's weights,
// column-major outputs x inputs, then its biases) so that optimizers, target updates,
// norms and finiteness checks are flat loops over params(). Matrices are column-major
// with one column per sample. Forward() and Backward() never allocate: they work in a
// caller-owned MlpWorkspace sized for a maximum batch at construction. Forward() keeps a
// pointer to its input for Backward(); the input must stay alive and unchanged until
// then. Constructors throw std::invalid_argument on inconsistent shapes; the passes check
// shapes with assert only (a wrong batch is a programming error). Not thread-safe per
// workspace; one Mlp may be used by many threads read-only, each with its own workspace.
// The passes run on nn::GemmEx() with the bias + activation of each layer (forward) and
// each activation's derivative (backward) fused into the GEMM's epilogue; the
// workspace's precision (fp32, or bf16 GEMM inputs with fp32 accumulation) applies to
// every GEMM of the passes run on it. Parameters, activations and gradients stay fp32.
#ifndef SOFTARM_LIBS_NN_MLP_H_
#define SOFTARM_LIBS_NN_MLP_H_

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <random>
#include <span>
#include <vector>

#include "libs/nn/gemm.h"

namespace softarm::nn {

enum class Activation { kIdentity, kRelu, kTanh };

using ConstMatrixView = Eigen::Map<const Eigen::MatrixXf>;
using MatrixView = Eigen::Map<Eigen::MatrixXf>;

inline ConstMatrixView View(const Eigen::MatrixXf& m) {
  return ConstMatrixView(m.data(), m.rows(), m.cols());
}
inline MatrixView MutableView(Eigen::MatrixXf& m) {
  return MatrixView(m.data(), m.rows(), m.cols());
}

// One affine layer y = activation(W x + b).
struct LayerDef {
  // Width of the layer's input (the previous layer's outputs, or the network input).
  int inputs = 0;
  // Number of units.
  int outputs = 0;
  // Applied element-wise after W x + b.
  Activation activation = Activation::kIdentity;
};

// The shape of a network in the form the DDPG presets speak.
struct MlpSpec {
  // Rows of the input matrix (e.g. 9 for the actor, 15 for the critic).
  int input_size = 0;
  // Widths of the hidden layers, input side first; may be empty (a linear model).
  std::vector<int> hidden;
  // Rows of the output matrix.
  int output_size = 0;
  // Activation of every hidden layer; ReLU as in the paper.
  Activation hidden_activation = Activation::kRelu;
  // Activation of the output layer: tanh for the actor, identity for the critic.
  Activation output_activation = Activation::kIdentity;
  // Element-wise y = scale * y + bias after the output activation, one value per output
  // (MATLAB's scalingLayer); empty means identity. Lets the actor map tanh to any range.
  std::vector<float> output_scale;
  // The offset of that scaling, one value per output; empty means zero.
  std::vector<float> output_bias;
  // Zero-anchored output (see Mlp::anchor_keep()); empty means a plain network.
  std::vector<float> anchor_keep;
};

// Where one layer's parameters live inside Mlp::params().
struct LayerLayout {
  int inputs = 0;
  int outputs = 0;
  Activation activation = Activation::kIdentity;
  std::size_t weight_offset = 0;  // outputs * inputs floats, column-major
  std::size_t bias_offset = 0;    // outputs floats
};

class Mlp;

// Scratch memory for one pass pair (Forward then Backward) at up to max_batch samples.
class MlpWorkspace {
 public:
  MlpWorkspace() = default;
  MlpWorkspace(const Mlp& mlp, int max_batch, Precision precision = Precision::kFp32);

  int max_batch() const { return max_batch_; }
  // Input precision of the GEMMs of the passes run on this workspace.
  Precision precision() const { return precision_; }
  // Batch of the last Forward().
  int batch() const { return batch_; }

 private:
  friend class Mlp;
  int max_batch_ = 0;
  int batch_ = 0;
  // Columns the layers ran on: batch_, or 2 batch_ for an anchored network (the samples
  // and then their anchors).
  int columns_ = 0;
  Precision precision_ = Precision::kFp32;
  const float* input_ = nullptr;
  // Anchored networks: [input | input * keep], input_size x 2 max_batch.
  std::vector<float> anchored_input_;
  // Anchored networks: act(z(x) - z(anchor)) before output scaling, outputs x max_batch.
  std::vector<float> anchored_output_;
  // Post-activation outputs of each layer (before output scaling), outputs x max_batch.
  std::vector<std::vector<float>> activations_;
  // The scaled network output when the network has an output scaling, else unused.
  std::vector<float> scaled_output_;
  // Ping-pong buffers for dL/dZ while walking back, max width x max_batch.
  std::vector<float> delta_a_;
  std::vector<float> delta_b_;
};

// What Backward() should return besides (or instead of) parameter gradients.
struct InputGradient {
  // Rows [row_begin, row_end) of dL/dinput; the critic's actor step asks only for the
  // action rows of its concat(state, action) input, which saves the state rows' work.
  int row_begin = 0;
  int row_end = 0;
  // (row_end - row_begin) x batch, column-major, contiguous. Null: not wanted.
  float* out = nullptr;
};

class Mlp {
 public:
  Mlp() = default;
  explicit Mlp(const MlpSpec& spec);
  Mlp(int input_size, std::vector<LayerDef> layers, std::vector<float> output_scale = {},
      std::vector<float> output_bias = {}, std::vector<float> anchor_keep = {});

  // Glorot-uniform weights (MATLAB's default for fullyConnectedLayer), zero biases; the
  // output layer instead draws from U(-final_layer_range, final_layer_range) when that is
  // positive, as DDPG's paper does so that initial actions and Q values start near zero.
  void Initialize(std::mt19937_64& rng, float final_layer_range);

  // Runs the network on input (input_size x batch, batch <= ws->max_batch()) and returns
  // the output (output_size x batch), which lives in the workspace until its next use.
  ConstMatrixView Forward(ConstMatrixView input, MlpWorkspace* ws) const;

  // Back-propagates dL/doutput (output_size x ws->batch()) through the last Forward() on
  // ws. Writes dL/dparams (num_params() floats, overwritten, same layout as params()) when
  // param_grads is non-null, and the requested rows of dL/dinput when input_grad.out is
  // non-null. Skipping param_grads skips every weight-gradient GEMM.
  void Backward(ConstMatrixView output_grad, MlpWorkspace* ws, float* param_grads,
                const InputGradient& input_grad = {}) const;

  int input_size() const { return input_size_; }
  int output_size() const { return layers_.empty() ? 0 : layers_.back().outputs; }
  int num_layers() const { return static_cast<int>(layers_.size()); }
  const LayerLayout& layer(int i) const { return layers_[static_cast<std::size_t>(i)]; }
  // Widest layer output, which sizes the workspace's delta buffers.
  int max_width() const { return max_width_; }

  std::size_t num_params() const { return params_.size(); }
  std::span<const float> params() const { return params_; }
  std::span<float> mutable_params() { return params_; }
  const float* weights(int i) const { return params_.data() + layer(i).weight_offset; }
  const float* biases(int i) const { return params_.data() + layer(i).bias_offset; }

  const std::vector<float>& output_scale() const { return output_scale_; }
  const std::vector<float>& output_bias() const { return output_bias_; }
  bool has_output_scaling() const { return !output_scale_.empty(); }

  // A zero-anchored network computes, per sample x,
  //   y = scale * act(z(x) - z(x * keep)) + bias
  // where z is the output layer's pre-activation and keep (one 0/1 value per input row)
  // says which inputs the anchor keeps. With keep zeroing the inputs that vanish at rest
  // (an actor's error, previous action and target velocity), the output is exactly `bias`
  // at rest whatever the weights: a converged arm has no steady-state bias. Costs two
  // passes per sample. Empty: a plain network.
  const std::vector<float>& anchor_keep() const { return anchor_keep_; }
  bool anchored() const { return !anchor_keep_.empty(); }

  // Exchanges the parameter vector with `other` (same size required) in O(1); the
  // learner stages a step in a spare vector and swaps it in only when it is finite.
  void SwapParams(std::vector<float>& other);

  // True when the two networks have the same layer shapes, activations and scaling
  // sizes (parameters may differ).
  bool SameArchitecture(const Mlp& other) const;

 private:
  int input_size_ = 0;
  int max_width_ = 0;
  std::vector<LayerLayout> layers_;
  std::vector<float> params_;
  std::vector<float> output_scale_;
  std::vector<float> output_bias_;
  std::vector<float> anchor_keep_;
};

}  // namespace softarm::nn

#endif  // SOFTARM_LIBS_NN_MLP_H_
