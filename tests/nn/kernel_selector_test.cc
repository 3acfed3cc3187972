// nn::SelectFastest (libs/nn/kernel_selector.h) with kernels whose speed the test sets:
// busy-waits of known length stand in for GEMM kernels, so the rule is checked apart
// from any real kernel's speed on this CPU.
#include "libs/nn/kernel_selector.h"

#include <gtest/gtest.h>

#include <chrono>
#include <vector>

namespace softarm::nn {
namespace {

void Spin(std::chrono::microseconds d) {
  const auto end = std::chrono::steady_clock::now() + d;
  while (std::chrono::steady_clock::now() < end) {
  }
}

TEST(KernelSelectorTest, PicksTheFasterOfTwoKernelsWhoseSpeedTheTestSets) {
  using std::chrono::microseconds;
  for (int fast : {0, 1}) {
    const microseconds cost[2] = {fast == 0 ? microseconds(40) : microseconds(400),
                                  fast == 1 ? microseconds(40) : microseconds(400)};
    const Selection s = SelectFastest(
        2, [](int) {}, [&](int i) { Spin(cost[i]); });
    EXPECT_EQ(s.winner, fast);
    ASSERT_EQ(s.best_seconds.size(), 2u);
    EXPECT_LT(s.best_seconds[static_cast<std::size_t>(fast)],
              s.best_seconds[static_cast<std::size_t>(1 - fast)]);
    EXPECT_GE(s.best_seconds[static_cast<std::size_t>(fast)], 40e-6);
  }
}

// The minimum, not the mean: one slow run (a context switch, a cold cache) does not
// make the faster kernel lose.
TEST(KernelSelectorTest, OneDisturbedRunDoesNotDecide) {
  using std::chrono::microseconds;
  int runs_of_0 = 0;
  const Selection s = SelectFastest(
      2, [](int) {},
      [&](int i) {
        if (i == 0) {
          Spin(++runs_of_0 == 1 ? microseconds(5000) : microseconds(50));
        } else {
          Spin(microseconds(200));
        }
      });
  EXPECT_EQ(s.winner, 0);
}

TEST(KernelSelectorTest, PreparesEveryRunAndRotatesTheOrder) {
  std::vector<int> order;
  int prepared = 0;
  SelectOptions options;
  options.min_rounds = 3;
  options.max_rounds = 3;
  options.max_seconds = 0.0;
  const Selection s = SelectFastest(
      3,
      [&](int i) {
        ++prepared;
        order.push_back(-1 - i);
      },
      [&](int i) { order.push_back(i); }, options);
  EXPECT_EQ(s.rounds, 3);
  EXPECT_EQ(prepared, 9);
  // prepare(i) right before run(i); round r starts with candidate r.
  const std::vector<int> want = {-1, 0, -2, 1, -3, 2, -2, 1, -3, 2, -1, 0, -3, 2, -1, 0, -2, 1};
  EXPECT_EQ(order, want);
}

TEST(KernelSelectorTest, StopsWithinItsTimeOnceTheMinimumRoundsHaveRun) {
  SelectOptions options;
  options.min_rounds = 2;
  options.max_rounds = 1000;
  options.max_seconds = 0.02;
  const Selection s = SelectFastest(
      2, [](int) {}, [](int) { Spin(std::chrono::microseconds(1000)); }, options);
  EXPECT_GE(s.rounds, 2);
  EXPECT_LT(s.rounds, 1000);
  EXPECT_LT(s.seconds_spent, 0.2);
}

}  // namespace
}  // namespace softarm::nn
