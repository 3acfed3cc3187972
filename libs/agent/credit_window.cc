#include "libs/agent/credit_window.h"

namespace softarm::agent {

CreditWindow::CreditWindow(std::int64_t max_in_flight, std::chrono::milliseconds stall_timeout)
    : max_in_flight_(max_in_flight), stall_timeout_(stall_timeout) {}

void CreditWindow::Sent(std::uint64_t seq, std::int64_t transitions) {
  // A restarted worker's seqs start below what its window already holds: never here, as
  // each process has its own window, but keep the queue ordered whatever the caller does.
  if (seq <= last_sent_) sent_.clear();
  sent_.emplace_back(seq, transitions);
  last_sent_ = seq;
  Prune();
}

void CreditWindow::Prune() {
  const std::uint64_t acked = this->acked();
  while (!sent_.empty() && sent_.front().first <= acked) sent_.pop_front();
}

std::int64_t CreditWindow::InFlight() const {
  const std::uint64_t acked = this->acked();
  std::int64_t total = 0;
  for (const auto& [seq, n] : sent_) total += seq > acked ? n : 0;
  return total;
}

std::size_t CreditWindow::InFlightBatches() const {
  const std::uint64_t acked = this->acked();
  std::size_t total = 0;
  for (const auto& [seq, n] : sent_) total += seq > acked;
  return total;
}

bool CreditWindow::ObserveMatchedReaders(std::size_t count) {
  if (count == 0) {
    readers_lost_ = true;
    return false;
  }
  if (!readers_lost_) return false;
  readers_lost_ = false;
  Release();
  return true;
}

bool CreditWindow::MayPublish(std::uint64_t seq, std::int64_t transitions, Clock::time_point now) {
  if (release_.exchange(false, std::memory_order_relaxed) && last_sent_ > acked()) {
    written_off_.store(last_sent_, std::memory_order_relaxed);
  }
  Prune();
  const std::int64_t in_flight = InFlight();
  if (max_in_flight_ <= 0 || in_flight == 0 || in_flight + transitions <= max_in_flight_) {
    waiting_seq_ = 0;
    return true;
  }
  if (waiting_seq_ != seq) {
    waiting_seq_ = seq;
    waiting_since_ = now;
    return false;
  }
  if (now - waiting_since_ >= stall_timeout_) {
    ++timeouts_;
    waiting_seq_ = 0;
    return true;
  }
  return false;
}

}  // namespace softarm::agent
