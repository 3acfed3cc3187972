// Validation of received samples, reject reasons, per-sender sequence tracking and the
// counters that services publish as metrics.
//
// Contract
// - What it does: Validate*() check one parsed message against its schema (schema
//   version, array sizes consistent with declared dims/count, network layer shapes and
//   chaining, every float finite, actions in [-1, 1], rewards within ValidationLimits).
//   SequenceTracker classifies per-sender envelope sequence numbers (gaps counted and
//   accepted; duplicates and reordered samples dropped). RejectCounters accumulates the
//   outcome per reason and per sender; RejectStats is its snapshot.
// - Nothing here blocks or throws (except std::bad_alloc); a bad message yields a
//   Verdict naming the reason and a short detail.
// - Threading: the free functions are pure. SequenceTracker is not thread-safe (one
//   per subscriber, used by its draining thread); RejectCounters is thread-safe.
#ifndef SOFTARM_LIBS_TRANSPORT_VALIDATION_H_
#define SOFTARM_LIBS_TRANSPORT_VALIDATION_H_

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "libs/transport/transport.h"
#include "proto/evaluation.pb.h"
#include "proto/metrics.pb.h"
#include "proto/network.pb.h"
#include "proto/policy.pb.h"
#include "proto/transitions.pb.h"
#include "proto/weights.pb.h"

namespace softarm::transport {

// schema_version every message of proto/ currently carries; readers refuse others.
inline constexpr std::uint32_t kSchemaVersion = 1;
// proto::Network::format_version this code understands.
inline constexpr std::uint32_t kNetworkFormatVersion = 1;

enum class RejectReason : std::uint8_t {
  kOversized = 0,     // payload above the topic's ceiling (checked before parsing)
  kUnparsable,        // protobuf parse failed
  kBadSchemaVersion,  // schema_version (or Network.format_version) unknown
  kBadShape,          // array sizes, dims, layer shapes or required ids inconsistent
  kNonFinite,         // NaN or infinity in a float/double field
  kOutOfBounds,       // action outside [-1, 1], reward outside limits, flag not 0/1, ...
  kDuplicate,         // envelope seq not above the sender's last (duplicate/reordered)
  kWrongKind,         // envelope kind is not the topic's message type
  kCallbackError,     // the user callback threw (counted, process keeps running)
};
inline constexpr std::size_t kRejectReasonCount = 9;

// "oversized", "unparsable", "bad_schema_version", "bad_shape", "non_finite",
// "out_of_bounds", "duplicate", "wrong_kind", "callback_error".
std::string_view RejectReasonName(RejectReason reason);

struct Verdict {
  bool ok = true;
  RejectReason reason = RejectReason::kBadShape;
  std::string detail;  // empty when ok

  static Verdict Ok() { return {}; }
  static Verdict Reject(RejectReason reason, std::string detail) {
    return {false, reason, std::move(detail)};
  }
};

Verdict ValidateNetwork(const proto::Network& network, const ValidationLimits& limits);
Verdict ValidateTransitionBatch(const proto::TransitionBatch& batch,
                                const ValidationLimits& limits);
Verdict ValidateActorWeights(const proto::ActorWeights& weights, const ValidationLimits& limits);
Verdict ValidateMetrics(const proto::Metrics& metrics, const ValidationLimits& limits);
Verdict ValidateEvaluationReport(const proto::EvaluationReport& report,
                                 const ValidationLimits& limits);
Verdict ValidatePolicyRequest(const proto::PolicyRequest& request, const ValidationLimits& limits);
Verdict ValidatePolicyReply(const proto::PolicyReply& reply, const ValidationLimits& limits);

// Maps each message type to its topic and validator; the typed Publisher/Subscriber use
// it, so a message can only travel on its own topic.
template <class Msg>
struct MessageTraits;
template <>
struct MessageTraits<proto::TransitionBatch> {
  static constexpr Topic kTopic = Topic::kTransitions;
  static Verdict Validate(const proto::TransitionBatch& m, const ValidationLimits& l) {
    return ValidateTransitionBatch(m, l);
  }
};
template <>
struct MessageTraits<proto::ActorWeights> {
  static constexpr Topic kTopic = Topic::kWeights;
  static Verdict Validate(const proto::ActorWeights& m, const ValidationLimits& l) {
    return ValidateActorWeights(m, l);
  }
};
template <>
struct MessageTraits<proto::Metrics> {
  static constexpr Topic kTopic = Topic::kMetrics;
  static Verdict Validate(const proto::Metrics& m, const ValidationLimits& l) {
    return ValidateMetrics(m, l);
  }
};
template <>
struct MessageTraits<proto::EvaluationReport> {
  static constexpr Topic kTopic = Topic::kEvalReports;
  static Verdict Validate(const proto::EvaluationReport& m, const ValidationLimits& l) {
    return ValidateEvaluationReport(m, l);
  }
};
template <>
struct MessageTraits<proto::PolicyRequest> {
  static constexpr Topic kTopic = Topic::kPolicyRequest;
  static Verdict Validate(const proto::PolicyRequest& m, const ValidationLimits& l) {
    return ValidatePolicyRequest(m, l);
  }
};
template <>
struct MessageTraits<proto::PolicyReply> {
  static constexpr Topic kTopic = Topic::kPolicyReply;
  static Verdict Validate(const proto::PolicyReply& m, const ValidationLimits& l) {
    return ValidatePolicyReply(m, l);
  }
};

// The envelope `kind` of the message type that travels on `topic`
// (the protobuf full name, e.g. "softarm.proto.ActorWeights").
std::string_view KindOf(Topic topic);

// Per-sender envelope sequence numbers. The first sample from a sender sets its
// baseline (a late joiner does not count the history it missed as a gap).
class SequenceTracker {
 public:
  enum class Outcome { kInOrder, kGap, kDuplicate };
  struct Result {
    Outcome outcome = Outcome::kInOrder;
    std::uint64_t missing = 0;  // samples skipped, for kGap
  };
  Result Observe(std::string_view sender, std::uint64_t seq);

 private:
  std::unordered_map<std::string, std::uint64_t> last_;
};

struct SenderStats {
  std::string sender;
  std::uint64_t accepted = 0;
  std::uint64_t gaps = 0;     // gap events
  std::uint64_t missing = 0;  // samples skipped over all gaps
  std::array<std::uint64_t, kRejectReasonCount> rejected{};
};

struct RejectStats {
  Topic topic = Topic::kTransitions;
  std::uint64_t accepted = 0;
  std::uint64_t gaps = 0;
  std::uint64_t missing = 0;
  std::array<std::uint64_t, kRejectReasonCount> rejected{};
  std::vector<SenderStats> senders;  // sorted by sender id

  std::uint64_t rejected_total() const;
  std::uint64_t rejected_for(RejectReason reason) const {
    return rejected[static_cast<std::size_t>(reason)];
  }
};

// Thread-safe accumulator behind a subscriber's RejectStats.
class RejectCounters {
 public:
  explicit RejectCounters(Topic topic) : topic_(topic) {}
  void Accept(std::string_view sender);
  void Gap(std::string_view sender, std::uint64_t missing);
  void Reject(std::string_view sender, RejectReason reason);
  RejectStats Snapshot() const;

 private:
  SenderStats& SenderLocked(std::string_view sender);

  const Topic topic_;
  mutable std::mutex mu_;
  RejectStats totals_;
  std::map<std::string, SenderStats, std::less<>> senders_;
};

// Appends counters "<prefix>.<topic>.accepted", ".gaps", ".missing" and
// ".rejected.<reason>" (unit "samples") to `metrics`, ready to publish.
void AppendRejectCounters(const RejectStats& stats, std::string_view prefix,
                          proto::Metrics* metrics);

// Logs one rejected sample through spdlog, at most one line per second per topic and
// reason (the line says how many were suppressed meanwhile). Thread-safe.
void LogReject(Topic topic, std::string_view sender, RejectReason reason, std::string_view detail);

}  // namespace softarm::transport

#endif  // SOFTARM_LIBS_TRANSPORT_VALIDATION_H_
