// How an app is stopped: StopSource (the app's own) and StopOnSignal (the process's
// signals forwarded to it).
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "services/common/service_runtime.h"
#include "tests/services/app_test_support.h"

namespace softarm::services {
namespace {

using namespace std::chrono_literals;

TEST(StopTest, StopCutsAWaitShortFromAnotherThread) {
  StopSource stop;
  EXPECT_FALSE(stop.WaitFor(1ms));
  std::thread stopper([&] {
    std::this_thread::sleep_for(20ms);
    stop.Stop();
  });
  const auto start = std::chrono::steady_clock::now();
  EXPECT_TRUE(stop.WaitFor(10s));
  EXPECT_LT(std::chrono::steady_clock::now() - start, 5s);
  stopper.join();
  EXPECT_TRUE(stop.stop_requested());
}

TEST(StopTest, SignalStopReachesTheAppOnce) {
  // The process-wide flag cannot be cleared: a second run in one process (--gtest_repeat)
  // has nothing left to show.
  if (StopRequested()) GTEST_SKIP() << "the process was already stopped";
  std::atomic<int> calls{0};
  {
    StopOnSignal forward([&] { ++calls; });
    EXPECT_FALSE(testing::Eventually([&] { return calls > 0; }, 100ms)) << "no signal yet";
    RequestStop();  // what the SIGINT/SIGTERM handler does
    EXPECT_TRUE(testing::Eventually([&] { return calls > 0; }));
  }
  EXPECT_EQ(calls.load(), 1);
}

}  // namespace
}  // namespace softarm::services
