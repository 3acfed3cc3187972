// What a learner has taken of each worker's transition batches, so that it takes each
// batch once however often the transport delivers it.
//
// Why: the transitions topic is reliable, transient-local and keep-all, so a worker's
// writer keeps its newest batches and hands them again to any reader it (re)discovers.
// After a partition longer than the leases the learner's reader is such a reader, and
// the transport's per-writer sequence check only catches the copies while it knows the
// writer under the same id; a copy that passes it is a batch taken twice (the fault
// test counted 89 batches taken of 66 published). A batch is named by (worker id,
// worker incarnation, seq): seq counts from 1 in each worker process, the incarnation
// (ProcessIdentity.incarnation of that process) tells a restarted worker from a copy.
//
// Contract: Take() returns true the first time a (worker, incarnation, seq) is offered
// and for every seq above the highest taken of that worker incarnation (gaps are the
// transport's to count); false for a seq at or below it (a copy: the caller drops it
// and counts it). A batch without an incarnation (a worker built before the field)
// is always taken. Per worker id at most kIncarnationsKept incarnations are
// remembered (the oldest forgotten), so memory stays bounded over restarts. Not
// thread-safe (the learner's loop owns it); never throws except std::bad_alloc.
#ifndef SOFTARM_LIBS_AGENT_BATCH_LEDGER_H_
#define SOFTARM_LIBS_AGENT_BATCH_LEDGER_H_

#include <cstdint>
#include <deque>
#include <map>
#include <string>
#include <string_view>
#include <utility>

namespace softarm::agent {

class BatchLedger {
 public:
  static constexpr std::size_t kIncarnationsKept = 8;

  // True: a batch not taken before (take it); false: a copy of one taken already.
  bool Take(std::string_view worker, std::string_view incarnation, std::uint64_t seq);
  // Copies refused so far, in total and for one worker id.
  std::uint64_t copies() const { return copies_; }
  std::uint64_t copies(const std::string& worker) const;

 private:
  struct Worker {
    // (incarnation, highest seq taken), oldest incarnation first.
    std::deque<std::pair<std::string, std::uint64_t>> incarnations;
    std::uint64_t copies = 0;
  };
  std::map<std::string, Worker, std::less<>> workers_;
  std::uint64_t copies_ = 0;
};

}  // namespace softarm::agent

#endif  // SOFTARM_LIBS_AGENT_BATCH_LEDGER_H_
