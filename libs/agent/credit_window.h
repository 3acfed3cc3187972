// Credit-based flow control on the worker side of the transitions topic: a worker keeps
// at most `max_in_flight` transitions in batches that the learner has not yet taken, so
// the data waiting in DDS queues (and the policy lag it causes) stays bounded in size,
// not merely in batches: one 26 112-transition burst costs as much credit as 51 batches
// of 512. The learner acknowledges, with its weights, the highest batch seq it took from
// each worker (ActorWeights.acks).
//
// Contract: Ack() and Release() may be called from any thread (the weights callback);
// everything else from the worker's loop. The loop calls Sent(seq, n) for every batch it
// published (seqs increasing). MayPublish(seq, n) is true when the window is empty, or
// when the unacknowledged transitions plus `n` fit in max_in_flight, or when it has been
// refusing `seq` for stall_timeout (a lost learner must never deadlock a worker: it then
// behaves as without credits). A batch larger than the window goes alone (the worker
// splits bursts into batches of worker.batch_transitions, which the configuration keeps
// within the window). A successor learner never took the batches its predecessor did not
// ack, so Release() (called when the worker switches to a new learner incarnation)
// writes every batch sent so far off at once instead of waiting out stall_timeout, and
// so does a learner's reader matched again after none was (ObserveMatchedReaders: a
// healed partition, whose acks come late). The timeout is then only for a learner that
// is gone, and can be long enough that a live learner the rate limiter holds back never
// trips it. A batch at or below the last ack (a restarted worker counting from 1 again
// while the learner still acks its previous life's seq) counts as taken.
// max_in_flight <= 0 disables the window. Never blocks, never throws (except
// std::bad_alloc).
#ifndef SOFTARM_LIBS_AGENT_CREDIT_WINDOW_H_
#define SOFTARM_LIBS_AGENT_CREDIT_WINDOW_H_

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <utility>

namespace softarm::agent {

class CreditWindow {
 public:
  using Clock = std::chrono::steady_clock;

  // max_in_flight: transitions published and not yet taken (<= 0: no window).
  CreditWindow(std::int64_t max_in_flight, std::chrono::milliseconds stall_timeout);

  // The learner's latest ack for this worker: the highest seq it has taken.
  void Ack(std::uint64_t seq) { acked_.store(seq, std::memory_order_relaxed); }
  // The learner's latest ack, or what the last write-off counted as acknowledged where
  // that is higher: until it has fetched the rest, the learner goes on acking what it
  // took before the cut, and that must not close the window again.
  std::uint64_t acked() const {
    return std::max(acked_.load(std::memory_order_relaxed),
                    written_off_.load(std::memory_order_relaxed));
  }

  // A new learner incarnation took over: every batch sent so far counts as acknowledged
  // (the successor will not ack what its predecessor held), so the next MayPublish() is
  // true. Any thread.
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

  // Batch `seq` of `transitions` was published.
  void Sent(std::uint64_t seq, std::int64_t transitions);
  // Transitions, and batches, sent that the learner has not taken yet.
  std::int64_t InFlight() const;
  std::size_t InFlightBatches() const;

  // May batch `seq` of `transitions` be published at `now`? Counts refusals that ended
  // by timeout.
  bool MayPublish(std::uint64_t seq, std::int64_t transitions, Clock::time_point now);
  std::uint64_t timeouts() const { return timeouts_; }

 private:
  void Prune();  // drops sent batches at or below acked()

  std::int64_t max_in_flight_;
  std::chrono::milliseconds stall_timeout_;
  std::atomic<std::uint64_t> acked_{0};
  std::atomic<bool> release_{false};
  std::atomic<std::uint64_t> written_off_{0};  // acked up to here by the last write-off
  std::deque<std::pair<std::uint64_t, std::int64_t>> sent_;  // (seq, transitions), unacked
  std::uint64_t last_sent_ = 0;
  std::uint64_t waiting_seq_ = 0;  // the seq being refused, 0 when none
  Clock::time_point waiting_since_;
  std::uint64_t timeouts_ = 0;
  bool readers_lost_ = false;  // none matched at the last ObserveMatchedReaders()
};

}  // namespace softarm::agent

#endif  // SOFTARM_LIBS_AGENT_CREDIT_WINDOW_H_
