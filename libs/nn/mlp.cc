#include "libs/nn/mlp.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "libs/nn/gemm.h"

namespace softarm::nn {
namespace {

// Uniform in [-limit, limit) from the top 24 bits of one draw: the same sequence on
// every standard library, unlike std::uniform_real_distribution.
float UniformSymmetric(std::mt19937_64& rng, float limit) {
  const float u = static_cast<float>(rng() >> 40) * (1.0f / 16777216.0f);
  return (2.0f * u - 1.0f) * limit;
}

// z = act(W x + b), fused into the forward GEMM's store.
Epilogue BiasAndActivation(const float* bias, Activation act) {
  Epilogue ep;
  ep.bias = bias;
  switch (act) {
    case Activation::kIdentity:
      ep.op = EpilogueOp::kBias;
      break;
    case Activation::kRelu:
      ep.op = EpilogueOp::kBiasRelu;
      break;
    case Activation::kTanh:
      ep.op = EpilogueOp::kBiasTanh;
      break;
  }
  return ep;
}

// delta *= act'(z) in terms of the activation output a (rows x batch), fused into the
// input-gradient GEMM's store.
Epilogue Derivative(const float* a, int rows, Activation act) {
  Epilogue ep;
  ep.aux = a;
  ep.ld_aux = rows;
  switch (act) {
    case Activation::kIdentity:
      ep.op = EpilogueOp::kNone;
      break;
    case Activation::kRelu:
      ep.op = EpilogueOp::kReluGrad;
      break;
    case Activation::kTanh:
      ep.op = EpilogueOp::kTanhGrad;
      break;
  }
  return ep;
}

// delta *= act'(z) written in terms of the activation output a, which is all we keep.
void MultiplyByDerivative(float* delta, const float* a, std::size_t n, Activation act) {
  switch (act) {
    case Activation::kIdentity:
      break;
    case Activation::kRelu:
      for (std::size_t i = 0; i < n; ++i) delta[i] = a[i] > 0.0f ? delta[i] : 0.0f;
      break;
    case Activation::kTanh:
      for (std::size_t i = 0; i < n; ++i) delta[i] *= 1.0f - a[i] * a[i];
      break;
  }
}

}  // namespace

MlpWorkspace::MlpWorkspace(const Mlp& mlp, int max_batch, Precision precision)
    : max_batch_(max_batch), precision_(precision) {
  if (max_batch <= 0) throw std::invalid_argument("MlpWorkspace: max_batch must be > 0");
  const auto cols = static_cast<std::size_t>(max_batch) * (mlp.anchored() ? 2 : 1);
  if (mlp.anchored()) {
    anchored_input_.assign(static_cast<std::size_t>(mlp.input_size()) * cols, 0.0f);
    anchored_output_.assign(static_cast<std::size_t>(mlp.output_size()) * cols / 2, 0.0f);
  }
  activations_.resize(static_cast<std::size_t>(mlp.num_layers()));
  for (int i = 0; i < mlp.num_layers(); ++i) {
    activations_[static_cast<std::size_t>(i)].assign(
        static_cast<std::size_t>(mlp.layer(i).outputs) * cols, 0.0f);
  }
  if (mlp.has_output_scaling()) {
    scaled_output_.assign(static_cast<std::size_t>(mlp.output_size()) * cols, 0.0f);
  }
  const std::size_t width = static_cast<std::size_t>(std::max(mlp.max_width(), mlp.input_size()));
  delta_a_.assign(width * cols, 0.0f);
  delta_b_.assign(width * cols, 0.0f);
}

Mlp::Mlp(const MlpSpec& spec) {
  std::vector<LayerDef> layers;
  int width = spec.input_size;
  for (int h : spec.hidden) {
    layers.push_back({width, h, spec.hidden_activation});
    width = h;
  }
  layers.push_back({width, spec.output_size, spec.output_activation});
  *this = Mlp(spec.input_size, std::move(layers), spec.output_scale, spec.output_bias,
              spec.anchor_keep);
}

Mlp::Mlp(int input_size, std::vector<LayerDef> layers, std::vector<float> output_scale,
         std::vector<float> output_bias, std::vector<float> anchor_keep)
    : input_size_(input_size),
      output_scale_(std::move(output_scale)),
      output_bias_(std::move(output_bias)),
      anchor_keep_(std::move(anchor_keep)) {
  if (input_size <= 0) throw std::invalid_argument("Mlp: input_size must be > 0");
  if (layers.empty()) throw std::invalid_argument("Mlp: needs at least one layer");
  std::size_t offset = 0;
  int width = input_size;
  for (std::size_t i = 0; i < layers.size(); ++i) {
    const LayerDef& def = layers[i];
    if (def.inputs != width || def.outputs <= 0) {
      throw std::invalid_argument("Mlp: layer " + std::to_string(i) + " has shape " +
                                  std::to_string(def.outputs) + "x" + std::to_string(def.inputs) +
                                  ", expected inputs " + std::to_string(width) +
                                  " and outputs > 0");
    }
    LayerLayout layout;
    layout.inputs = def.inputs;
    layout.outputs = def.outputs;
    layout.activation = def.activation;
    layout.weight_offset = offset;
    offset += static_cast<std::size_t>(def.inputs) * static_cast<std::size_t>(def.outputs);
    layout.bias_offset = offset;
    offset += static_cast<std::size_t>(def.outputs);
    layers_.push_back(layout);
    max_width_ = std::max(max_width_, def.outputs);
    width = def.outputs;
  }
  const auto outputs = static_cast<std::size_t>(width);
  if (output_scale_.empty() != output_bias_.empty()) {
    // One without the other is allowed and means the missing one is identity.
    if (output_scale_.empty()) output_scale_.assign(outputs, 1.0f);
    if (output_bias_.empty()) output_bias_.assign(outputs, 0.0f);
  }
  if (!output_scale_.empty() &&
      (output_scale_.size() != outputs || output_bias_.size() != outputs)) {
    throw std::invalid_argument("Mlp: output scale/bias need " + std::to_string(outputs) +
                                " values each");
  }
  if (!anchor_keep_.empty()) {
    if (anchor_keep_.size() != static_cast<std::size_t>(input_size)) {
      throw std::invalid_argument("Mlp: anchor_keep needs " + std::to_string(input_size) +
                                  " values");
    }
    for (float k : anchor_keep_) {
      if (k != 0.0f && k != 1.0f) throw std::invalid_argument("Mlp: anchor_keep values are 0 or 1");
    }
  }
  params_.assign(offset, 0.0f);
}

void Mlp::Initialize(std::mt19937_64& rng, float final_layer_range) {
  for (std::size_t l = 0; l < layers_.size(); ++l) {
    const LayerLayout& layer = layers_[l];
    const bool last = l + 1 == layers_.size();
    const float limit = last && final_layer_range > 0.0f
                            ? final_layer_range
                            : std::sqrt(6.0f / static_cast<float>(layer.inputs + layer.outputs));
    const std::size_t n =
        static_cast<std::size_t>(layer.inputs) * static_cast<std::size_t>(layer.outputs);
    for (std::size_t i = 0; i < n; ++i) {
      params_[layer.weight_offset + i] = UniformSymmetric(rng, limit);
    }
    std::fill_n(params_.begin() + static_cast<std::ptrdiff_t>(layer.bias_offset), layer.outputs,
                0.0f);
  }
}

ConstMatrixView Mlp::Forward(ConstMatrixView input, MlpWorkspace* ws) const {
  const int batch = static_cast<int>(input.cols());
  assert(input.rows() == input_size_);
  assert(batch <= ws->max_batch_ && ws->activations_.size() == layers_.size());
  assert(!anchored() || !ws->anchored_input_.empty());
  ws->batch_ = batch;
  const float* x = input.data();
  int cols = batch;
  if (anchored()) {
    // The samples, then their anchors: one pass over 2 batch columns shares the GEMMs.
    float* stacked = ws->anchored_input_.data();
    const std::size_t n = static_cast<std::size_t>(input_size_) * static_cast<std::size_t>(batch);
    std::copy_n(x, n, stacked);
    for (int j = 0; j < batch; ++j) {
      const float* src = x + static_cast<std::ptrdiff_t>(j) * input_size_;
      float* dst = stacked + n + static_cast<std::ptrdiff_t>(j) * input_size_;
      for (int i = 0; i < input_size_; ++i) dst[i] = src[i] * anchor_keep_[i];
    }
    x = stacked;
    cols = 2 * batch;
  }
  ws->columns_ = cols;
  ws->input_ = x;
  for (std::size_t l = 0; l < layers_.size(); ++l) {
    const LayerLayout& layer = layers_[l];
    const bool last = l + 1 == layers_.size();
    float* z = ws->activations_[l].data();
    // An anchored output layer's bias cancels in z(x) - z(anchor); its activation comes
    // after the difference.
    const Epilogue epilogue =
        last && anchored()
            ? Epilogue{}
            : BiasAndActivation(params_.data() + layer.bias_offset, layer.activation);
    GemmEx(Trans::kNo, Trans::kNo, layer.outputs, cols, layer.inputs, 1.0f,
           params_.data() + layer.weight_offset, layer.outputs, x, layer.inputs, 0.0f, z,
           layer.outputs, epilogue, ws->precision_);
    x = z;
  }
  const int out = output_size();
  if (anchored()) {
    float* a = ws->anchored_output_.data();
    const std::size_t n = static_cast<std::size_t>(out) * static_cast<std::size_t>(batch);
    for (std::size_t i = 0; i < n; ++i) a[i] = x[i] - x[n + i];
    for (int j = 0; j < batch; ++j) {
      float* col = a + static_cast<std::ptrdiff_t>(j) * out;
      switch (layers_.back().activation) {
        case Activation::kIdentity:
          break;
        case Activation::kRelu:
          for (int i = 0; i < out; ++i) col[i] = std::max(col[i], 0.0f);
          break;
        case Activation::kTanh:
          for (int i = 0; i < out; ++i) col[i] = std::tanh(col[i]);
          break;
      }
    }
    x = a;
  }
  if (!has_output_scaling()) return ConstMatrixView(x, out, batch);
  float* y = ws->scaled_output_.data();
  for (int j = 0; j < batch; ++j) {
    const float* xc = x + static_cast<std::ptrdiff_t>(j) * out;
    float* yc = y + static_cast<std::ptrdiff_t>(j) * out;
    for (int i = 0; i < out; ++i) yc[i] = output_scale_[i] * xc[i] + output_bias_[i];
  }
  return ConstMatrixView(y, out, batch);
}

void Mlp::Backward(ConstMatrixView output_grad, MlpWorkspace* ws, float* param_grads,
                   const InputGradient& input_grad) const {
  const int batch = ws->batch_;
  const int cols = ws->columns_;
  const int out = output_size();
  assert(output_grad.rows() == out && output_grad.cols() == batch);
  assert(input_grad.out == nullptr ||
         (0 <= input_grad.row_begin && input_grad.row_begin < input_grad.row_end &&
          input_grad.row_end <= input_size_));
  float* delta = ws->delta_a_.data();
  float* spare = ws->delta_b_.data();
  const std::size_t out_n = static_cast<std::size_t>(out) * static_cast<std::size_t>(batch);
  if (has_output_scaling()) {
    for (int j = 0; j < batch; ++j) {
      for (int i = 0; i < out; ++i) {
        delta[static_cast<std::size_t>(j) * out + i] = output_grad(i, j) * output_scale_[i];
      }
    }
  } else {
    std::copy_n(output_grad.data(), out_n, delta);
  }
  if (anchored()) {
    // d/dz(x) = delta, d/dz(anchor) = -delta.
    MultiplyByDerivative(delta, ws->anchored_output_.data(), out_n, layers_.back().activation);
    for (std::size_t i = 0; i < out_n; ++i) delta[out_n + i] = -delta[i];
  } else {
    MultiplyByDerivative(delta, ws->activations_.back().data(), out_n, layers_.back().activation);
  }

  for (int l = num_layers() - 1; l >= 0; --l) {
    const LayerLayout& layer = layers_[static_cast<std::size_t>(l)];
    const float* x = l == 0 ? ws->input_ : ws->activations_[static_cast<std::size_t>(l - 1)].data();
    if (param_grads != nullptr) {
      GemmEx(Trans::kNo, Trans::kYes, layer.outputs, layer.inputs, cols, 1.0f, delta, layer.outputs,
             x, layer.inputs, 0.0f, param_grads + layer.weight_offset, layer.outputs, Epilogue{},
             ws->precision_);
      float* db = param_grads + layer.bias_offset;
      std::fill_n(db, layer.outputs, 0.0f);
      for (int j = 0; j < cols; ++j) {
        const float* col = delta + static_cast<std::ptrdiff_t>(j) * layer.outputs;
        for (int i = 0; i < layer.outputs; ++i) db[i] += col[i];
      }
    }
    const float* w = params_.data() + layer.weight_offset;
    if (l > 0) {
      GemmEx(Trans::kYes, Trans::kNo, layer.inputs, cols, layer.outputs, 1.0f, w, layer.outputs,
             delta, layer.outputs, 0.0f, spare, layer.inputs,
             Derivative(x, layer.inputs, layers_[static_cast<std::size_t>(l - 1)].activation),
             ws->precision_);
      std::swap(delta, spare);
    } else if (input_grad.out != nullptr) {
      const int rows = input_grad.row_end - input_grad.row_begin;
      // Columns row_begin.. of W (outputs x inputs, column-major) are contiguous, so the
      // wanted rows of W^T delta are one smaller GEMM.
      float* target = anchored() ? spare : input_grad.out;
      GemmEx(Trans::kYes, Trans::kNo, rows, cols, layer.outputs, 1.0f,
             w + static_cast<std::ptrdiff_t>(input_grad.row_begin) * layer.outputs, layer.outputs,
             delta, layer.outputs, 0.0f, target, rows, Epilogue{}, ws->precision_);
      if (anchored()) {
        // dL/dx = the sample's part + keep * the anchor's part.
        const std::size_t n = static_cast<std::size_t>(rows) * static_cast<std::size_t>(batch);
        for (int j = 0; j < batch; ++j) {
          for (int i = 0; i < rows; ++i) {
            const std::size_t k = static_cast<std::size_t>(j) * rows + i;
            input_grad.out[k] = spare[k] + anchor_keep_[input_grad.row_begin + i] * spare[n + k];
          }
        }
      }
    }
  }
}

void Mlp::SwapParams(std::vector<float>& other) {
  if (other.size() != params_.size()) {
    throw std::invalid_argument("Mlp::SwapParams: size mismatch");
  }
  params_.swap(other);
}

bool Mlp::SameArchitecture(const Mlp& other) const {
  if (input_size_ != other.input_size_ || layers_.size() != other.layers_.size() ||
      output_scale_.size() != other.output_scale_.size() || anchor_keep_ != other.anchor_keep_) {
    return false;
  }
  for (std::size_t i = 0; i < layers_.size(); ++i) {
    if (layers_[i].inputs != other.layers_[i].inputs ||
        layers_[i].outputs != other.layers_[i].outputs ||
        layers_[i].activation != other.layers_[i].activation) {
      return false;
    }
  }
  return true;
}

}  // namespace softarm::nn
