#include "libs/rl/ddpg/deterministic_actor_critic.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <utility>

#include "libs/nn/losses.h"
#include "libs/nn/network_codec.h"
#include "proto/checkpoint.pb.h"

namespace softarm::rl {
namespace {

// Stream numbers for DeriveSeed() (kReplaySeedStream = 1 is the replay's); fixed forever
// so old seeds keep their meaning.
constexpr std::uint64_t kInitStream = 0;
constexpr std::uint64_t kTargetNoiseStream = 2;

// Eigen's vectorised float reduction; only when that overflows (a huge but finite
// gradient, which clipping must still handle) is the slow double loop worth it.
double SquaredNorm(std::span<const float> v) {
  const double fast =
      Eigen::Map<const Eigen::VectorXf>(v.data(), static_cast<Eigen::Index>(v.size()))
          .squaredNorm();
  if (std::isfinite(fast)) return fast;
  double sum = 0.0;
  for (float x : v) sum += static_cast<double>(x) * x;
  return sum;
}

// Global-norm clipping factor; 1 when clipping is off or not needed.
float ClipScale(double norm, float max_norm) {
  if (max_norm <= 0.0f || norm <= max_norm) return 1.0f;
  return static_cast<float>(max_norm / norm);
}

nn::MlpSpec ActorSpec(const LearnerSettings& s) {
  nn::MlpSpec spec;
  spec.input_size = s.obs_dim;
  spec.hidden = s.actor_hidden;
  spec.output_size = s.action_dim;
  spec.output_activation = nn::Activation::kTanh;
  spec.output_scale.assign(static_cast<std::size_t>(s.action_dim), s.action_scale);
  spec.output_bias.assign(static_cast<std::size_t>(s.action_dim), s.action_bias);
  if (s.actor_anchor) spec.anchor_keep = s.actor_anchor_keep;
  return spec;
}

nn::MlpSpec CriticSpec(const LearnerSettings& s) {
  nn::MlpSpec spec;
  spec.input_size = s.obs_dim + s.action_dim;
  spec.hidden = s.critic_hidden;
  spec.output_size = 1;
  spec.output_activation = nn::Activation::kIdentity;
  return spec;
}

void SaveAdam(const nn::Adam& adam, proto::AdamState* state) {
  state->set_step(adam.step());
  state->mutable_m()->Assign(adam.m().begin(), adam.m().end());
  state->mutable_v()->Assign(adam.v().begin(), adam.v().end());
}

}  // namespace

DeterministicActorCritic::DeterministicActorCritic(std::string_view name,
                                                   const LearnerSettings& settings,
                                                   const ActorCriticOptions& options)
    : name_(name),
      settings_(settings),
      options_(options),
      target_noise_rng_(DeriveSeed(settings.seed, kTargetNoiseStream)) {
  const LearnerSettings& s = settings_;
  std::mt19937_64 init(DeriveSeed(s.seed, kInitStream));
  // Every GEMM of the update runs at this input precision (fp32 or bf16); parameters,
  // gradients and Adam state are fp32 either way.
  const nn::Precision precision = LearnerPrecision(s);
  actor_ = nn::Mlp(ActorSpec(s));
  actor_.Initialize(init, s.final_layer_init);
  target_actor_ = actor_;
  for (int k = 0; k < options_.num_critics; ++k) {
    critics_.emplace_back(CriticSpec(s));
    critics_.back().Initialize(init, s.final_layer_init);
    target_critics_.push_back(critics_.back());
    critic_adam_.emplace_back(critics_.back().num_params(), s.critic_optimizer);
    critic_ws_.emplace_back(critics_.back(), s.batch_size, precision);
    target_critic_ws_.emplace_back(critics_.back(), s.batch_size, precision);
    critic_grad_.emplace_back(critics_.back().num_params(), 0.0f);
    critic_staged_.emplace_back(critics_.back().num_params(), 0.0f);
  }
  actor_adam_ = nn::Adam(actor_.num_params(), s.actor_optimizer);
  actor_ws_ = nn::MlpWorkspace(actor_, s.batch_size, precision);
  target_actor_ws_ = nn::MlpWorkspace(actor_, s.batch_size, precision);
  actor_grad_.assign(actor_.num_params(), 0.0f);
  actor_staged_.assign(actor_.num_params(), 0.0f);

  const auto b = static_cast<std::size_t>(s.batch_size);
  const auto in = static_cast<std::size_t>(s.obs_dim + s.action_dim);
  critic_in_.assign(in * b, 0.0f);
  target_in_.assign(in * b, 0.0f);
  actor_critic_in_.assign(in * b, 0.0f);
  y_.assign(b, 0.0f);
  td_.assign(b, 0.0f);
  dq_.assign(b, 0.0f);
  min_q_.assign(b, 0.0f);
  da_.assign(static_cast<std::size_t>(s.action_dim) * b, 0.0f);
  gamma_pow_.resize(256);
  double g = 1.0;
  for (float& p : gamma_pow_) {
    p = static_cast<float>(g);
    g *= s.gamma;
  }
}

void DeterministicActorCritic::Concat(const float* obs, const float* action, int batch,
                                      float* out) const {
  const int od = settings_.obs_dim, ad = settings_.action_dim;
  for (int j = 0; j < batch; ++j) {
    float* col = out + static_cast<std::ptrdiff_t>(j) * (od + ad);
    std::copy_n(obs + static_cast<std::ptrdiff_t>(j) * od, od, col);
    std::copy_n(action + static_cast<std::ptrdiff_t>(j) * ad, ad, col + od);
  }
}

void DeterministicActorCritic::SoftUpdate(const nn::Mlp& online, nn::Mlp* target) const {
  const float tau = settings_.tau;
  std::span<const float> p = online.params();
  std::span<float> t = target->mutable_params();
  for (std::size_t i = 0; i < p.size(); ++i) t[i] = (1.0f - tau) * t[i] + tau * p[i];
}

// Critic regression: y = r + gamma^n (1 - terminal) min_k Q'_k(s', mu'(s') + noise),
// then stages a step per critic without committing it.
bool DeterministicActorCritic::StageCritics(const Batch& batch, int b) {
  const int od = settings_.obs_dim, ad = settings_.action_dim;
  const nn::ConstMatrixView next_obs(batch.next_obs.data(), od, b);
  const nn::ConstMatrixView next_action = target_actor_.Forward(next_obs, &target_actor_ws_);
  Concat(batch.next_obs.data(), next_action.data(), b, target_in_.data());
  if (options_.target_noise_std > 0.0f) {
    const float lo = settings_.action_bias - settings_.action_scale;
    const float hi = settings_.action_bias + settings_.action_scale;
    const float clip = options_.target_noise_clip;
    for (int j = 0; j < b; ++j) {
      float* a = target_in_.data() + static_cast<std::ptrdiff_t>(j) * (od + ad) + od;
      for (int i = 0; i < ad; ++i) {
        const float eps =
            std::clamp(static_cast<float>(options_.target_noise_std * target_noise_rng_.Normal()),
                       -clip, clip);
        a[i] = std::clamp(a[i] + eps, lo, hi);
      }
    }
  }
  const nn::ConstMatrixView target_in(target_in_.data(), od + ad, b);
  for (std::size_t k = 0; k < critics_.size(); ++k) {
    const nn::ConstMatrixView q = target_critics_[k].Forward(target_in, &target_critic_ws_[k]);
    for (int j = 0; j < b; ++j)
      min_q_[static_cast<std::size_t>(j)] =
          k == 0 ? q(0, j) : std::min(min_q_[static_cast<std::size_t>(j)], q(0, j));
  }
  double target_sum = 0.0;
  for (int j = 0; j < b; ++j) {
    const auto n = static_cast<std::size_t>(std::clamp(batch.steps[j], 1.0f, 255.0f));
    const float bootstrap = (1.0f - batch.terminal[j]) * gamma_pow_[n];
    y_[static_cast<std::size_t>(j)] =
        batch.reward[j] + bootstrap * min_q_[static_cast<std::size_t>(j)];
    target_sum += y_[static_cast<std::size_t>(j)];
  }
  stats_.mean_target = static_cast<float>(target_sum / b);

  Concat(batch.obs.data(), batch.action.data(), b, critic_in_.data());
  const nn::ConstMatrixView critic_in(critic_in_.data(), od + ad, b);
  double loss_sum = 0.0;
  stats_.critic_grad_norm = 0.0f;
  for (std::size_t k = 0; k < critics_.size(); ++k) {
    const nn::ConstMatrixView q = critics_[k].Forward(critic_in, &critic_ws_[k]);
    const float loss = nn::WeightedMseLoss(q.data(), y_.data(), batch.weight.data(), b, dq_.data());
    if (k == 0) {
      double q_sum = 0.0;
      for (int j = 0; j < b; ++j) {
        td_[static_cast<std::size_t>(j)] = q(0, j) - y_[static_cast<std::size_t>(j)];
        q_sum += q(0, j);
      }
      stats_.mean_q = static_cast<float>(q_sum / b);
    }
    critics_[k].Backward(nn::ConstMatrixView(dq_.data(), 1, b), &critic_ws_[k],
                         critic_grad_[k].data());
    const double norm = std::sqrt(SquaredNorm(critic_grad_[k]));
    if (!std::isfinite(loss) || !std::isfinite(norm)) return false;
    loss_sum += loss;
    stats_.critic_grad_norm = std::max(stats_.critic_grad_norm, static_cast<float>(norm));
    if (!critic_adam_[k].Stage(critics_[k].params(), critic_grad_[k],
                               ClipScale(norm, settings_.max_grad_norm), critic_staged_[k])) {
      return false;
    }
  }
  stats_.critic_loss = static_cast<float>(loss_sum / static_cast<double>(critics_.size()));
  return true;
}

// Policy gradient through the (already stepped) first critic: only its input gradient
// w.r.t. the action rows is computed, never its weight gradients.
bool DeterministicActorCritic::ActorStep(const Batch& batch, int b) {
  const int od = settings_.obs_dim, ad = settings_.action_dim;
  const nn::ConstMatrixView obs(batch.obs.data(), od, b);
  const nn::ConstMatrixView action = actor_.Forward(obs, &actor_ws_);
  Concat(batch.obs.data(), action.data(), b, actor_critic_in_.data());
  const nn::ConstMatrixView q =
      critics_[0].Forward(nn::ConstMatrixView(actor_critic_in_.data(), od + ad, b), &critic_ws_[0]);
  const float loss = nn::NegativeMeanLoss(q.data(), b, dq_.data());
  critics_[0].Backward(nn::ConstMatrixView(dq_.data(), 1, b), &critic_ws_[0], nullptr,
                       nn::InputGradient{od, od + ad, da_.data()});
  const float teacher_loss = AddTeacherGradient(batch, action, b);
  actor_.Backward(nn::ConstMatrixView(da_.data(), ad, b), &actor_ws_, actor_grad_.data());
  const double norm = std::sqrt(SquaredNorm(actor_grad_));
  if (!std::isfinite(loss) || !std::isfinite(norm)) return false;
  if (!actor_adam_.Stage(actor_.params(), actor_grad_, ClipScale(norm, settings_.max_grad_norm),
                         actor_staged_)) {
    return false;
  }
  stats_.actor_loss = loss;
  stats_.teacher_loss = teacher_loss;
  stats_.actor_grad_norm = static_cast<float>(norm);
  return true;
}

// d/da of teacher_coeff * mean_{labelled j} |a_j - teacher_j|^2, added to da_; returns
// that mean (0 when the batch has no labelled sample or the term is off).
float DeterministicActorCritic::AddTeacherGradient(const Batch& batch,
                                                   const nn::ConstMatrixView& action, int b) {
  if (!(settings_.teacher_coeff > 0.0f)) return 0.0f;
  const int ad = settings_.action_dim;
  float labelled = 0.0f;
  for (int j = 0; j < b; ++j) labelled += batch.has_teacher[j];
  if (labelled <= 0.0f) return 0.0f;
  const float scale = 2.0f * settings_.teacher_coeff / labelled;
  double sum = 0.0;
  for (int j = 0; j < b; ++j) {
    if (batch.has_teacher[j] == 0.0f) continue;
    for (int k = 0; k < ad; ++k) {
      const float d = action(k, j) - batch.teacher_action(k, j);
      da_[static_cast<std::size_t>(j) * ad + k] += scale * d;
      sum += static_cast<double>(d) * d;
    }
  }
  return static_cast<float>(sum / labelled);
}

const UpdateStats& DeterministicActorCritic::Update(const Batch& batch) {
  const int b = batch.size;
  if (b <= 0 || b > settings_.batch_size || batch.obs.rows() != settings_.obs_dim ||
      batch.action.rows() != settings_.action_dim) {
    throw std::invalid_argument("Learner::Update: batch shape does not match the settings");
  }
  last_batch_ = b;
  stats_.skipped = false;
  stats_.actor_updated = false;
  // Keep the stats of the last applied update visible when this one is refused.
  const UpdateStats before = stats_;
  auto refuse = [&]() -> const UpdateStats& {
    stats_ = before;
    stats_.skipped = true;
    ++stats_.skipped_updates;
    return stats_;
  };
  if (!StageCritics(batch, b)) return refuse();
  for (std::size_t k = 0; k < critics_.size(); ++k) {
    critics_[k].SwapParams(critic_staged_[k]);
    critic_adam_[k].Commit();
  }
  const bool actor_turn = (stats_.updates + 1) % options_.actor_delay == 0;
  if (actor_turn) {
    if (!ActorStep(batch, b)) {
      // Undo the critics' commit: the staged buffers still hold the old parameters.
      for (std::size_t k = 0; k < critics_.size(); ++k) {
        critics_[k].SwapParams(critic_staged_[k]);
        critic_adam_[k].Revert();
      }
      return refuse();
    }
    actor_.SwapParams(actor_staged_);
    actor_adam_.Commit();
    SoftUpdate(actor_, &target_actor_);
    for (std::size_t k = 0; k < critics_.size(); ++k) SoftUpdate(critics_[k], &target_critics_[k]);
    stats_.actor_updated = true;
    ++stats_.actor_updates;
  }
  ++stats_.updates;
  return stats_;
}
void DeterministicActorCritic::SaveState(proto::LearnerState* state) const {
  *state->mutable_actor() = nn::MlpToProto(actor_);
  *state->mutable_target_actor() = nn::MlpToProto(target_actor_);
  for (std::size_t k = 0; k < critics_.size(); ++k) {
    *state->add_critics() = nn::MlpToProto(critics_[k]);
    *state->add_target_critics() = nn::MlpToProto(target_critics_[k]);
    SaveAdam(critic_adam_[k], state->add_critic_adam());
  }
  SaveAdam(actor_adam_, state->mutable_actor_adam());
  state->set_updates(stats_.updates);
  state->set_actor_updates(stats_.actor_updates);
  state->set_skipped_updates(stats_.skipped_updates);
  state->mutable_target_noise_rng()->set_mt19937_64(target_noise_rng_.SaveState());
}

util::Status DeterministicActorCritic::LoadState(const proto::LearnerState& state) {
  if (state.critics_size() != num_critics() || state.target_critics_size() != num_critics() ||
      state.critic_adam_size() != num_critics()) {
    return util::BadInput("checkpoint has " + std::to_string(state.critics_size()) +
                          " critics, learner " + std::to_string(num_critics()));
  }
  // Build every piece on the side; members change only after all of them validated.
  auto load_net = [](const proto::Network& net, const nn::Mlp& like, nn::Mlp* out,
                     const char* name) -> util::Status {
    util::Result<nn::Mlp> built = nn::MlpFromProto(net);
    if (!built.ok()) return std::move(built).error().WithContext(name);
    *out = std::move(built).value();
    if (!out->SameArchitecture(like)) {
      return util::BadInput(std::string(name) +
                            ": architecture differs from the learner's settings");
    }
    return util::OkStatus();
  };
  auto load_adam = [](const proto::AdamState& s, const nn::Adam& like, nn::Adam* out) {
    *out = nn::Adam(like.size(), like.settings());
    return out->SetState(
        s.step(), std::span<const float>(s.m().data(), static_cast<std::size_t>(s.m_size())),
        std::span<const float>(s.v().data(), static_cast<std::size_t>(s.v_size())));
  };
  nn::Mlp actor, target_actor;
  nn::Adam actor_adam;
  SOFTARM_RETURN_IF_ERROR(load_net(state.actor(), actor_, &actor, "actor"));
  SOFTARM_RETURN_IF_ERROR(load_net(state.target_actor(), actor_, &target_actor, "target actor"));
  SOFTARM_RETURN_IF_ERROR(load_adam(state.actor_adam(), actor_adam_, &actor_adam));
  std::vector<nn::Mlp> critics(critics_.size()), target_critics(critics_.size());
  std::vector<nn::Adam> critic_adam(critics_.size());
  for (std::size_t k = 0; k < critics_.size(); ++k) {
    const int i = static_cast<int>(k);
    SOFTARM_RETURN_IF_ERROR(load_net(state.critics(i), critics_[k], &critics[k], "critic"));
    SOFTARM_RETURN_IF_ERROR(
        load_net(state.target_critics(i), critics_[k], &target_critics[k], "target critic"));
    SOFTARM_RETURN_IF_ERROR(load_adam(state.critic_adam(i), critic_adam_[k], &critic_adam[k]));
  }
  Rng target_noise_rng;
  SOFTARM_RETURN_IF_ERROR(target_noise_rng.LoadState(state.target_noise_rng().mt19937_64()));
  if (state.updates() < 0 || state.actor_updates() < 0 || state.skipped_updates() < 0) {
    return util::BadInput("checkpoint counters are negative");
  }

  actor_ = std::move(actor);
  target_actor_ = std::move(target_actor);
  actor_adam_ = std::move(actor_adam);
  critics_ = std::move(critics);
  target_critics_ = std::move(target_critics);
  critic_adam_ = std::move(critic_adam);
  target_noise_rng_ = target_noise_rng;
  stats_ = UpdateStats{};
  stats_.updates = state.updates();
  stats_.actor_updates = state.actor_updates();
  stats_.skipped_updates = state.skipped_updates();
  last_batch_ = 0;
  return util::OkStatus();
}

}  // namespace softarm::rl
