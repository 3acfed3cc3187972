#include "libs/transport/pubsub.h"

#include <spdlog/spdlog.h>

#include <exception>

namespace softarm::transport::internal {
namespace {

using wire::RejectReason;

// How long the dispatch thread sleeps in WaitForData before re-checking stop_; Wake()
// normally ends the wait at once, so this only bounds a lost wake-up.
constexpr auto kDispatchPoll = std::chrono::milliseconds(200);

}  // namespace

SubscriberCore::SubscriberCore(Participant& participant, Topic topic)
    : topic_(topic),
      expected_kind_(KindOf(topic)),
      max_payload_bytes_(participant.QosFor(topic).max_payload_bytes),
      limits_(participant.settings().limits),
      reader_(participant.CreateRawReader(topic)),
      counters_(topic) {}

SubscriberCore::~SubscriberCore() { Stop(); }

void SubscriberCore::Stop() {
  stop_.store(true);
  if (dispatch_.joinable()) {
    reader_->Wake();
    dispatch_.join();
  }
}

void SubscriberCore::StartDispatch(Decode decode) {
  dispatch_ = std::thread([this, decode = std::move(decode)] {
    while (!stop_.load()) {
      if (!reader_->WaitForData(kDispatchPoll)) continue;
      // Bounded batches keep the stop flag responsive under a continuous stream.
      while (!stop_.load() && Drain(256, decode) > 0) {
      }
    }
  });
}

std::size_t SubscriberCore::Drain(std::size_t max, const Decode& decode) {
  return reader_->Take(max, [&](const RawSample& sample) { Handle(sample, decode); });
}

void SubscriberCore::Handle(const RawSample& sample, const Decode& decode) {
  auto reject = [&](RejectReason reason, std::string_view detail) {
    counters_.Reject(sample.sender, reason);
    LogReject(topic_, sample.sender, reason, detail);
  };
  // The sequence belongs to the envelope, so it is tracked for every sample, even one
  // whose payload is refused below (otherwise a refused sample would look like a gap).
  const SequenceTracker::Result seq = sequence_.Observe(sample.sender, sample.seq);
  if (seq.outcome == SequenceTracker::Outcome::kDuplicate) {
    reject(RejectReason::kDuplicate, "seq " + std::to_string(sample.seq));
    return;
  }
  if (seq.outcome == SequenceTracker::Outcome::kGap) counters_.Gap(sample.sender, seq.missing);
  // Cheap envelope checks next: an oversized or foreign payload is never parsed.
  if (sample.payload.size() > max_payload_bytes_) {
    reject(RejectReason::kOversized, std::to_string(sample.payload.size()) + " bytes");
    return;
  }
  if (sample.kind != expected_kind_) {
    reject(RejectReason::kWrongKind, "kind '" + std::string(sample.kind) + "'");
    return;
  }
  wire::Verdict verdict;
  try {
    verdict = decode(sample.payload, SampleMeta{sample.sender, sample.seq});
  } catch (const std::exception& e) {
    reject(RejectReason::kCallbackError, e.what());
    return;
  } catch (...) {
    reject(RejectReason::kCallbackError, "unknown exception");
    return;
  }
  if (verdict.ok) {
    counters_.Accept(sample.sender);
  } else {
    reject(verdict.reason, verdict.detail);
  }
}

PublisherCore::PublisherCore(Participant& participant, Topic topic)
    : kind_(KindOf(topic)), writer_(participant.CreateRawWriter(topic)) {}

bool PublisherCore::Write(std::span<const std::uint8_t> payload) {
  std::lock_guard lock(mu_);
  const std::uint64_t seq = seq_.load() + 1;
  if (!writer_->Write(seq, kind_, payload)) return false;  // seq not consumed: no gap
  seq_.store(seq);
  return true;
}

}  // namespace softarm::transport::internal
