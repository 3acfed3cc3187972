// Publishes the newest actor weights offered to it from its own thread, so a 2 MB
// broadcast never stalls the learner's updates.
//
// Contract: Offer() never blocks for the network: an offer not yet sent is replaced by
// the next one (only the newest weights matter). Drain() waits, up to its timeout, until
// everything offered is published and acknowledged. The destructor publishes nothing
// more than the offer in progress and joins the thread. Thread-safe.
#ifndef SOFTARM_SERVICES_LEARNER_WEIGHTS_BROADCASTER_H_
#define SOFTARM_SERVICES_LEARNER_WEIGHTS_BROADCASTER_H_

#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>
#include <thread>

#include "libs/transport/pubsub.h"

namespace softarm::services {

class WeightsBroadcaster {
 public:
  explicit WeightsBroadcaster(transport::Participant& participant)
      : publisher_(participant), thread_([this] { Loop(); }) {}
  ~WeightsBroadcaster() {
    {
      std::lock_guard lock(mu_);
      stop_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
  WeightsBroadcaster(const WeightsBroadcaster&) = delete;
  WeightsBroadcaster& operator=(const WeightsBroadcaster&) = delete;

  void Offer(proto::ActorWeights w) {
    {
      std::lock_guard lock(mu_);
      next_ = std::move(w);
    }
    cv_.notify_all();
  }

  std::uint64_t published() const { return published_.load(); }

  void Drain(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      {
        std::lock_guard lock(mu_);
        if (!next_ && !busy_) break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    publisher_.WaitForAcknowledgments(timeout);
  }

 private:
  void Loop() {
    std::unique_lock lock(mu_);
    while (true) {
      cv_.wait(lock, [this] { return stop_ || next_.has_value(); });
      if (!next_) return;
      proto::ActorWeights w = std::move(*next_);
      next_.reset();
      busy_ = true;
      lock.unlock();
      if (publisher_.Publish(w)) {
        published_.fetch_add(1);
        spdlog::debug("learner: published weights v{} ({} updates, {} acks)", w.version(),
                      w.updates(), w.acks_size());
      } else {
        spdlog::debug("learner: weights v{} not sent (back-pressure)", w.version());
      }
      lock.lock();
      busy_ = false;
      if (stop_ && !next_) return;
    }
  }

  transport::Publisher<proto::ActorWeights> publisher_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::optional<proto::ActorWeights> next_;
  bool busy_ = false;
  bool stop_ = false;
  std::atomic<std::uint64_t> published_{0};
  std::thread thread_;  // last: starts after, and stops before, the state above
};

}  // namespace softarm::services

#endif  // SOFTARM_SERVICES_LEARNER_WEIGHTS_BROADCASTER_H_
