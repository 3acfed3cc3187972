#include "libs/nn/kernel_selector.h"

#include <chrono>
#include <limits>

namespace softarm::nn {

Selection SelectFastest(int candidates, const std::function<void(int)>& prepare,
                        const std::function<void(int)>& run, const SelectOptions& options) {
  using Clock = std::chrono::steady_clock;
  Selection s;
  s.best_seconds.assign(static_cast<std::size_t>(candidates),
                        std::numeric_limits<double>::infinity());
  const Clock::time_point start = Clock::now();
  auto since = [](Clock::time_point t0) {
    return std::chrono::duration<double>(Clock::now() - t0).count();
  };
  for (; s.rounds < options.max_rounds; ++s.rounds) {
    if (s.rounds >= options.min_rounds && since(start) >= options.max_seconds) break;
    for (int r = 0; r < candidates; ++r) {
      const int i = (r + s.rounds) % candidates;
      prepare(i);
      const Clock::time_point t0 = Clock::now();
      run(i);
      const double t = since(t0);
      if (t < s.best_seconds[static_cast<std::size_t>(i)]) {
        s.best_seconds[static_cast<std::size_t>(i)] = t;
      }
    }
  }
  for (int i = 1; i < candidates; ++i) {
    if (s.best_seconds[static_cast<std::size_t>(i)] <
        s.best_seconds[static_cast<std::size_t>(s.winner)]) {
      s.winner = i;
    }
  }
  s.seconds_spent = since(start);
  return s;
}

}  // namespace softarm::nn
