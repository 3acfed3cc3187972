// The transitions message (proto/transitions.proto): what a TransitionBatch must look
// like for a learner to accept it. The codec (transitions <-> batch) is
// libs/rl/transitions_codec.h.
//
// Contract: ValidateTransitionBatch() is pure and never throws (except
// std::bad_alloc). It checks, in this order: schema_version == kSchemaVersion, a
// worker_id, a worker_incarnation of at most max_identity_field_bytes, dims and count
// within `limits`, every array sized by count and dims (optional
// goal/episode_id/step/horizon: absent or full), horizon bytes in 1..255, every
// float finite, actions in [-1, 1], rewards in [reward_min, reward_max], terminal and
// truncated bytes 0/1; the first failure is the Verdict. It is the only check of a batch:
// transport's Subscriber runs it once on arrival, and consumers (InsertBatch) rely on it.
#ifndef SOFTARM_LIBS_WIRE_TRANSITIONS_H_
#define SOFTARM_LIBS_WIRE_TRANSITIONS_H_

#include "libs/wire/limits.h"
#include "libs/wire/verdict.h"
#include "proto/transitions.pb.h"

namespace softarm::wire {

Verdict ValidateTransitionBatch(const proto::TransitionBatch& batch, const Limits& limits);

}  // namespace softarm::wire

#endif  // SOFTARM_LIBS_WIRE_TRANSITIONS_H_
