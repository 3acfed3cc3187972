#include "libs/transport/message_topic.h"

namespace softarm::transport {

std::string_view KindOf(Topic topic) {
  switch (topic) {
    case Topic::kTransitions:
      return "softarm.proto.TransitionBatch";
    case Topic::kWeights:
      return "softarm.proto.ActorWeights";
    case Topic::kMetrics:
      return "softarm.proto.Metrics";
    case Topic::kEvalReports:
      return "softarm.proto.EvaluationReport";
    case Topic::kPolicyRequest:
      return "softarm.proto.PolicyRequest";
    case Topic::kPolicyReply:
      return "softarm.proto.PolicyReply";
    case Topic::kRigCommand:
      return "softarm.proto.RigCommand";
    case Topic::kRigState:
      return "softarm.proto.RigState";
    case Topic::kRigControl:
      return "softarm.proto.RigControl";
  }
  return "";
}

}  // namespace softarm::transport
