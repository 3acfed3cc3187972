// Transitions (libs/rl/transition.h) to and from the transitions message
// (proto/transitions.proto); what a batch must look like is libs/wire/transitions.h.
//
// Contract: BatchBuilder is a TransitionSink that appends to a TransitionBatch (no
// allocation once the repeated fields reached their working size) and stamps
// wire::kSchemaVersion. InsertBatch() feeds a batch into a sink; the batch must have
// passed wire::ValidateTransitionBatch() (transport's Subscriber runs it on arrival),
// which is not repeated here. Single-threaded.
#ifndef SOFTARM_LIBS_RL_TRANSITIONS_CODEC_H_
#define SOFTARM_LIBS_RL_TRANSITIONS_CODEC_H_

#include <cstdint>
#include <string>

#include "libs/rl/transition.h"
#include "proto/transitions.pb.h"

namespace softarm::rl {

class BatchBuilder : public TransitionSink {
 public:
  BatchBuilder(std::string worker_id, int obs_dim, int action_dim);
  void Add(const TransitionView& t) override;
  int size() const { return static_cast<int>(batch_.count()); }
  // The producing process's incarnation, sent in every batch (worker_incarnation).
  void SetWorkerIncarnation(const std::string& incarnation) {
    batch_.set_worker_incarnation(incarnation);
  }
  // Sets the header (seq, policy version) and returns the message to publish.
  const proto::TransitionBatch& Finish(std::uint64_t seq, std::uint64_t policy_version);
  void Clear();

 private:
  proto::TransitionBatch batch_;
};

// Transitions [begin, begin + count) of `batch` as a batch of their own, with its header
// (worker, incarnation, dims, schema, policy version and seq) and every per-transition
// field present in `batch` sliced alike. Requires 0 <= begin, 0 < count and
// begin + count <= batch.count() of a batch with consistent field sizes (a built or
// validated one); the result then validates as `batch` does.
proto::TransitionBatch SliceBatch(const proto::TransitionBatch& batch, int begin, int count);

// Adds every transition of a validated batch to `sink`, in order.
void InsertBatch(const proto::TransitionBatch& batch, TransitionSink* sink);

}  // namespace softarm::rl

#endif  // SOFTARM_LIBS_RL_TRANSITIONS_CODEC_H_
