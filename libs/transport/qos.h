// Topics of the system and the QoS profile each one uses, in vendor-neutral terms.
//
// Contract: pure data, no I/O, nothing blocks or fails; both backends map TopicQos onto
// their own QoS objects, so this table is the single source of truth for topic QoS
// (docs/transport.md repeats it with the reasons).
//
// | topic          | reliability | durability      | history        | why |
// |----------------|-------------|-----------------|----------------|--------------------------------|
// | transitions    | reliable    | transient-local | keep all, 128  | no batch may be lost; a full
// | |                |             |                 | (reader), 32   | reader blocks the worker |
// |                |             |                 | (writer)       | (back-pressure), never drops;
// | |                |             |                 |                | TL: no loss at discovery
// time  | | weights        | reliable    | transient-local | keep last 1    | late joiner gets
// latest at once| | metrics        | best effort | volatile        | keep last 16   | next snapshot
// supersedes       | | eval_reports   | reliable    | transient-local | keep last 32   | late
// watcher sees recent ones  | | policy_request | reliable    | volatile        | keep last 64   |
// correlated by request_id       | | policy_reply   | reliable    | volatile        | keep last 16
// | correlated by request_id       |
#ifndef SOFTARM_LIBS_TRANSPORT_QOS_H_
#define SOFTARM_LIBS_TRANSPORT_QOS_H_

#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>

namespace softarm::transport {

enum class Topic {
  kTransitions = 0,
  kWeights = 1,
  kMetrics = 2,
  kEvalReports = 3,
  kPolicyRequest = 4,
  kPolicyReply = 5,
  kRigCommand = 6,
  kRigState = 7,
  kRigControl = 8,
};
inline constexpr std::size_t kTopicCount = 9;
inline constexpr std::array<Topic, kTopicCount> kAllTopics = {
    Topic::kTransitions, Topic::kWeights,       Topic::kMetrics,
    Topic::kEvalReports, Topic::kPolicyRequest, Topic::kPolicyReply,
    Topic::kRigCommand,  Topic::kRigState,      Topic::kRigControl};

// "transitions", "weights", "metrics", "eval_reports", "policy_request", "policy_reply",
// "rig_command", "rig_state", "rig_control".
std::string_view TopicBaseName(Topic topic);
std::optional<Topic> ParseTopic(std::string_view name);

enum class Reliability { kBestEffort, kReliable };
enum class Durability { kVolatile, kTransientLocal };
enum class History { kKeepLast, kKeepAll };

struct TopicQos {
  Reliability reliability = Reliability::kReliable;
  Durability durability = Durability::kVolatile;
  History history = History::kKeepLast;
  // Keep-last depth, or with keep-all the resource limit (max samples held) of the
  // reader; a full keep-all reader stops acknowledging, which blocks the writer.
  std::int32_t depth = 1;
  // Keep-all writers: samples held until acknowledged before Write() blocks.
  std::int32_t writer_depth = 1;
  // Longest time Write() blocks under back-pressure before it gives up.
  std::chrono::milliseconds max_blocking{100};
  // Received payloads above this are dropped unparsed.
  std::size_t max_payload_bytes = 1u << 20;
};

// The profile of the table above.
TopicQos DefaultQos(Topic topic);

}  // namespace softarm::transport

#endif  // SOFTARM_LIBS_TRANSPORT_QOS_H_
