#include "libs/transport/qos.h"

namespace softarm::transport {
namespace {

constexpr std::size_t kMiB = 1u << 20;

}  // namespace

std::string_view TopicBaseName(Topic topic) {
  switch (topic) {
    case Topic::kTransitions:
      return "transitions";
    case Topic::kWeights:
      return "weights";
    case Topic::kMetrics:
      return "metrics";
    case Topic::kEvalReports:
      return "eval_reports";
    case Topic::kPolicyRequest:
      return "policy_request";
    case Topic::kPolicyReply:
      return "policy_reply";
    case Topic::kRigCommand:
      return "rig_command";
    case Topic::kRigState:
      return "rig_state";
    case Topic::kRigControl:
      return "rig_control";
  }
  return "unknown";
}

std::optional<Topic> ParseTopic(std::string_view name) {
  for (Topic topic : kAllTopics) {
    if (TopicBaseName(topic) == name) return topic;
  }
  return std::nullopt;
}

TopicQos DefaultQos(Topic topic) {
  TopicQos qos;
  switch (topic) {
    case Topic::kTransitions:
      // Keep-all on both sides: a reader that falls behind stops acknowledging, the
      // writer's 32 unacknowledged batches fill up and Write() blocks, so a worker slows
      // down instead of losing data (keep-last would silently overwrite batches).
      // Transient-local because discovery is asymmetric: a writer may see the learner's
      // reader before that reader knows the writer, and a volatile Cyclone reader then
      // starts after whatever the writer already sent (measured: the first 32 batches
      // lost); transient-local makes the reader fetch the writer's retained batches.
      qos.reliability = Reliability::kReliable;
      qos.durability = Durability::kTransientLocal;
      qos.history = History::kKeepAll;
      qos.depth = 128;
      qos.writer_depth = 32;
      qos.max_blocking = std::chrono::milliseconds(2000);
      qos.max_payload_bytes = 16 * kMiB;
      break;
    case Topic::kWeights:
      // Only the newest weights matter; transient-local hands them to late joiners.
      qos.durability = Durability::kTransientLocal;
      qos.depth = 1;
      qos.max_blocking = std::chrono::milliseconds(1000);
      qos.max_payload_bytes = 32 * kMiB;
      break;
    case Topic::kMetrics:
      qos.reliability = Reliability::kBestEffort;
      qos.depth = 16;
      qos.max_payload_bytes = 1 * kMiB;
      break;
    case Topic::kEvalReports:
      qos.durability = Durability::kTransientLocal;
      qos.depth = 32;
      qos.max_blocking = std::chrono::milliseconds(1000);
      qos.max_payload_bytes = 1 * kMiB;
      break;
    case Topic::kPolicyRequest:
      qos.depth = 64;
      qos.max_blocking = std::chrono::milliseconds(1000);
      qos.max_payload_bytes = 64 * 1024;
      break;
    case Topic::kPolicyReply:
      qos.depth = 16;
      qos.max_blocking = std::chrono::milliseconds(1000);
      qos.max_payload_bytes = 40 * kMiB;
      break;
    case Topic::kRigCommand:
      // One command per control step; a lock-step client waits for each answer, a
      // streaming one is served newest-first, so a short reliable history suffices and
      // never blocks a client for long (the rig's watchdog covers a lost client).
      qos.depth = 16;
      qos.max_blocking = std::chrono::milliseconds(20);
      qos.max_payload_bytes = 4 * 1024;
      break;
    case Topic::kRigState:
      // Every step's measurement matters to a recording client (drive, calibrate).
      qos.depth = 64;
      qos.max_blocking = std::chrono::milliseconds(20);
      qos.max_payload_bytes = 8 * 1024;
      break;
    case Topic::kRigControl:
      // E-stop and release: reliable, few, never dropped by depth.
      qos.depth = 16;
      qos.max_blocking = std::chrono::milliseconds(200);
      qos.max_payload_bytes = 4 * 1024;
      break;
  }
  if (qos.history == History::kKeepLast) qos.writer_depth = qos.depth;
  return qos;
}

}  // namespace softarm::transport
