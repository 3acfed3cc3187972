#include "libs/rl/transitions_codec.h"

#include <cstddef>
#include <span>
#include <string>
#include <utility>

#include "libs/wire/limits.h"

namespace softarm::rl {

BatchBuilder::BatchBuilder(std::string worker_id, int obs_dim, int action_dim) {
  batch_.set_worker_id(std::move(worker_id));
  batch_.set_obs_dim(obs_dim);
  batch_.set_action_dim(action_dim);
}

void BatchBuilder::Add(const TransitionView& t) {
  for (float v : t.obs) batch_.add_obs(v);
  for (float v : t.action) batch_.add_action(v);
  batch_.add_reward(t.reward);
  for (float v : t.next_obs) batch_.add_next_obs(v);
  batch_.mutable_terminal()->push_back(static_cast<char>(t.terminal ? 1 : 0));
  batch_.mutable_truncated()->push_back(0);
  batch_.mutable_horizon()->push_back(static_cast<char>(static_cast<unsigned char>(t.steps)));
  // A batch carries teacher actions for all its transitions or for none (the worker's
  // rollout labels every one or none).
  for (float v : t.teacher_action) batch_.add_teacher_action(v);
  batch_.set_count(batch_.count() + 1);
}

const proto::TransitionBatch& BatchBuilder::Finish(std::uint64_t seq,
                                                   std::uint64_t policy_version) {
  batch_.set_schema_version(wire::kSchemaVersion);
  batch_.set_seq(seq);
  batch_.set_policy_version(policy_version);
  return batch_;
}

void BatchBuilder::Clear() {
  batch_.clear_obs();
  batch_.clear_action();
  batch_.clear_reward();
  batch_.clear_next_obs();
  batch_.clear_terminal();
  batch_.clear_truncated();
  batch_.clear_horizon();
  batch_.clear_teacher_action();
  batch_.set_count(0);
}

namespace {

// Elements [begin * width, (begin + count) * width) of `from`, when `from` has any.
template <class Repeated>
void SliceInto(const Repeated& from, int begin, int count, std::size_t width, Repeated* to) {
  if (from.empty()) return;
  const auto first = from.begin() + static_cast<std::ptrdiff_t>(begin * width);
  to->Add(first, first + static_cast<std::ptrdiff_t>(count * width));
}

void SliceBytes(const std::string& from, int begin, int count, std::string* to) {
  if (from.empty()) return;
  to->assign(from, static_cast<std::size_t>(begin), static_cast<std::size_t>(count));
}

}  // namespace

proto::TransitionBatch SliceBatch(const proto::TransitionBatch& b, int begin, int count) {
  proto::TransitionBatch out;
  out.set_schema_version(b.schema_version());
  out.set_worker_id(b.worker_id());
  out.set_worker_incarnation(b.worker_incarnation());
  out.set_seq(b.seq());
  out.set_policy_version(b.policy_version());
  out.set_obs_dim(b.obs_dim());
  out.set_action_dim(b.action_dim());
  out.set_count(static_cast<std::uint32_t>(count));
  const std::size_t od = b.obs_dim();
  const std::size_t ad = b.action_dim();
  SliceInto(b.obs(), begin, count, od, out.mutable_obs());
  SliceInto(b.action(), begin, count, ad, out.mutable_action());
  SliceInto(b.reward(), begin, count, 1, out.mutable_reward());
  SliceInto(b.next_obs(), begin, count, od, out.mutable_next_obs());
  SliceBytes(b.terminal(), begin, count, out.mutable_terminal());
  SliceBytes(b.truncated(), begin, count, out.mutable_truncated());
  SliceInto(b.goal(), begin, count, 3, out.mutable_goal());
  SliceInto(b.episode_id(), begin, count, 1, out.mutable_episode_id());
  SliceInto(b.step(), begin, count, 1, out.mutable_step());
  SliceBytes(b.horizon(), begin, count, out.mutable_horizon());
  SliceInto(b.teacher_action(), begin, count, ad, out.mutable_teacher_action());
  return out;
}

void InsertBatch(const proto::TransitionBatch& b, TransitionSink* sink) {
  const std::size_t n = b.count();
  const std::size_t od = b.obs_dim();
  const std::size_t ad = b.action_dim();
  for (std::size_t i = 0; i < n; ++i) {
    TransitionView t;
    t.obs = std::span(b.obs().data() + i * od, od);
    t.action = std::span(b.action().data() + i * ad, ad);
    t.reward = b.reward(static_cast<int>(i));
    t.next_obs = std::span(b.next_obs().data() + i * od, od);
    t.terminal = b.terminal()[i] != 0;
    // A batch without horizons holds one-step transitions.
    t.steps = b.horizon().empty() ? 1 : static_cast<unsigned char>(b.horizon()[i]);
    if (!b.teacher_action().empty())
      t.teacher_action = std::span(b.teacher_action().data() + i * ad, ad);
    sink->Add(t);
  }
}

}  // namespace softarm::rl
