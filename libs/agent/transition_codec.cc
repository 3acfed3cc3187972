#include "libs/agent/transition_codec.h"

// proto/transitions.proto layout version this code writes.
namespace {
constexpr std::uint32_t kTransitionSchemaVersion = 1;
}  // namespace

namespace softarm::agent {

BatchBuilder::BatchBuilder(std::string worker_id, int obs_dim, int action_dim)
    : obs_dim_(obs_dim), action_dim_(action_dim) {
  batch_.set_worker_id(std::move(worker_id));
  batch_.set_obs_dim(obs_dim);
  batch_.set_action_dim(action_dim);
}

void BatchBuilder::Add(const rl::TransitionView& t) {
  for (float v : t.obs) batch_.add_obs(v);
  for (float v : t.action) batch_.add_action(v);
  batch_.add_reward(t.reward);
  for (float v : t.next_obs) batch_.add_next_obs(v);
  batch_.mutable_terminal()->push_back(static_cast<char>(t.terminal ? 1 : 0));
  batch_.mutable_truncated()->push_back(0);
  batch_.mutable_horizon()->push_back(static_cast<char>(static_cast<unsigned char>(t.steps)));
  batch_.set_count(batch_.count() + 1);
}

const proto::TransitionBatch& BatchBuilder::Finish(std::uint64_t seq,
                                                   std::uint64_t policy_version) {
  batch_.set_schema_version(kTransitionSchemaVersion);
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
  batch_.set_count(0);
}

bool InsertBatch(const proto::TransitionBatch& b, rl::TransitionSink* sink, std::string* error) {
  const size_t n = b.count();
  const size_t od = b.obs_dim();
  const size_t ad = b.action_dim();
  if (static_cast<size_t>(b.obs_size()) != n * od ||
      static_cast<size_t>(b.next_obs_size()) != n * od ||
      static_cast<size_t>(b.action_size()) != n * ad || static_cast<size_t>(b.reward_size()) != n ||
      b.terminal().size() != n || (!b.horizon().empty() && b.horizon().size() != n)) {
    *error = "transition batch sizes disagree with count";
    return false;
  }
  for (char h : b.horizon()) {
    if (static_cast<unsigned char>(h) < 1) {
      *error = "transition horizon must be in 1..255";
      return false;
    }
  }
  for (size_t i = 0; i < n; ++i) {
    rl::TransitionView t;
    t.obs = std::span(b.obs().data() + i * od, od);
    t.action = std::span(b.action().data() + i * ad, ad);
    t.reward = b.reward(static_cast<int>(i));
    t.next_obs = std::span(b.next_obs().data() + i * od, od);
    t.terminal = b.terminal()[i] != 0;
    t.steps = b.horizon().empty() ? 1 : static_cast<unsigned char>(b.horizon()[i]);
    sink->Add(t);
  }
  return true;
}

}  // namespace softarm::agent
