// The Fast DDS participant's announcement period (libs/transport/fastdds): a peer that a
// partition made the others forget is found again at its next announcement, so softarm
// announces every second unless the operator's profile says otherwise. Each test runs in
// its own process (profiles are process-global in Fast DDS).
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "libs/transport/fastdds/fastdds_participant.h"

namespace softarm::transport {
namespace {

using namespace std::chrono_literals;

TransportSettings FastDds() {
  TransportSettings s;
  s.backend = Backend::kFastDds;
  s.loopback_only = true;
  return s;
}

TEST(FastDdsQosTest, AnnouncesEverySecondWhereTheProfileLeavesFastDdsDefault) {
  TransportSettings s = FastDds();
  EXPECT_EQ(fastdds::AnnouncementPeriod(s), 1000ms);
  s.loopback_only = false;
  EXPECT_EQ(fastdds::AnnouncementPeriod(s), 1000ms) << "multicast discovery";
  s.multicast = false;
  s.peers = {"127.0.0.1"};
  EXPECT_EQ(fastdds::AnnouncementPeriod(s), 1000ms) << "unicast peers";
}

TEST(FastDdsQosTest, AProfilesOwnPeriodIsKept) {
  std::ifstream in(std::string(SOFTARM_SOURCE_DIR) + "/deploy/dds/fastdds.xml");
  std::string xml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string anchor = "<useBuiltinTransports>";
  const std::size_t at = xml.find(anchor);
  ASSERT_NE(at, std::string::npos);
  xml.insert(at,
             "<builtin><discovery_config><leaseAnnouncement><sec>5</sec></leaseAnnouncement>"
             "</discovery_config></builtin>\n        ");
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / "softarm_fastdds_qos_test.xml";
  std::ofstream(path) << xml;
  TransportSettings s = FastDds();
  s.vendor_config_file = path.string();
  EXPECT_EQ(fastdds::AnnouncementPeriod(s), 5000ms);
  std::filesystem::remove(path);
}

TEST(FastDdsQosTest, ADiscoveryServerClientKeepsFastDdsOwnPeriod) {
  TransportSettings s = FastDds();
  s.loopback_only = false;
  s.discovery_servers = {"127.0.0.1:11811"};
  EXPECT_EQ(fastdds::AnnouncementPeriod(s), 3000ms);
}

}  // namespace
}  // namespace softarm::transport
