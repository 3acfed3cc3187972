#include "services/common/latest_mailbox.h"

#include <gtest/gtest.h>

#include <thread>

#include "proto/weights.pb.h"

namespace softarm::services {
namespace {

using namespace std::chrono_literals;

proto::ActorWeights Version(std::uint64_t v) {
  proto::ActorWeights w;
  w.set_version(v);
  return w;
}

TEST(LatestMailboxTest, KeepsOnlyTheNewestAndDropsStaleOnes) {
  LatestMailbox<proto::ActorWeights> box;
  EXPECT_TRUE(box.Put(Version(2)));
  EXPECT_FALSE(box.Put(Version(1)));  // stale
  EXPECT_FALSE(box.Put(Version(2)));  // duplicate
  EXPECT_TRUE(box.Put(Version(5)));
  EXPECT_EQ(box.received(), 4u);
  EXPECT_FALSE(box.TakeNewerThan(5).has_value());
  auto w = box.TakeNewerThan(3);
  ASSERT_TRUE(w.has_value());
  EXPECT_EQ(w->version(), 5u);
  EXPECT_FALSE(box.TakeNewerThan(0).has_value()) << "taking empties the slot";
  EXPECT_TRUE(box.Put(Version(1))) << "after a take, any version may wait";
}

TEST(LatestMailboxTest, WaitTakeWakesOnPutAndTimesOut) {
  LatestMailbox<proto::ActorWeights> box;
  EXPECT_FALSE(box.WaitTake(20ms).has_value());
  std::thread producer([&] {
    std::this_thread::sleep_for(20ms);
    box.Put(Version(3));
  });
  auto w = box.WaitTake(5s);
  producer.join();
  ASSERT_TRUE(w.has_value());
  EXPECT_EQ(w->version(), 3u);
}

}  // namespace
}  // namespace softarm::services
