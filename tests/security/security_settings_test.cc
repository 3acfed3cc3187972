// security.* keys: which files a process gets, and the configuration errors (each
// names its key) for missing, unreadable or wrong files, before anything joins DDS.
#include "libs/security/security_settings.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "libs/security/pki.h"

namespace softarm::security {
namespace {

namespace fs = std::filesystem;

class SecuritySettingsTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = (fs::temp_directory_path() / ("softarm_secset_" + std::to_string(::getpid()))).string();
    std::error_code ec;
    fs::remove_all(dir_, ec);
    InitOptions o;
    o.dir = dir_;
    o.workers = 1;
    InitSecurityDir(o);
  }
  static void TearDownTestSuite() {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  static std::string Error(const SecuritySettings& s, const std::string& role) {
    try {
      ResolveSecurityFiles(s, role);
    } catch (const config::ConfigError& e) {
      return e.what();
    }
    return "";
  }
  static SecuritySettings On() {
    SecuritySettings s;
    s.enabled = true;
    s.dir = dir_;
    return s;
  }
  static std::string dir_;
};
std::string SecuritySettingsTest::dir_;

TEST_F(SecuritySettingsTest, EachRoleGetsItsOwnFilesAsAbsolutePaths) {
  const transport::SecurityFiles f = ResolveSecurityFiles(On(), "worker-0");
  EXPECT_TRUE(f.enabled);
  EXPECT_EQ(f.identity_certificate, dir_ + "/worker-0/cert.pem");
  EXPECT_EQ(f.private_key, dir_ + "/worker-0/key.pem");
  EXPECT_EQ(f.permissions, dir_ + "/worker-0/permissions.p7s");
  EXPECT_EQ(f.identity_ca, dir_ + "/ca.pem");
  EXPECT_EQ(f.permissions_ca, dir_ + "/ca.pem");
  EXPECT_EQ(f.governance, dir_ + "/governance.p7s");
  EXPECT_FALSE(f.cyclone_plugin_dir.empty());
  // security.identity overrides the role; an explicit file overrides the folder.
  SecuritySettings s = On();
  s.identity = "operator";
  s.cert = dir_ + "/learner/cert.pem";
  const transport::SecurityFiles g = ResolveSecurityFiles(s, "worker-0");
  EXPECT_EQ(g.private_key, dir_ + "/operator/key.pem");
  EXPECT_EQ(g.identity_certificate, dir_ + "/learner/cert.pem");
}

TEST_F(SecuritySettingsTest, OffReadsNothing) {
  SecuritySettings s;
  s.dir = "/nonexistent";
  EXPECT_FALSE(ResolveSecurityFiles(s, "learner").enabled);
}

TEST_F(SecuritySettingsTest, ProblemsNameTheirKey) {
  SecuritySettings s = On();
  s.dir = dir_ + "/missing";
  EXPECT_NE(Error(s, "learner").find("security.dir: identity CA"), std::string::npos);
  EXPECT_NE(Error(On(), "worker-5").find("of identity 'worker-5'"), std::string::npos);
  EXPECT_NE(Error(On(), "worker-5").find("security.dir"), std::string::npos);
  s = On();
  s.key = dir_ + "/nope.pem";
  EXPECT_NE(Error(s, "learner").find("security.key: private key"), std::string::npos);
  s = On();
  s.governance = dir_;  // a folder
  EXPECT_NE(Error(s, "learner")
                .find("security.governance: governance '" + dir_ + "' is not a regular file"),
            std::string::npos);
  s = On();
  s.dir.clear();
  s.ca = dir_ + "/ca.pem";
  EXPECT_NE(Error(s, "learner").find("security.governance: not set and no security.dir"),
            std::string::npos);
  EXPECT_NE(Error(On(), "../learner").find("security.identity"), std::string::npos);
}

TEST_F(SecuritySettingsTest, KeyCheckNeedsADirOrEveryFile) {
  const config::Keys<SecuritySettings> keys = SecuritySettingsKeys();
  SecuritySettings s;
  s.enabled = true;
  std::vector<std::string> problems;
  for (const auto& check : keys.checks()) {
    if (auto p = check(s)) problems.push_back(*p);
  }
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_NE(problems[0].find("security.dir"), std::string::npos);
}

}  // namespace
}  // namespace softarm::security
