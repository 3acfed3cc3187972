#include "libs/agent/batch_ledger.h"

#include <gtest/gtest.h>

namespace softarm::agent {
namespace {

TEST(BatchLedgerTest, ACopyOfATakenBatchIsRefusedAndCounted) {
  BatchLedger ledger;
  for (std::uint64_t seq = 1; seq <= 40; ++seq) EXPECT_TRUE(ledger.Take("worker-1", "a", seq));
  // A writer's retained history handed again after a partition: its last 32 batches,
  // then 8 it wrote while cut off.
  int taken = 0;
  for (std::uint64_t seq = 9; seq <= 48; ++seq) taken += ledger.Take("worker-1", "a", seq);
  EXPECT_EQ(taken, 8);
  EXPECT_EQ(ledger.copies(), 32u);
  EXPECT_EQ(ledger.copies("worker-1"), 32u);
  EXPECT_EQ(ledger.copies("worker-0"), 0u);
}

TEST(BatchLedgerTest, ARestartedWorkerCountsFromOneAgain) {
  BatchLedger ledger;
  EXPECT_TRUE(ledger.Take("worker-0", "first", 1));
  EXPECT_TRUE(ledger.Take("worker-0", "first", 2));
  EXPECT_TRUE(ledger.Take("worker-0", "second", 1));
  EXPECT_TRUE(ledger.Take("worker-1", "first", 1));  // another worker's own count
  // The first life's history arriving late is still known as a copy.
  EXPECT_FALSE(ledger.Take("worker-0", "first", 2));
  EXPECT_FALSE(ledger.Take("worker-0", "second", 1));
  EXPECT_EQ(ledger.copies(), 2u);
}

TEST(BatchLedgerTest, GapsAreTakenAndNoIncarnationIsAlwaysTaken) {
  BatchLedger ledger;
  EXPECT_TRUE(ledger.Take("w", "a", 5));
  EXPECT_TRUE(ledger.Take("w", "a", 9));  // 6..8 lost: the transport counts that gap
  EXPECT_FALSE(ledger.Take("w", "a", 7));
  EXPECT_TRUE(ledger.Take("old", "", 1));
  EXPECT_TRUE(ledger.Take("old", "", 1));
  EXPECT_EQ(ledger.copies(), 1u);
}

TEST(BatchLedgerTest, MemoryIsBoundedOverRestarts) {
  BatchLedger ledger;
  for (int life = 0; life < 100; ++life) {
    EXPECT_TRUE(ledger.Take("w", "life" + std::to_string(life), 3));
  }
  // The newest kIncarnationsKept lives are remembered, older ones forgotten.
  EXPECT_FALSE(ledger.Take("w", "life99", 3));
  EXPECT_FALSE(ledger.Take("w", "life92", 2));
  EXPECT_TRUE(ledger.Take("w", "life0", 3));
}

}  // namespace
}  // namespace softarm::agent
