#include "libs/agent/credit_window.h"

namespace softarm::agent {

CreditWindow::CreditWindow(int max_in_flight, std::chrono::milliseconds stall_timeout)
    : max_in_flight_(max_in_flight), stall_timeout_(stall_timeout) {}

std::uint64_t CreditWindow::InFlight(std::uint64_t seq) const {
  const std::uint64_t acked = this->acked();
  // seq - 1 batches were published before seq; a restarted worker's seq may be below the
  // ack of its previous life.
  return seq > acked + 1 ? seq - 1 - acked : 0;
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

bool CreditWindow::MayPublish(std::uint64_t seq, Clock::time_point now) {
  if (release_.exchange(false, std::memory_order_relaxed) && seq > acked() + 1) {
    written_off_.store(seq - 1, std::memory_order_relaxed);
  }
  if (max_in_flight_ <= 0 || InFlight(seq) < static_cast<std::uint64_t>(max_in_flight_)) {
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
