// Bookkeeping of what a subscriber received: per-sender envelope sequence tracking, the
// accept/reject counters that services publish as metrics, and rate-limited logging of
// rejects. The reasons themselves are wire::RejectReason (libs/wire/verdict.h).
//
// Contract
// - SequenceTracker classifies per-sender envelope sequence numbers (gaps counted and
//   accepted; duplicates and reordered samples dropped). RejectCounters accumulates the
//   outcome per reason and per sender; RejectStats is its snapshot.
// - Nothing here blocks or throws (except std::bad_alloc).
// - Threading: SequenceTracker is not thread-safe (one per subscriber, used by its
//   draining thread); RejectCounters and LogReject are thread-safe.
#ifndef SOFTARM_LIBS_TRANSPORT_REJECT_STATS_H_
#define SOFTARM_LIBS_TRANSPORT_REJECT_STATS_H_

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "libs/transport/qos.h"
#include "libs/wire/verdict.h"
#include "proto/metrics.pb.h"

namespace softarm::transport {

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
  std::array<std::uint64_t, wire::kRejectReasonCount> rejected{};
};

struct RejectStats {
  Topic topic = Topic::kTransitions;
  std::uint64_t accepted = 0;
  std::uint64_t gaps = 0;
  std::uint64_t missing = 0;
  std::array<std::uint64_t, wire::kRejectReasonCount> rejected{};
  std::vector<SenderStats> senders;  // sorted by sender id

  std::uint64_t rejected_total() const;
  std::uint64_t rejected_for(wire::RejectReason reason) const {
    return rejected[static_cast<std::size_t>(reason)];
  }
};

// Thread-safe accumulator behind a subscriber's RejectStats.
class RejectCounters {
 public:
  explicit RejectCounters(Topic topic) : topic_(topic) {}
  void Accept(std::string_view sender);
  void Gap(std::string_view sender, std::uint64_t missing);
  void Reject(std::string_view sender, wire::RejectReason reason);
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
// reason (the line says how many were suppressed meanwhile).
void LogReject(Topic topic, std::string_view sender, wire::RejectReason reason,
               std::string_view detail);

}  // namespace softarm::transport

#endif  // SOFTARM_LIBS_TRANSPORT_REJECT_STATS_H_
