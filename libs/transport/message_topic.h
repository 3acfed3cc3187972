// Which topic each message type of proto/ travels on, and the envelope `kind` that names
// it, so that a typed Publisher/Subscriber (pubsub.h) can only use a message's own topic.
//
// Contract: compile-time table plus a pure function; nothing blocks or fails. What a
// message must contain is libs/wire's business (wire/decode.h), not this table's.
#ifndef SOFTARM_LIBS_TRANSPORT_MESSAGE_TOPIC_H_
#define SOFTARM_LIBS_TRANSPORT_MESSAGE_TOPIC_H_

#include <string_view>

#include "libs/transport/qos.h"
#include "proto/evaluation.pb.h"
#include "proto/metrics.pb.h"
#include "proto/policy.pb.h"
#include "proto/rig.pb.h"
#include "proto/transitions.pb.h"
#include "proto/weights.pb.h"

namespace softarm::transport {

template <class Msg>
struct MessageTraits;
template <>
struct MessageTraits<proto::TransitionBatch> {
  static constexpr Topic kTopic = Topic::kTransitions;
};
template <>
struct MessageTraits<proto::ActorWeights> {
  static constexpr Topic kTopic = Topic::kWeights;
};
template <>
struct MessageTraits<proto::Metrics> {
  static constexpr Topic kTopic = Topic::kMetrics;
};
template <>
struct MessageTraits<proto::EvaluationReport> {
  static constexpr Topic kTopic = Topic::kEvalReports;
};
template <>
struct MessageTraits<proto::PolicyRequest> {
  static constexpr Topic kTopic = Topic::kPolicyRequest;
};
template <>
struct MessageTraits<proto::PolicyReply> {
  static constexpr Topic kTopic = Topic::kPolicyReply;
};
template <>
struct MessageTraits<proto::RigCommand> {
  static constexpr Topic kTopic = Topic::kRigCommand;
};
template <>
struct MessageTraits<proto::RigState> {
  static constexpr Topic kTopic = Topic::kRigState;
};
template <>
struct MessageTraits<proto::RigControl> {
  static constexpr Topic kTopic = Topic::kRigControl;
};

// The envelope `kind` of the message type that travels on `topic`
// (the protobuf full name, e.g. "softarm.proto.ActorWeights").
std::string_view KindOf(Topic topic);

}  // namespace softarm::transport

#endif  // SOFTARM_LIBS_TRANSPORT_MESSAGE_TOPIC_H_
