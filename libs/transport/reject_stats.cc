#include "libs/transport/reject_stats.h"

#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>

namespace softarm::transport {

using wire::kRejectReasonCount;
using wire::RejectReason;

SequenceTracker::Result SequenceTracker::Observe(std::string_view sender, std::uint64_t seq) {
  auto it = last_.find(std::string(sender));
  if (it == last_.end()) {
    last_.emplace(std::string(sender), seq);
    return {};
  }
  if (seq <= it->second) return {Outcome::kDuplicate, 0};
  const std::uint64_t missing = seq - it->second - 1;
  it->second = seq;
  if (missing > 0) return {Outcome::kGap, missing};
  return {};
}

std::uint64_t RejectStats::rejected_total() const {
  std::uint64_t total = 0;
  for (std::uint64_t r : rejected) total += r;
  return total;
}

SenderStats& RejectCounters::SenderLocked(std::string_view sender) {
  auto it = senders_.find(sender);
  if (it == senders_.end()) {
    it = senders_.emplace(std::string(sender), SenderStats{}).first;
    it->second.sender = std::string(sender);
  }
  return it->second;
}

void RejectCounters::Accept(std::string_view sender) {
  std::lock_guard lock(mu_);
  ++totals_.accepted;
  ++SenderLocked(sender).accepted;
}

void RejectCounters::Gap(std::string_view sender, std::uint64_t missing) {
  std::lock_guard lock(mu_);
  ++totals_.gaps;
  totals_.missing += missing;
  SenderStats& s = SenderLocked(sender);
  ++s.gaps;
  s.missing += missing;
}

void RejectCounters::Reject(std::string_view sender, RejectReason reason) {
  const auto i = static_cast<std::size_t>(reason);
  std::lock_guard lock(mu_);
  ++totals_.rejected[i];
  ++SenderLocked(sender).rejected[i];
}

RejectStats RejectCounters::Snapshot() const {
  std::lock_guard lock(mu_);
  RejectStats out = totals_;
  out.topic = topic_;
  out.senders.clear();
  for (const auto& [name, stats] : senders_) out.senders.push_back(stats);
  return out;
}

void AppendRejectCounters(const RejectStats& stats, std::string_view prefix,
                          proto::Metrics* metrics) {
  const std::string base = std::string(prefix) + "." + std::string(TopicBaseName(stats.topic));
  auto add = [&](const std::string& name, std::uint64_t value) {
    proto::Counter* c = metrics->add_counters();
    c->set_name(name);
    c->set_unit("samples");
    c->set_value(value);
  };
  add(base + ".accepted", stats.accepted);
  add(base + ".gaps", stats.gaps);
  add(base + ".missing", stats.missing);
  for (std::size_t i = 0; i < kRejectReasonCount; ++i) {
    add(base + ".rejected." + std::string(wire::RejectReasonName(static_cast<RejectReason>(i))),
        stats.rejected[i]);
  }
}

void LogReject(Topic topic, std::string_view sender, RejectReason reason, std::string_view detail) {
  // One slot per (topic, reason): a flood of one kind of bad sample costs one line per
  // second, and does not hide a different problem on another topic.
  static std::array<std::atomic<std::int64_t>, kTopicCount * kRejectReasonCount> last_ns{};
  static std::array<std::atomic<std::uint64_t>, kTopicCount * kRejectReasonCount> suppressed{};
  const std::size_t slot =
      static_cast<std::size_t>(topic) * kRejectReasonCount + static_cast<std::size_t>(reason);
  const std::int64_t now = std::chrono::duration_cast<std::chrono::nanoseconds>(
                               std::chrono::steady_clock::now().time_since_epoch())
                               .count();
  std::int64_t last = last_ns[slot].load(std::memory_order_relaxed);
  if ((last != 0 && now - last < 1'000'000'000) ||
      !last_ns[slot].compare_exchange_strong(last, now, std::memory_order_relaxed)) {
    suppressed[slot].fetch_add(1, std::memory_order_relaxed);
    return;
  }
  const std::uint64_t skipped = suppressed[slot].exchange(0, std::memory_order_relaxed);
  spdlog::warn("transport: dropped {} sample from {}: {} ({}){}", TopicBaseName(topic), sender,
               wire::RejectReasonName(reason), detail,
               skipped ? fmt::format(" [+{} similar suppressed]", skipped) : std::string());
}

}  // namespace softarm::transport
