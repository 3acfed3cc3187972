// Picks the fastest of several interchangeable kernels by timing them on the work at
// hand: the measured half of nn::GemmKernel::kAuto (libs/nn/gemm.h), kept apart so that
// its rule can be tested with kernels whose speed a test controls.
//
// Contract: SelectFastest() runs every candidate once per round, in an order rotated
// each round (so that no candidate always runs first, on cold caches), calling
// prepare(i) untimed before each timed run(i). It stops after options.min_rounds rounds
// once options.max_seconds have passed since it started, or after options.max_rounds
// rounds, and returns the candidate with the smallest best (minimum) time: the minimum
// is the run least disturbed by other load. Ties go to the lower index. Blocks for about
// max_seconds (more if one round takes longer); never fails; candidates >= 1.
#ifndef SOFTARM_LIBS_NN_KERNEL_SELECTOR_H_
#define SOFTARM_LIBS_NN_KERNEL_SELECTOR_H_

#include <functional>
#include <vector>

namespace softarm::nn {

struct SelectOptions {
  int min_rounds = 3;
  int max_rounds = 30;
  double max_seconds = 0.008;
};

struct Selection {
  int winner = 0;
  // Best time of each candidate, seconds.
  std::vector<double> best_seconds;
  int rounds = 0;
  double seconds_spent = 0.0;
};

Selection SelectFastest(int candidates, const std::function<void(int)>& prepare,
                        const std::function<void(int)>& run, const SelectOptions& options = {});

}  // namespace softarm::nn

#endif  // SOFTARM_LIBS_NN_KERNEL_SELECTOR_H_
