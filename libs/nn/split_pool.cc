#include "libs/nn/split_pool.h"

#include <cassert>
#include <chrono>

namespace softarm::nn {
namespace {

// How long a helper spins for the next job before it blocks: longer than the gaps
// between an update's GEMMs (Adam, losses, concatenations: tens of microseconds), far
// shorter than a learner waiting on the rate limiter.
constexpr std::chrono::microseconds kSpin{200};

inline void CpuRelax() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#endif
}

// Spins until load() != value or kSpin passed; returns the last value loaded.
template <typename T>
T SpinWhileEqual(const std::atomic<T>& a, T value) {
  const auto deadline = std::chrono::steady_clock::now() + kSpin;
  for (int i = 0;; ++i) {
    const T now = a.load(std::memory_order_acquire);
    if (now != value) return now;
    CpuRelax();
    // The clock is read once per 64 spins: a read costs about as much as the pauses.
    if ((i & 63) == 63 && std::chrono::steady_clock::now() >= deadline) return now;
  }
}

}  // namespace

SplitPool::SplitPool(int threads) {
  for (int p = 1; p < threads; ++p) {
    helpers_.push_back(std::make_unique<Helper>());
    Helper* h = helpers_.back().get();
    h->thread = std::thread([this, h, p] { HelperLoop(h, p); });
  }
}

SplitPool::~SplitPool() {
  stop_.store(true, std::memory_order_release);
  for (auto& h : helpers_) {
    h->generation.fetch_add(1, std::memory_order_release);
    h->generation.notify_one();
  }
  for (auto& h : helpers_) h->thread.join();
}

void SplitPool::Run(int parts, PartFn fn, void* ctx) {
  assert(parts >= 1 && parts <= threads());
  assert(pending_.load() == 0);
  if (parts == 1) {
    fn(ctx, 0);
    return;
  }
  fn_ = fn;
  ctx_ = ctx;
  pending_.store(parts - 1, std::memory_order_relaxed);
  // The release on each generation publishes fn_, ctx_ and pending_ to that helper.
  for (int p = 1; p < parts; ++p) {
    Helper& h = *helpers_[static_cast<std::size_t>(p - 1)];
    h.generation.fetch_add(1, std::memory_order_release);
    h.generation.notify_one();
  }
  fn(ctx, 0);
  int left = pending_.load(std::memory_order_acquire);
  while (left != 0) {
    // Still unchanged after the spin: block until a helper finishes.
    if (SpinWhileEqual(pending_, left) == left) pending_.wait(left, std::memory_order_acquire);
    left = pending_.load(std::memory_order_acquire);
  }
}

void SplitPool::HelperLoop(Helper* self, int part) {
  std::uint32_t seen = 0;
  for (;;) {
    std::uint32_t now = SpinWhileEqual(self->generation, seen);
    while (now == seen) {
      self->generation.wait(seen, std::memory_order_acquire);
      now = self->generation.load(std::memory_order_acquire);
    }
    seen = now;
    if (stop_.load(std::memory_order_acquire)) return;
    fn_(ctx_, part);
    if (pending_.fetch_sub(1, std::memory_order_acq_rel) == 1) pending_.notify_one();
  }
}

}  // namespace softarm::nn
