// Typed publish/subscribe of the protobuf messages of proto/ over a Participant.
//
// Contract
// - Publisher<Msg> serializes a message and writes it on Msg's topic
//   (MessageTraits<Msg>::kTopic) with a per-publisher envelope sequence number starting
//   at 1. Publish() blocks under back-pressure (reliable keep-all topics: while the
//   readers' histories are full) at most the topic's max_blocking and returns false if
//   that ran out; it throws TransportError on other failures.
// - Subscriber<Msg> checks every received envelope before the user sees it:
//   per-sender sequence (duplicates dropped, gaps counted), payload size against the
//   topic ceiling (before parsing), envelope kind, then wire::Decode() (protobuf parse
//   and the message's validator). This is the one validation of a received message:
//   code behind a subscriber relies on it and does not check again.
//   A bad sample is dropped, counted per sender and reason (Stats()) and logged with rate
//   limiting; it never stops the subscriber.
// - Two delivery modes, chosen at construction:
//   * callback: the subscriber owns one dispatch thread that takes samples and calls the
//     callback, one sample at a time, in arrival order. The callback must not block for
//     long: while it runs, samples queue in the DDS reader and, on reliable keep-all
//     topics, eventually block the writers. Exceptions from it are caught, counted as
//     kCallbackError and logged. The destructor stops and joins the thread (do not
//     destroy a subscriber from inside its own callback).
//   * polling: no thread; Take() / WaitFor() drain on the caller's thread (one caller at
//     a time).
// - Lifetime: publishers and subscribers may outlive the Participant they were created
//   from (they share the vendor participant).
#ifndef SOFTARM_LIBS_TRANSPORT_PUBSUB_H_
#define SOFTARM_LIBS_TRANSPORT_PUBSUB_H_

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <thread>
#include <utility>
#include <vector>

#include "libs/transport/message_topic.h"
#include "libs/transport/reject_stats.h"
#include "libs/transport/transport.h"
#include "libs/wire/decode.h"
#include "libs/wire/limits.h"
#include "libs/wire/verdict.h"

namespace softarm::transport {

// What the transport knows about a delivered sample besides its content.
struct SampleMeta {
  std::string_view sender;  // opaque writer id, as in RejectStats
  std::uint64_t seq = 0;    // envelope sequence number
};

namespace internal {

// The message-independent part of a subscriber: envelope checks, counters, logging and
// the dispatch thread. `decode` parses and validates one payload and, when it accepts,
// hands the message on (to the callback or the Take() result).
class SubscriberCore {
 public:
  using Decode =
      std::function<wire::Verdict(std::span<const std::uint8_t> payload, const SampleMeta& meta)>;

  SubscriberCore(Participant& participant, Topic topic);
  ~SubscriberCore();
  SubscriberCore(const SubscriberCore&) = delete;
  SubscriberCore& operator=(const SubscriberCore&) = delete;

  // Starts the dispatch thread that calls Drain(decode) whenever data arrives.
  void StartDispatch(Decode decode);
  // Takes up to `max` raw samples on the calling thread; returns samples taken.
  std::size_t Drain(std::size_t max, const Decode& decode);
  bool WaitForData(std::chrono::nanoseconds timeout) { return reader_->WaitForData(timeout); }

  Topic topic() const { return topic_; }
  const wire::Limits& limits() const { return limits_; }
  RejectStats Stats() const { return counters_.Snapshot(); }
  std::size_t MatchedWriters() const { return reader_->MatchedWriters(); }
  bool WaitForMatched(std::size_t n, std::chrono::milliseconds timeout) const {
    return reader_->WaitForMatched(n, timeout);
  }

 private:
  void Handle(const RawSample& sample, const Decode& decode);
  void Stop();

  const Topic topic_;
  const std::string_view expected_kind_;
  const std::size_t max_payload_bytes_;
  const wire::Limits limits_;
  std::unique_ptr<RawReader> reader_;
  SequenceTracker sequence_;  // touched only by the draining thread
  RejectCounters counters_;
  std::atomic<bool> stop_{false};
  std::thread dispatch_;
};

class PublisherCore {
 public:
  PublisherCore(Participant& participant, Topic topic);
  // Writes `payload` with the next sequence number; see Publisher::Publish.
  bool Write(std::span<const std::uint8_t> payload);
  std::uint64_t last_seq() const { return seq_.load(); }
  RawWriter& writer() { return *writer_; }
  const RawWriter& writer() const { return *writer_; }

 private:
  const std::string_view kind_;
  std::unique_ptr<RawWriter> writer_;
  std::mutex mu_;  // keeps sequence numbers in write order across threads
  std::atomic<std::uint64_t> seq_{0};
};

}  // namespace internal

template <class Msg>
class Publisher {
 public:
  static constexpr Topic kTopic = MessageTraits<Msg>::kTopic;

  explicit Publisher(Participant& participant) : core_(participant, kTopic) {}

  // Serializes and sends `msg`. Thread-safe. Returns false when back-pressure outlasted
  // the topic's max_blocking (nothing was sent). Throws TransportError otherwise.
  bool Publish(const Msg& msg) {
    // One serialization buffer per thread: a 2 MB message is not reallocated per call.
    thread_local std::string buffer;
    if (!msg.SerializeToString(&buffer)) {
      throw TransportError("cannot serialize " + std::string(KindOf(kTopic)));
    }
    return core_.Write({reinterpret_cast<const std::uint8_t*>(buffer.data()), buffer.size()});
  }

  std::size_t MatchedReaders() const { return core_.writer().MatchedReaders(); }
  bool WaitForMatched(std::size_t count, std::chrono::milliseconds timeout) const {
    return core_.writer().WaitForMatched(count, timeout);
  }
  bool WaitForAcknowledgments(std::chrono::milliseconds timeout) {
    return core_.writer().WaitForAcknowledgments(timeout);
  }
  // Sequence number of the last envelope written (0: none yet).
  std::uint64_t last_seq() const { return core_.last_seq(); }

 private:
  internal::PublisherCore core_;
};

template <class Msg>
class Subscriber {
 public:
  static constexpr Topic kTopic = MessageTraits<Msg>::kTopic;
  using Callback = std::function<void(Msg&& msg, const SampleMeta& meta)>;

  // Polling mode: use Take() / WaitFor().
  explicit Subscriber(Participant& participant)
      : core_(std::make_unique<internal::SubscriberCore>(participant, kTopic)) {}

  // Callback mode: `callback` runs on the subscriber's dispatch thread (see contract).
  Subscriber(Participant& participant, Callback callback)
      : core_(std::make_unique<internal::SubscriberCore>(participant, kTopic)),
        callback_mode_(true) {
    core_->StartDispatch([limits = core_->limits(), cb = std::move(callback)](
                             std::span<const std::uint8_t> p, const SampleMeta& meta) {
      Msg msg;
      wire::Verdict verdict = wire::Decode(p, limits, &msg);
      if (verdict.ok) cb(std::move(msg), meta);
      return verdict;
    });
  }

  // Valid samples received so far, up to `max`, without blocking. Polling mode only
  // (throws TransportError in callback mode: the dispatch thread owns the reader).
  std::vector<Msg> Take(std::size_t max = std::numeric_limits<std::size_t>::max()) {
    if (callback_mode_) throw TransportError("Subscriber::Take() on a callback subscriber");
    std::vector<Msg> out;
    core_->Drain(max, [this, &out](std::span<const std::uint8_t> p, const SampleMeta&) {
      Msg msg;
      wire::Verdict verdict = wire::Decode(p, core_->limits(), &msg);
      if (verdict.ok) out.push_back(std::move(msg));
      return verdict;
    });
    return out;
  }

  // The next valid sample, waiting up to `timeout`; nullopt on timeout. Polling mode.
  std::optional<Msg> WaitFor(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (true) {
      std::vector<Msg> got = Take(1);
      if (!got.empty()) return std::move(got.front());
      const auto now = std::chrono::steady_clock::now();
      if (now >= deadline) return std::nullopt;
      core_->WaitForData(deadline - now);
    }
  }

  std::size_t MatchedWriters() const { return core_->MatchedWriters(); }
  bool WaitForMatched(std::size_t count, std::chrono::milliseconds timeout) const {
    return core_->WaitForMatched(count, timeout);
  }
  // Accepted / gap / rejected counters, in total and per sender.
  RejectStats Stats() const { return core_->Stats(); }

 private:
  std::unique_ptr<internal::SubscriberCore> core_;
  bool callback_mode_ = false;
};

}  // namespace softarm::transport

#endif  // SOFTARM_LIBS_TRANSPORT_PUBSUB_H_
