// A one-slot mailbox that keeps only the newest versioned value: the hand-over of actor
// weights from a subscriber's dispatch thread to an app's loop (worker, evaluator).
//
// Contract: Put() keeps the value when it is newer (T::version()) than the one waiting,
// else drops it as stale or duplicate; Replace() keeps it unconditionally; every Put()
// and Replace() is counted. TakeNewerThan() takes the
// waiting value only when it is newer than what the caller already has. WaitTake() blocks
// up to its timeout for a value. Thread-safe; nothing fails.
#ifndef SOFTARM_SERVICES_COMMON_LATEST_MAILBOX_H_
#define SOFTARM_SERVICES_COMMON_LATEST_MAILBOX_H_

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>
#include <utility>

namespace softarm::services {

template <class T>
class LatestMailbox {
 public:
  // Returns whether `value` was kept (false: not newer than the waiting one).
  bool Put(T&& value) {
    std::lock_guard lock(mu_);
    ++received_;
    if (latest_ && latest_->version() >= value.version()) return false;
    latest_ = std::move(value);
    cv_.notify_all();
    return true;
  }

  // Keeps `value` whatever its version (a new learner incarnation counts from its own
  // checkpoint, possibly below the last version of its predecessor).
  void Replace(T&& value) {
    std::lock_guard lock(mu_);
    ++received_;
    latest_ = std::move(value);
    cv_.notify_all();
  }
  // The waiting value if its version is above `version`; the slot is then empty.
  std::optional<T> TakeNewerThan(std::uint64_t version) {
    std::lock_guard lock(mu_);
    if (!latest_ || latest_->version() <= version) return std::nullopt;
    return TakeLocked();
  }

  // Waits up to `timeout` for a value and takes it; nullopt on timeout.
  std::optional<T> WaitTake(std::chrono::milliseconds timeout) {
    std::unique_lock lock(mu_);
    cv_.wait_for(lock, timeout, [this] { return latest_.has_value(); });
    return TakeLocked();
  }

  // Put() calls so far, kept or not.
  std::uint64_t received() const {
    std::lock_guard lock(mu_);
    return received_;
  }

 private:
  std::optional<T> TakeLocked() {
    std::optional<T> out = std::move(latest_);
    latest_.reset();
    return out;
  }

  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::optional<T> latest_;
  std::uint64_t received_ = 0;
};

}  // namespace softarm::services

#endif  // SOFTARM_SERVICES_COMMON_LATEST_MAILBOX_H_
