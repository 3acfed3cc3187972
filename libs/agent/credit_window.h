// Credit-based flow control on the worker side of the transitions topic: a worker keeps
// at most `max_in_flight` batches that the learner has not yet taken, so data waiting in
// DDS queues (and the policy lag it causes) stays bounded instead of growing until the
// reader's history fills. The learner acknowledges, with its weights, the highest batch
// seq it took from each worker (ActorWeights.acks).
//
// Contract: Ack() may be called from any thread (the weights callback); MayPublish() from
// the worker's loop. MayPublish(seq) is true when fewer than max_in_flight batches before
// `seq` are unacknowledged, or when it has been refusing `seq` for stall_timeout (a lost
// learner must never deadlock a worker: it then behaves as without credits). A successor
// learner never took the batches its predecessor did not ack, so Release() (called when
// the worker switches to a new learner incarnation) writes them off at once instead of
// waiting out stall_timeout, and so does a learner's reader matched again after none was
// (ObserveMatchedReaders: a healed partition, whose acks come late). The timeout is then
// only for a learner that is gone, and can be long enough that a live learner the rate
// limiter holds back never trips it.
// A seq at or below the last ack (a restarted worker counting from 1 again) is always
// allowed. max_in_flight <= 0 disables the window. Never blocks, never throws.
#ifndef SOFTARM_LIBS_AGENT_CREDIT_WINDOW_H_
#define SOFTARM_LIBS_AGENT_CREDIT_WINDOW_H_

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <optional>

namespace softarm::agent {

class CreditWindow {
 public:
  using Clock = std::chrono::steady_clock;

  CreditWindow(int max_in_flight, std::chrono::milliseconds stall_timeout);

  // The learner's latest ack for this worker: the highest seq it has taken.
  void Ack(std::uint64_t seq) { acked_.store(seq, std::memory_order_relaxed); }
  // The learner's latest ack, or what the last write-off counted as acknowledged where
  // that is higher: until it has fetched the rest, the learner goes on acking what it
  // took before the cut, and that must not close the window again.
  std::uint64_t acked() const {
    return std::max(acked_.load(std::memory_order_relaxed),
                    written_off_.load(std::memory_order_relaxed));
  }

  // A new learner incarnation took over: every batch published so far counts as
  // acknowledged (the successor will not ack what its predecessor held), so the next
  // MayPublish() is true. Any thread.
  void Release() { release_.store(true, std::memory_order_relaxed); }

  // The transitions writer's matched-reader count, polled from the worker's loop. After
  // a partition the writer finds the learner's reader again, but the learner acks
  // nothing until it has discovered the writer in turn and fetched what the writer kept
  // (the topic is transient-local, keep-all), seconds later. So when a reader is matched
  // after none was, the window is written off as by Release() instead of waiting for
  // those acks or stall_timeout: the kept batches still arrive, and at most one more
  // window is in flight meanwhile. Returns true then. Worker's loop only.
  bool ObserveMatchedReaders(std::size_t count);
  // No reader was matched at the last ObserveMatchedReaders().
  bool readers_lost() const { return readers_lost_; }

  // Batches published before `seq` that the learner has not taken yet.
  std::uint64_t InFlight(std::uint64_t seq) const;

  // May batch `seq` be published at `now`? Counts refusals that ended by timeout.
  bool MayPublish(std::uint64_t seq, Clock::time_point now);
  std::uint64_t timeouts() const { return timeouts_; }

 private:
  int max_in_flight_;
  std::chrono::milliseconds stall_timeout_;
  std::atomic<std::uint64_t> acked_{0};
  std::atomic<bool> release_{false};
  std::atomic<std::uint64_t> written_off_{0};  // acked up to here by the last write-off
  std::uint64_t waiting_seq_ = 0;              // the seq being refused, 0 when none
  Clock::time_point waiting_since_;
  std::uint64_t timeouts_ = 0;
  bool readers_lost_ = false;  // none matched at the last ObserveMatchedReaders()
};

}  // namespace softarm::agent

#endif  // SOFTARM_LIBS_AGENT_CREDIT_WINDOW_H_
