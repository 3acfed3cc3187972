#include "libs/agent/credit_window.h"

#include <gtest/gtest.h>

namespace softarm::agent {
namespace {

using std::chrono::milliseconds;
const CreditWindow::Clock::time_point kT0{};

TEST(CreditWindowTest, AllowsUpToTheWindowThenBlocksUntilAcked) {
  CreditWindow w(3, milliseconds(1000));
  EXPECT_TRUE(w.MayPublish(1, kT0));
  EXPECT_TRUE(w.MayPublish(2, kT0));
  EXPECT_TRUE(w.MayPublish(3, kT0));
  EXPECT_EQ(w.InFlight(4), 3u);
  EXPECT_FALSE(w.MayPublish(4, kT0));
  EXPECT_FALSE(w.MayPublish(4, kT0 + milliseconds(500)));
  w.Ack(1);
  EXPECT_TRUE(w.MayPublish(4, kT0 + milliseconds(600)));
  EXPECT_EQ(w.timeouts(), 0u);
}

TEST(CreditWindowTest, ASilentLearnerCannotDeadlockTheWorker) {
  CreditWindow w(2, milliseconds(100));
  EXPECT_FALSE(w.MayPublish(3, kT0));
  EXPECT_FALSE(w.MayPublish(3, kT0 + milliseconds(99)));
  EXPECT_TRUE(w.MayPublish(3, kT0 + milliseconds(100)));
  EXPECT_EQ(w.timeouts(), 1u);
  // The next batch waits again: the valve opens once per stall, not for good.
  EXPECT_FALSE(w.MayPublish(4, kT0 + milliseconds(101)));
}

TEST(CreditWindowTest, ASuccessorLearnerReleasesTheWindowWithoutTheTimeout) {
  CreditWindow w(2, milliseconds(10'000));
  w.Ack(10);
  EXPECT_TRUE(w.MayPublish(12, kT0));
  EXPECT_FALSE(w.MayPublish(13, kT0));
  w.Release();  // the worker switched to a new learner incarnation
  EXPECT_TRUE(w.MayPublish(13, kT0 + milliseconds(1)));
  EXPECT_EQ(w.timeouts(), 0u);
  // The window applies again from there, against the successor's acks.
  EXPECT_TRUE(w.MayPublish(14, kT0 + milliseconds(2)));
  EXPECT_FALSE(w.MayPublish(15, kT0 + milliseconds(3)));
  w.Ack(14);
  EXPECT_TRUE(w.MayPublish(15, kT0 + milliseconds(4)));
}

TEST(CreditWindowTest, AReaderMatchedAgainAfterNoneWasWritesOffTheWindow) {
  CreditWindow w(2, milliseconds(10'000));
  w.Ack(10);
  EXPECT_FALSE(w.ObserveMatchedReaders(1));
  EXPECT_TRUE(w.MayPublish(12, kT0));
  EXPECT_FALSE(w.MayPublish(13, kT0));
  // Cut off: the learner's reader is forgotten; the acks of the batches in flight come late.
  EXPECT_FALSE(w.ObserveMatchedReaders(0));
  EXPECT_FALSE(w.ObserveMatchedReaders(0));
  EXPECT_FALSE(w.MayPublish(13, kT0 + milliseconds(1)));
  // Healed: matched again, so the worker goes on at once, not after the timeout.
  EXPECT_TRUE(w.ObserveMatchedReaders(1));
  EXPECT_TRUE(w.MayPublish(13, kT0 + milliseconds(2)));
  EXPECT_EQ(w.timeouts(), 0u);
  // The learner still acks what it took before the cut: that does not close the window.
  w.Ack(10);
  EXPECT_EQ(w.InFlight(14), 1u);
  EXPECT_TRUE(w.MayPublish(14, kT0 + milliseconds(3)));
  EXPECT_FALSE(w.MayPublish(15, kT0 + milliseconds(4)));
  w.Ack(14);
  EXPECT_TRUE(w.MayPublish(15, kT0 + milliseconds(5)));
}

TEST(CreditWindowTest, AReaderThatStaysMatchedKeepsTheWindow) {
  CreditWindow w(2, milliseconds(10'000));
  EXPECT_TRUE(w.MayPublish(2, kT0));
  EXPECT_FALSE(w.MayPublish(3, kT0));
  // A second reader (say a standby learner) matching is no reason to write anything off.
  EXPECT_FALSE(w.ObserveMatchedReaders(1));
  EXPECT_FALSE(w.ObserveMatchedReaders(2));
  EXPECT_FALSE(w.ObserveMatchedReaders(1));
  EXPECT_FALSE(w.MayPublish(3, kT0 + milliseconds(1)));
}

TEST(CreditWindowTest, ARestartedWorkerIsNotHeldByItsPreviousLifesAcks) {
  CreditWindow w(2, milliseconds(1000));
  w.Ack(5000);  // the learner still remembers this worker id's old sequence
  EXPECT_EQ(w.InFlight(1), 0u);
  EXPECT_TRUE(w.MayPublish(1, kT0));
  w.Ack(1);
  EXPECT_TRUE(w.MayPublish(3, kT0));
  EXPECT_FALSE(w.MayPublish(4, kT0));
}

TEST(CreditWindowTest, ZeroWindowMeansNoFlowControl) {
  CreditWindow w(0, milliseconds(1));
  EXPECT_TRUE(w.MayPublish(1'000'000, kT0));
  EXPECT_EQ(w.timeouts(), 0u);
}

}  // namespace
}  // namespace softarm::agent
