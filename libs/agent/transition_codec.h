// Transitions to and from the wire message (proto/transitions.proto).
//
// Contract: BatchBuilder is a TransitionSink that appends to a TransitionBatch (no
// allocation once the repeated fields reached their working size). InsertBatch() feeds a
// batch that passed transport validation into a sink, and refuses (returns false, error
// set, nothing inserted) a batch whose horizon bytes are out of range or whose sizes
// disagree. Single-threaded.
#ifndef SOFTARM_LIBS_AGENT_TRANSITION_CODEC_H_
#define SOFTARM_LIBS_AGENT_TRANSITION_CODEC_H_

#include <string>

#include "libs/rl/replay_buffer.h"
#include "proto/transitions.pb.h"

namespace softarm::agent {

class BatchBuilder : public rl::TransitionSink {
 public:
  BatchBuilder(std::string worker_id, int obs_dim, int action_dim);
  void Add(const rl::TransitionView& t) override;
  int size() const { return static_cast<int>(batch_.count()); }
  // Sets the header (seq, policy version) and returns the message to publish.
  const proto::TransitionBatch& Finish(std::uint64_t seq, std::uint64_t policy_version);
  void Clear();

 private:
  proto::TransitionBatch batch_;
  int obs_dim_;
  int action_dim_;
};

bool InsertBatch(const proto::TransitionBatch& batch, rl::TransitionSink* sink, std::string* error);

}  // namespace softarm::agent

#endif  // SOFTARM_LIBS_AGENT_TRANSITION_CODEC_H_
