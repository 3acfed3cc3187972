#include "libs/agent/credit_window.h"

#include <gtest/gtest.h>

namespace softarm::agent {
namespace {

using std::chrono::milliseconds;
const CreditWindow::Clock::time_point kT0{};

// Publishes seq of n transitions when the window allows it at `now`.
bool Send(CreditWindow& w, std::uint64_t seq, std::int64_t n, CreditWindow::Clock::time_point now) {
  if (!w.MayPublish(seq, n, now)) return false;
  w.Sent(seq, n);
  return true;
}

TEST(CreditWindowTest, AllowsUpToTheWindowThenBlocksUntilAcked) {
  CreditWindow w(3 * 512, milliseconds(1000));
  EXPECT_TRUE(Send(w, 1, 512, kT0));
  EXPECT_TRUE(Send(w, 2, 512, kT0));
  EXPECT_TRUE(Send(w, 3, 512, kT0));
  EXPECT_EQ(w.InFlight(), 3 * 512);
  EXPECT_EQ(w.InFlightBatches(), 3u);
  EXPECT_FALSE(w.MayPublish(4, 512, kT0));
  EXPECT_FALSE(w.MayPublish(4, 512, kT0 + milliseconds(500)));
  w.Ack(1);
  EXPECT_EQ(w.InFlight(), 2 * 512);
  EXPECT_TRUE(w.MayPublish(4, 512, kT0 + milliseconds(600)));
  EXPECT_EQ(w.timeouts(), 0u);
}

TEST(CreditWindowTest, TheWindowCountsTransitionsNotBatches) {
  CreditWindow w(4096, milliseconds(1000));
  // Small batches: many may be in flight.
  for (std::uint64_t seq = 1; seq <= 64; ++seq) EXPECT_TRUE(Send(w, seq, 64, kT0)) << seq;
  EXPECT_EQ(w.InFlight(), 4096);
  EXPECT_FALSE(w.MayPublish(65, 1, kT0));
  w.Ack(64);
  // A batch as big as the whole window goes alone, and holds everything after it.
  EXPECT_TRUE(Send(w, 65, 4096, kT0));
  EXPECT_FALSE(w.MayPublish(66, 1, kT0));
  w.Ack(65);
  // Bigger than the window: only into an empty window.
  EXPECT_TRUE(Send(w, 66, 10'000, kT0));
  EXPECT_FALSE(w.MayPublish(67, 512, kT0));
  EXPECT_EQ(w.InFlight(), 10'000);
}

TEST(CreditWindowTest, ASilentLearnerCannotDeadlockTheWorker) {
  CreditWindow w(2, milliseconds(100));
  EXPECT_TRUE(Send(w, 1, 1, kT0));
  EXPECT_TRUE(Send(w, 2, 1, kT0));
  EXPECT_FALSE(w.MayPublish(3, 1, kT0));
  EXPECT_FALSE(w.MayPublish(3, 1, kT0 + milliseconds(99)));
  EXPECT_TRUE(w.MayPublish(3, 1, kT0 + milliseconds(100)));
  w.Sent(3, 1);
  EXPECT_EQ(w.timeouts(), 1u);
  // The next batch waits again: the valve opens once per stall, not for good.
  EXPECT_FALSE(w.MayPublish(4, 1, kT0 + milliseconds(101)));
}

TEST(CreditWindowTest, ASuccessorLearnerReleasesTheWindowWithoutTheTimeout) {
  CreditWindow w(2, milliseconds(10'000));
  w.Ack(10);
  EXPECT_TRUE(Send(w, 11, 1, kT0));
  EXPECT_TRUE(Send(w, 12, 1, kT0));
  EXPECT_FALSE(w.MayPublish(13, 1, kT0));
  w.Release();  // the worker switched to a new learner incarnation
  EXPECT_TRUE(Send(w, 13, 1, kT0 + milliseconds(1)));
  EXPECT_EQ(w.timeouts(), 0u);
  // The window applies again from there, against the successor's acks.
  EXPECT_TRUE(Send(w, 14, 1, kT0 + milliseconds(2)));
  EXPECT_FALSE(w.MayPublish(15, 1, kT0 + milliseconds(3)));
  w.Ack(14);
  EXPECT_TRUE(w.MayPublish(15, 1, kT0 + milliseconds(4)));
}

TEST(CreditWindowTest, AReaderMatchedAgainAfterNoneWasWritesOffTheWindow) {
  CreditWindow w(2, milliseconds(10'000));
  w.Ack(10);
  EXPECT_FALSE(w.ObserveMatchedReaders(1));
  EXPECT_TRUE(Send(w, 11, 1, kT0));
  EXPECT_TRUE(Send(w, 12, 1, kT0));
  EXPECT_FALSE(w.MayPublish(13, 1, kT0));
  // Cut off: the learner's reader is forgotten; the acks of the batches in flight come late.
  EXPECT_FALSE(w.ObserveMatchedReaders(0));
  EXPECT_FALSE(w.ObserveMatchedReaders(0));
  EXPECT_FALSE(w.MayPublish(13, 1, kT0 + milliseconds(1)));
  // Healed: matched again, so the worker goes on at once, not after the timeout.
  EXPECT_TRUE(w.ObserveMatchedReaders(1));
  EXPECT_TRUE(Send(w, 13, 1, kT0 + milliseconds(2)));
  EXPECT_EQ(w.timeouts(), 0u);
  // The learner still acks what it took before the cut: that does not close the window.
  w.Ack(10);
  EXPECT_EQ(w.InFlight(), 1);
  EXPECT_TRUE(Send(w, 14, 1, kT0 + milliseconds(3)));
  EXPECT_FALSE(w.MayPublish(15, 1, kT0 + milliseconds(4)));
  w.Ack(14);
  EXPECT_TRUE(w.MayPublish(15, 1, kT0 + milliseconds(5)));
}

TEST(CreditWindowTest, AReaderThatStaysMatchedKeepsTheWindow) {
  CreditWindow w(2, milliseconds(10'000));
  EXPECT_TRUE(Send(w, 1, 1, kT0));
  EXPECT_TRUE(Send(w, 2, 1, kT0));
  EXPECT_FALSE(w.MayPublish(3, 1, kT0));
  // A second reader (say a standby learner) matching is no reason to write anything off.
  EXPECT_FALSE(w.ObserveMatchedReaders(1));
  EXPECT_FALSE(w.ObserveMatchedReaders(2));
  EXPECT_FALSE(w.ObserveMatchedReaders(1));
  EXPECT_FALSE(w.MayPublish(3, 1, kT0 + milliseconds(1)));
}

TEST(CreditWindowTest, ARestartedWorkerIsNotHeldByItsPreviousLifesAcks) {
  CreditWindow w(2, milliseconds(1000));
  w.Ack(5000);  // the learner still remembers this worker id's old sequence
  EXPECT_EQ(w.InFlight(), 0);
  EXPECT_TRUE(Send(w, 1, 1, kT0));
  EXPECT_TRUE(Send(w, 2, 1, kT0));
  EXPECT_TRUE(Send(w, 3, 1, kT0));
  EXPECT_EQ(w.InFlight(), 0);
  w.Ack(3);  // the learner took this life's batches
  EXPECT_TRUE(Send(w, 4, 1, kT0));
  EXPECT_TRUE(Send(w, 5, 1, kT0));
  EXPECT_FALSE(w.MayPublish(6, 1, kT0));
}

TEST(CreditWindowTest, ZeroWindowMeansNoFlowControl) {
  CreditWindow w(0, milliseconds(1));
  for (std::uint64_t seq = 1; seq <= 100; ++seq) EXPECT_TRUE(Send(w, seq, 1'000'000, kT0));
  EXPECT_EQ(w.timeouts(), 0u);
}

}  // namespace
}  // namespace softarm::agent
