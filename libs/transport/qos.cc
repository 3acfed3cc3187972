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
  }
  if (qos.history == History::kKeepLast) qos.writer_depth = qos.depth;
  return qos;
}

}  // namespace softarm::transport
