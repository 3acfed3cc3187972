// Gradient checks of nn::Mlp against a double-precision reference differentiated by
// central finite differences, for every activation, the output scaling, both losses and
// the actor-through-critic chain the DDPG actor step uses.
#include "libs/nn/mlp.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "libs/nn/losses.h"

namespace softarm::nn {
namespace {

double Activate(Activation a, double v) {
  switch (a) {
    case Activation::kIdentity:
      return v;
    case Activation::kRelu:
      return std::max(v, 0.0);
    case Activation::kTanh:
      return std::tanh(v);
  }
  return v;
}

// The layers in double; the last one without its activation when `pre_activation`.
std::vector<double> ReferenceLayers(const Mlp& mlp, const std::vector<double>& params,
                                    const std::vector<double>& input, int batch,
                                    bool pre_activation) {
  std::vector<double> x = input;
  int width = mlp.input_size();
  for (int l = 0; l < mlp.num_layers(); ++l) {
    const LayerLayout& layer = mlp.layer(l);
    std::vector<double> z(static_cast<std::size_t>(layer.outputs) * batch);
    for (int j = 0; j < batch; ++j) {
      for (int o = 0; o < layer.outputs; ++o) {
        double sum = params[layer.bias_offset + o];
        for (int i = 0; i < layer.inputs; ++i) {
          sum += params[layer.weight_offset + static_cast<std::size_t>(i) * layer.outputs + o] *
                 x[static_cast<std::size_t>(j) * width + i];
        }
        if (!(pre_activation && l + 1 == mlp.num_layers())) sum = Activate(layer.activation, sum);
        z[static_cast<std::size_t>(j) * layer.outputs + o] = sum;
      }
    }
    x = std::move(z);
    width = layer.outputs;
  }
  return x;
}

// Forward pass in double over the same parameters, for finite differences; an anchored
// network written out as its definition: act(z(x) - z(x * keep)).
std::vector<double> ReferenceForward(const Mlp& mlp, const std::vector<double>& params,
                                     const std::vector<double>& input, int batch) {
  const int width = mlp.output_size();
  std::vector<double> x;
  if (!mlp.anchored()) {
    x = ReferenceLayers(mlp, params, input, batch, false);
  } else {
    std::vector<double> anchor = input;
    for (std::size_t i = 0; i < anchor.size(); ++i) {
      anchor[i] *= mlp.anchor_keep()[i % static_cast<std::size_t>(mlp.input_size())];
    }
    x = ReferenceLayers(mlp, params, input, batch, true);
    const std::vector<double> x0 = ReferenceLayers(mlp, params, anchor, batch, true);
    for (std::size_t i = 0; i < x.size(); ++i) {
      x[i] = Activate(mlp.layer(mlp.num_layers() - 1).activation, x[i] - x0[i]);
    }
  }
  if (mlp.has_output_scaling()) {
    for (int j = 0; j < batch; ++j) {
      for (int o = 0; o < width; ++o) {
        double& y = x[static_cast<std::size_t>(j) * width + o];
        y = mlp.output_scale()[o] * y + mlp.output_bias()[o];
      }
    }
  }
  return x;
}

std::vector<double> ToDouble(std::span<const float> v) { return {v.begin(), v.end()}; }

Eigen::MatrixXf RandomMatrix(int rows, int cols, std::mt19937_64& rng) {
  std::normal_distribution<float> normal;
  Eigen::MatrixXf m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = normal(rng);
  return m;
}

// Loss = sum_ij c_ij y_ij with fixed random c: its gradient dL/dy = c exercises every
// output independently.
struct LinearProbe {
  Eigen::MatrixXf c;
  double Eval(const std::vector<double>& y) const {
    double sum = 0.0;
    for (Eigen::Index i = 0; i < c.size(); ++i) sum += c.data()[i] * y[static_cast<std::size_t>(i)];
    return sum;
  }
};

void ExpectNear(double analytic, double numeric, const std::string& what) {
  const double tol = 2e-3 * std::max(1.0, std::abs(numeric));
  EXPECT_NEAR(analytic, numeric, tol) << what;
}

void CheckGradients(const MlpSpec& spec, int batch, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  Mlp mlp(spec);
  mlp.Initialize(rng, 0.0f);
  // Non-zero biases so that every bias gradient path is exercised.
  for (int l = 0; l < mlp.num_layers(); ++l) {
    for (int o = 0; o < mlp.layer(l).outputs; ++o) {
      mlp.mutable_params()[mlp.layer(l).bias_offset + o] = 0.1f * static_cast<float>(o % 5) - 0.15f;
    }
  }
  const Eigen::MatrixXf input = RandomMatrix(spec.input_size, batch, rng);
  const LinearProbe probe{RandomMatrix(spec.output_size, batch, rng)};

  MlpWorkspace ws(mlp, batch + 3);
  const ConstMatrixView y = mlp.Forward(View(input), &ws);
  const std::vector<double> params = ToDouble(mlp.params());
  const std::vector<double> in = ToDouble({input.data(), static_cast<std::size_t>(input.size())});
  const std::vector<double> ref = ReferenceForward(mlp, params, in, batch);
  for (Eigen::Index i = 0; i < y.size(); ++i) {
    ASSERT_NEAR(y.data()[i], ref[static_cast<std::size_t>(i)], 1e-4) << "forward output " << i;
  }

  std::vector<float> grads(mlp.num_params());
  const int row_begin = spec.input_size > 2 ? 1 : 0;
  const int rows = spec.input_size - row_begin;
  std::vector<float> input_grad(static_cast<std::size_t>(rows) * batch);
  mlp.Backward(View(probe.c), &ws, grads.data(),
               InputGradient{row_begin, spec.input_size, input_grad.data()});

  const double eps = 1e-6;
  for (std::size_t p = 0; p < params.size(); ++p) {
    std::vector<double> plus = params, minus = params;
    plus[p] += eps;
    minus[p] -= eps;
    const double numeric = (probe.Eval(ReferenceForward(mlp, plus, in, batch)) -
                            probe.Eval(ReferenceForward(mlp, minus, in, batch))) /
                           (2 * eps);
    ExpectNear(grads[p], numeric, "param " + std::to_string(p));
  }
  for (int j = 0; j < batch; ++j) {
    for (int r = 0; r < rows; ++r) {
      const std::size_t at = static_cast<std::size_t>(j) * spec.input_size + row_begin + r;
      std::vector<double> plus = in, minus = in;
      plus[at] += eps;
      minus[at] -= eps;
      const double numeric = (probe.Eval(ReferenceForward(mlp, params, plus, batch)) -
                              probe.Eval(ReferenceForward(mlp, params, minus, batch))) /
                             (2 * eps);
      ExpectNear(input_grad[static_cast<std::size_t>(j) * rows + r], numeric,
                 "input row " + std::to_string(row_begin + r) + " col " + std::to_string(j));
    }
  }
}

TEST(MlpTest, ReluHiddenIdentityOutputGradientMatchesFiniteDifferences) {
  CheckGradients({.input_size = 5, .hidden = {7, 6}, .output_size = 1}, 4, 1);
}

TEST(MlpTest, TanhOutputWithScalingGradientMatchesFiniteDifferences) {
  CheckGradients({.input_size = 4,
                  .hidden = {8, 5},
                  .output_size = 3,
                  .output_activation = Activation::kTanh,
                  .output_scale = {1.0f, 0.5f, 2.0f},
                  .output_bias = {0.0f, 0.25f, -1.0f}},
                 5, 2);
}

TEST(MlpTest, AnchoredTanhActorGradientMatchesFiniteDifferences) {
  CheckGradients({.input_size = 6,
                  .hidden = {7, 5},
                  .output_size = 3,
                  .output_activation = Activation::kTanh,
                  .output_scale = {1.0f, 0.5f, 2.0f},
                  .output_bias = {0.0f, 0.0f, 0.0f},
                  .anchor_keep = {0, 0, 1, 1, 0, 1}},
                 4, 7);
}

TEST(MlpTest, AnchoredLinearAndSingleLayerGradientsMatchFiniteDifferences) {
  CheckGradients({.input_size = 4, .hidden = {}, .output_size = 2, .anchor_keep = {1, 0, 0, 1}}, 3,
                 8);
  CheckGradients({.input_size = 4,
                  .hidden = {5},
                  .output_size = 2,
                  .hidden_activation = Activation::kTanh,
                  .anchor_keep = {0, 0, 0, 0}},
                 3, 9);
}

// The point of the anchor: at rest (every non-kept input zero) the output is exactly the
// output bias for any weights, and it moves away from it as soon as an input does.
TEST(MlpTest, AnchoredNetworkOutputsExactlyItsBiasAtRest) {
  std::mt19937_64 rng(11);
  Mlp mlp({.input_size = 5,
           .hidden = {16, 16},
           .output_size = 3,
           .output_activation = Activation::kTanh,
           .output_scale = {2.0f, 2.0f, 2.0f},
           .output_bias = {0.0f, 0.0f, 0.0f},
           .anchor_keep = {0, 0, 1, 1, 0}});
  mlp.Initialize(rng, 0.0f);
  for (float& p : mlp.mutable_params()) p += 0.3f;  // biases too: they must cancel
  Eigen::MatrixXf rest = RandomMatrix(5, 8, rng);
  rest.row(0).setZero();
  rest.row(1).setZero();
  rest.row(4).setZero();
  MlpWorkspace ws(mlp, 8);
  const ConstMatrixView y = mlp.Forward(View(rest), &ws);
  for (Eigen::Index i = 0; i < y.size(); ++i) EXPECT_EQ(y.data()[i], 0.0f) << i;
  Eigen::MatrixXf moved = rest;
  moved(0, 3) = 0.5f;
  const ConstMatrixView y2 = mlp.Forward(View(moved), &ws);
  EXPECT_GT(y2.col(3).cwiseAbs().maxCoeff(), 1e-4f);
  EXPECT_EQ(y2.col(2).cwiseAbs().maxCoeff(), 0.0f);

  Mlp plain({.input_size = 5, .hidden = {16, 16}, .output_size = 3});
  EXPECT_TRUE(mlp.anchored());
  EXPECT_FALSE(plain.anchored());
  EXPECT_THROW(Mlp({.input_size = 3, .output_size = 1, .anchor_keep = {1, 0}}),
               std::invalid_argument);
  EXPECT_THROW(Mlp({.input_size = 2, .output_size = 1, .anchor_keep = {1, 0.5f}}),
               std::invalid_argument);
}

TEST(MlpTest, TanhHiddenGradientMatchesFiniteDifferences) {
  CheckGradients({.input_size = 3,
                  .hidden = {6},
                  .output_size = 2,
                  .hidden_activation = Activation::kTanh,
                  .output_activation = Activation::kIdentity},
                 3, 3);
}

TEST(MlpTest, IdentityHiddenAndLinearModelGradientsMatchFiniteDifferences) {
  CheckGradients({.input_size = 4,
                  .hidden = {5},
                  .output_size = 2,
                  .hidden_activation = Activation::kIdentity},
                 3, 4);
  CheckGradients({.input_size = 4, .hidden = {}, .output_size = 2}, 3, 5);
}

TEST(MlpTest, WeightedMseLossGradientMatchesFiniteDifferences) {
  const std::vector<float> pred = {1.0f, -2.0f, 0.5f, 3.0f};
  const std::vector<float> target = {0.5f, -1.0f, 0.5f, -2.0f};
  const std::vector<float> weight = {1.0f, 0.25f, 0.7f, 0.1f};
  std::vector<float> grad(4);
  const float loss = WeightedMseLoss(pred.data(), target.data(), weight.data(), 4, grad.data());
  auto ref = [&](const std::vector<double>& p) {
    double sum = 0.0;
    for (int i = 0; i < 4; ++i) sum += weight[i] * (p[i] - target[i]) * (p[i] - target[i]);
    return sum / 4;
  };
  std::vector<double> p(pred.begin(), pred.end());
  EXPECT_NEAR(loss, ref(p), 1e-6);
  for (int i = 0; i < 4; ++i) {
    std::vector<double> plus = p, minus = p;
    plus[i] += 1e-6;
    minus[i] -= 1e-6;
    ExpectNear(grad[i], (ref(plus) - ref(minus)) / 2e-6, "mse grad " + std::to_string(i));
  }
  WeightedMseLoss(pred.data(), target.data(), nullptr, 4, grad.data());
  EXPECT_FLOAT_EQ(grad[3], 2.0f * 5.0f / 4.0f);
}

TEST(MlpTest, NegativeMeanLossGradientMatchesFiniteDifferences) {
  const std::vector<float> q = {1.0f, 2.0f, -3.0f};
  std::vector<float> grad(3);
  EXPECT_NEAR(NegativeMeanLoss(q.data(), 3, grad.data()), 0.0f, 1e-7);
  for (float g : grad) EXPECT_FLOAT_EQ(g, -1.0f / 3.0f);
}

// The actor step: L = -mean Q(s, mu(s)), gradient reaching the actor's parameters through
// the critic's action rows only.
TEST(MlpTest, ActorThroughCriticGradientMatchesFiniteDifferences) {
  const int obs = 3, act = 2, batch = 4;
  std::mt19937_64 rng(7);
  Mlp actor({.input_size = obs,
             .hidden = {6, 5},
             .output_size = act,
             .output_activation = Activation::kTanh,
             .output_scale = {1.0f, 1.0f},
             .output_bias = {0.0f, 0.0f}});
  Mlp critic({.input_size = obs + act, .hidden = {7, 6}, .output_size = 1});
  actor.Initialize(rng, 0.0f);
  critic.Initialize(rng, 0.0f);
  const Eigen::MatrixXf s = RandomMatrix(obs, batch, rng);
  MlpWorkspace actor_ws(actor, batch), critic_ws(critic, batch);
  const ConstMatrixView a = actor.Forward(View(s), &actor_ws);
  Eigen::MatrixXf sa(obs + act, batch);
  sa.topRows(obs) = s;
  sa.bottomRows(act) = a;
  const ConstMatrixView q = critic.Forward(View(sa), &critic_ws);
  std::vector<float> dq(batch), da(static_cast<std::size_t>(act) * batch),
      grads(actor.num_params());
  NegativeMeanLoss(q.data(), batch, dq.data());
  critic.Backward(ConstMatrixView(dq.data(), 1, batch), &critic_ws, nullptr,
                  InputGradient{obs, obs + act, da.data()});
  actor.Backward(ConstMatrixView(da.data(), act, batch), &actor_ws, grads.data());

  const std::vector<double> cp = ToDouble(critic.params());
  const std::vector<double> sd = ToDouble({s.data(), static_cast<std::size_t>(s.size())});
  auto loss = [&](const std::vector<double>& ap) {
    const std::vector<double> ad = ReferenceForward(actor, ap, sd, batch);
    std::vector<double> in(static_cast<std::size_t>(obs + act) * batch);
    for (int j = 0; j < batch; ++j) {
      for (int i = 0; i < obs; ++i)
        in[static_cast<std::size_t>(j) * (obs + act) + i] =
            sd[static_cast<std::size_t>(j) * obs + i];
      for (int i = 0; i < act; ++i)
        in[static_cast<std::size_t>(j) * (obs + act) + obs + i] =
            ad[static_cast<std::size_t>(j) * act + i];
    }
    const std::vector<double> qd = ReferenceForward(critic, cp, in, batch);
    double sum = 0.0;
    for (double v : qd) sum += v;
    return -sum / batch;
  };
  const std::vector<double> ap = ToDouble(actor.params());
  for (std::size_t p = 0; p < ap.size(); ++p) {
    std::vector<double> plus = ap, minus = ap;
    plus[p] += 1e-6;
    minus[p] -= 1e-6;
    ExpectNear(grads[p], (loss(plus) - loss(minus)) / 2e-6, "actor param " + std::to_string(p));
  }
}

TEST(MlpTest, BackwardWithoutParamGradsGivesSameInputGradient) {
  std::mt19937_64 rng(9);
  Mlp critic({.input_size = 6, .hidden = {16, 16}, .output_size = 1});
  critic.Initialize(rng, 3e-3f);
  const Eigen::MatrixXf in = RandomMatrix(6, 8, rng);
  MlpWorkspace ws(critic, 8);
  critic.Forward(View(in), &ws);
  const Eigen::MatrixXf dq = Eigen::MatrixXf::Ones(1, 8);
  std::vector<float> grads(critic.num_params()), with(16), without(16);
  critic.Backward(View(dq), &ws, grads.data(), {4, 6, with.data()});
  critic.Backward(View(dq), &ws, nullptr, {4, 6, without.data()});
  EXPECT_EQ(with, without);
}

// The packed kernel with its fused epilogues (and bf16 inputs) against the reference
// backend (Eigen or OpenBLAS, separate bias/activation passes) on one network with every
// activation, widths that are not multiples of the register tile, and a batch that is
// not either: forward output, parameter gradients and input gradient.
struct PassResult {
  std::vector<float> out, grads, input_grad;
};

PassResult RunPasses(const Mlp& mlp, const Eigen::MatrixXf& in, const Eigen::MatrixXf& dout,
                     GemmKernel kernel, Precision precision) {
  SetGemmKernel(kernel);
  MlpWorkspace ws(mlp, static_cast<int>(in.cols()), precision);
  PassResult r;
  const ConstMatrixView y = mlp.Forward(View(in), &ws);
  r.out.assign(y.data(), y.data() + y.size());
  r.grads.resize(mlp.num_params());
  r.input_grad.resize(static_cast<std::size_t>(3 * in.cols()));
  mlp.Backward(View(dout), &ws, r.grads.data(), {2, 5, r.input_grad.data()});
  SetGemmKernel(GemmKernel::kAuto);
  return r;
}

double MaxRelativeDiff(const std::vector<float>& a, const std::vector<float>& b) {
  double scale = 1e-12, diff = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    scale = std::max(scale, static_cast<double>(std::abs(b[i])));
    diff = std::max(diff, static_cast<double>(std::abs(a[i] - b[i])));
  }
  return diff / scale;
}

// ||a - b|| / ||b||.
double RelativeNormDiff(const std::vector<float>& a, const std::vector<float>& b) {
  double diff = 0.0, norm = 1e-30;
  for (std::size_t i = 0; i < a.size(); ++i) {
    diff += (static_cast<double>(a[i]) - b[i]) * (static_cast<double>(a[i]) - b[i]);
    norm += static_cast<double>(b[i]) * b[i];
  }
  return std::sqrt(diff / norm);
}

TEST(MlpTest, PackedKernelMatchesReferenceBackendForwardAndBackward) {
  std::mt19937_64 rng(21);
  Mlp mlp(15,
          {{15, 40, Activation::kRelu},
           {40, 37, Activation::kTanh},
           {37, 33, Activation::kRelu},
           {33, 6, Activation::kTanh}},
          std::vector<float>(6, 0.5f), std::vector<float>(6, 0.1f));
  mlp.Initialize(rng, 0.0f);
  const Eigen::MatrixXf in = RandomMatrix(15, 45, rng);
  const Eigen::MatrixXf dout = RandomMatrix(6, 45, rng);
  const PassResult ref = RunPasses(mlp, in, dout, GemmKernel::kReference, Precision::kFp32);
  const PassResult packed = RunPasses(mlp, in, dout, GemmKernel::kPacked, Precision::kFp32);
  EXPECT_LT(MaxRelativeDiff(packed.out, ref.out), 1e-5);
  EXPECT_LT(MaxRelativeDiff(packed.grads, ref.grads), 1e-5);
  EXPECT_LT(MaxRelativeDiff(packed.input_grad, ref.input_grad), 1e-5);
  // bf16 inputs (8-bit significands) move each GEMM's result by about 2^-9 relative;
  // through 4 layers and both passes, and with ReLU masks that flip for pre-activations
  // near zero, the gradients move by several percent in norm (7.6 % measured here), the
  // output by well under 1 %. The exact bf16 numerics are checked per GEMM against a
  // double reference in packed_gemm_test.cc; this bounds the whole pass.
  const PassResult bf16 = RunPasses(mlp, in, dout, GemmKernel::kPacked, Precision::kBf16);
  EXPECT_GT(RelativeNormDiff(bf16.grads, ref.grads), 1e-4);
  EXPECT_LT(RelativeNormDiff(bf16.out, ref.out), 2e-2);
  EXPECT_LT(RelativeNormDiff(bf16.grads, ref.grads), 0.15);
  EXPECT_LT(RelativeNormDiff(bf16.input_grad, ref.input_grad), 0.15);
}

TEST(MlpTest, RejectsInconsistentShapes) {
  EXPECT_THROW(Mlp(0, {{0, 3, Activation::kRelu}}), std::invalid_argument);
  EXPECT_THROW(Mlp(4, {{4, 3, Activation::kRelu}, {2, 1, Activation::kIdentity}}),
               std::invalid_argument);
  EXPECT_THROW(Mlp(4, {{4, 3, Activation::kRelu}}, {1.0f}, {0.0f}), std::invalid_argument);
}

}  // namespace
}  // namespace softarm::nn
