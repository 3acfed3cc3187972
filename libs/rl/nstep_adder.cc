#include "libs/rl/nstep_adder.h"

#include <algorithm>
#include <stdexcept>

namespace softarm::rl {

NStepAdder::NStepAdder(int num_envs, int n, float gamma, int obs_dim, int action_dim)
    : n_(n), gamma_(gamma), obs_dim_(obs_dim), action_dim_(action_dim) {
  if (num_envs <= 0 || n < 1 || n > 255 || obs_dim <= 0 || action_dim <= 0) {
    throw std::invalid_argument("NStepAdder: need num_envs > 0, 1 <= n <= 255, dims > 0");
  }
  streams_.resize(static_cast<std::size_t>(num_envs));
  for (Stream& s : streams_) {
    s.obs.assign(static_cast<std::size_t>(n * obs_dim), 0.0f);
    s.action.assign(static_cast<std::size_t>(n * action_dim), 0.0f);
    s.reward.assign(static_cast<std::size_t>(n), 0.0f);
    s.teacher.assign(static_cast<std::size_t>(n * action_dim), 0.0f);
    s.has_teacher.assign(static_cast<std::size_t>(n), 0);
    s.last_next_obs.assign(static_cast<std::size_t>(obs_dim), 0.0f);
  }
}

void NStepAdder::Add(int env, std::span<const float> obs, std::span<const float> action,
                     float reward, std::span<const float> next_obs, bool terminal, bool truncated,
                     TransitionSink* sink, std::span<const float> teacher_action) {
  Stream& s = streams_.at(static_cast<std::size_t>(env));
  if (obs.size() != static_cast<std::size_t>(obs_dim_) ||
      next_obs.size() != static_cast<std::size_t>(obs_dim_) ||
      action.size() != static_cast<std::size_t>(action_dim_) ||
      (!teacher_action.empty() && teacher_action.size() != static_cast<std::size_t>(action_dim_))) {
    throw std::invalid_argument("NStepAdder: step has the wrong shape");
  }
  const int slot = (s.start + s.count) % n_;
  std::copy(obs.begin(), obs.end(), s.obs.begin() + slot * obs_dim_);
  std::copy(action.begin(), action.end(), s.action.begin() + slot * action_dim_);
  s.reward[static_cast<std::size_t>(slot)] = reward;
  s.has_teacher[static_cast<std::size_t>(slot)] = teacher_action.empty() ? 0 : 1;
  if (!teacher_action.empty()) {
    std::copy(teacher_action.begin(), teacher_action.end(), s.teacher.begin() + slot * action_dim_);
  }
  std::copy(next_obs.begin(), next_obs.end(), s.last_next_obs.begin());
  ++s.count;
  if (terminal || truncated) {
    while (s.count > 0) EmitOldest(&s, terminal, sink);
    s.start = 0;
  } else if (s.count == n_) {
    EmitOldest(&s, false, sink);
  }
}

void NStepAdder::EmitOldest(Stream* s, bool terminal, TransitionSink* sink) {
  float ret = 0.0f;
  float discount = 1.0f;
  for (int k = 0; k < s->count; ++k) {
    ret += discount * s->reward[static_cast<std::size_t>((s->start + k) % n_)];
    discount *= gamma_;
  }
  const auto obs_begin = s->obs.begin() + s->start * obs_dim_;
  const auto action_begin = s->action.begin() + s->start * action_dim_;
  TransitionView t;
  t.obs = std::span<const float>(&*obs_begin, static_cast<std::size_t>(obs_dim_));
  t.action = std::span<const float>(&*action_begin, static_cast<std::size_t>(action_dim_));
  t.reward = ret;
  t.next_obs = s->last_next_obs;
  t.terminal = terminal;
  t.steps = s->count;
  if (s->has_teacher[static_cast<std::size_t>(s->start)]) {
    t.teacher_action = std::span<const float>(&*(s->teacher.begin() + s->start * action_dim_),
                                              static_cast<std::size_t>(action_dim_));
  }
  sink->Add(t);
  s->start = (s->start + 1) % n_;
  --s->count;
}

void NStepAdder::Clear(int env) {
  Stream& s = streams_.at(static_cast<std::size_t>(env));
  s.start = 0;
  s.count = 0;
}

}  // namespace softarm::rl
