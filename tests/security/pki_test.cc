// softarm security init: the files, their modes, the chain and the signatures (checked
// with libcrypto here, independently of the DDS vendors), the grants per role, and the
// refusals.
#include "libs/security/pki.h"

#include <gtest/gtest.h>
#include <openssl/bio.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509_vfy.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace softarm::security {
namespace {

namespace fs = std::filesystem;

std::string TempDir(const std::string& name) {
  return (fs::temp_directory_path() / ("softarm_pki_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

std::string Read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

X509* LoadCert(const std::string& path) {
  BIO* bio = BIO_new_file(path.c_str(), "r");
  X509* cert = bio ? PEM_read_bio_X509(bio, nullptr, nullptr, nullptr) : nullptr;
  BIO_free(bio);
  return cert;
}

// X509_verify_cert of `cert_path` against `ca_path`; returns the verify error (0: ok).
int VerifyChain(const std::string& ca_path, const std::string& cert_path) {
  X509* ca = LoadCert(ca_path);
  X509* cert = LoadCert(cert_path);
  if (!ca || !cert) return -1;
  X509_STORE* store = X509_STORE_new();
  X509_STORE_add_cert(store, ca);
  X509_STORE_CTX* ctx = X509_STORE_CTX_new();
  X509_STORE_CTX_init(ctx, store, cert, nullptr);
  const int ok = X509_verify_cert(ctx);
  const int err = ok == 1 ? 0 : X509_STORE_CTX_get_error(ctx);
  X509_STORE_CTX_free(ctx);
  X509_STORE_free(store);
  X509_free(cert);
  X509_free(ca);
  return ok == 1 ? 0 : (err == 0 ? -2 : err);
}

// Verifies an S/MIME signed file against the CA; returns the signed content or "".
std::string VerifySmime(const std::string& ca_path, const std::string& p7s_path) {
  X509* ca = LoadCert(ca_path);
  X509_STORE* store = X509_STORE_new();
  X509_STORE_add_cert(store, ca);
  BIO* in = BIO_new_file(p7s_path.c_str(), "r");
  BIO* content = nullptr;
  PKCS7* p7 = in ? SMIME_read_PKCS7(in, &content) : nullptr;
  BIO* out = BIO_new(BIO_s_mem());
  std::string text;
  if (p7 && PKCS7_verify(p7, nullptr, store, content, out, PKCS7_TEXT) == 1) {
    char* data = nullptr;
    const long n = BIO_get_mem_data(out, &data);
    text.assign(data, static_cast<std::size_t>(n));
  }
  BIO_free(out);
  PKCS7_free(p7);
  BIO_free(content);
  BIO_free(in);
  X509_STORE_free(store);
  X509_free(ca);
  return text;
}

class PkiTest : public ::testing::Test {
 protected:
  void TearDown() override {
    std::error_code ec;
    for (const std::string& d : dirs_) fs::remove_all(d, ec);
  }
  std::string Dir(const std::string& name) {
    dirs_.push_back(TempDir(name));
    std::error_code ec;
    fs::remove_all(dirs_.back(), ec);
    return dirs_.back();
  }
  std::vector<std::string> dirs_;
};

TEST_F(PkiTest, InitMakesAVerifiableIdentityPerRole) {
  InitOptions o;
  o.dir = Dir("ok");
  o.workers = 3;
  o.expired = {"worker-2"};
  const InitResult r = InitSecurityDir(o);
  EXPECT_EQ(r.identities.size(), 7u) << "learner, evaluator, operator, rig, 3 workers";
  EXPECT_NE(std::find(r.identities.begin(), r.identities.end(), "rig"), r.identities.end());
  const std::string ca = o.dir + "/ca.pem";
  for (const std::string& id : r.identities) {
    SCOPED_TRACE(id);
    const std::string sub = o.dir + "/" + id;
    const int verdict = VerifyChain(ca, sub + "/cert.pem");
    if (id == "worker-2") {
      EXPECT_EQ(verdict, X509_V_ERR_CERT_HAS_EXPIRED);
    } else {
      EXPECT_EQ(verdict, 0);
    }
    const std::string permissions = VerifySmime(ca, sub + "/permissions.p7s");
    EXPECT_NE(permissions.find("<subject_name>CN=" + id + ",O=softarm</subject_name>"),
              std::string::npos);
    EXPECT_NE(permissions.find("<default>DENY</default>"), std::string::npos);
    // Private keys are readable by the owner only.
    struct stat st {};
    ASSERT_EQ(::stat((sub + "/key.pem").c_str(), &st), 0);
    EXPECT_EQ(st.st_mode & 0777, 0600u);
  }
  // S/MIME canonical text has CRLF line ends; otherwise it is the plain copy.
  std::string governance = VerifySmime(ca, o.dir + "/governance.p7s");
  std::erase(governance, '\r');
  EXPECT_EQ(governance, Read(o.dir + "/governance.xml"));
  EXPECT_NE(governance.find("<allow_unauthenticated_participants>false"), std::string::npos);
  EXPECT_NE(governance.find("<enable_join_access_control>true"), std::string::npos);
  EXPECT_NE(governance.find("<data_protection_kind>ENCRYPT"), std::string::npos);
  EXPECT_NE(governance.find("<rtps_protection_kind>ENCRYPT"), std::string::npos);
}

TEST_F(PkiTest, ATamperedPermissionsFileNoLongerVerifies) {
  InitOptions o;
  o.dir = Dir("tamper");
  o.workers = 1;
  InitSecurityDir(o);
  const std::string path = o.dir + "/worker-0/permissions.p7s";
  std::string text = Read(path);
  const std::size_t at = text.find("softarm_*_transitions");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 21, "softarm_*_weights    ");
  std::ofstream(path) << text;
  EXPECT_EQ(VerifySmime(o.dir + "/ca.pem", path), "");
}

TEST_F(PkiTest, AnotherCaDoesNotVouchForTheseIdentities) {
  InitOptions a, b;
  a.dir = Dir("a");
  b.dir = Dir("b");
  a.workers = b.workers = 1;
  InitSecurityDir(a);
  InitSecurityDir(b);
  EXPECT_NE(VerifyChain(a.dir + "/ca.pem", b.dir + "/operator/cert.pem"), 0);
  EXPECT_EQ(VerifySmime(a.dir + "/ca.pem", b.dir + "/operator/permissions.p7s"), "");
}

TEST(RoleGrantsTest, OnlyTheRightRolePublishesEachTopic) {
  auto publishes = [](const std::string& id, const std::string& topic) {
    for (const std::string& t : RoleGrants(id, "*").publish) {
      if (t == "softarm_*_" + topic) return true;
    }
    return false;
  };
  EXPECT_TRUE(publishes("learner", "weights"));
  EXPECT_FALSE(publishes("worker-0", "weights"));
  EXPECT_FALSE(publishes("evaluator", "weights"));
  EXPECT_FALSE(publishes("operator", "weights"));
  EXPECT_TRUE(publishes("worker-7", "transitions"));
  EXPECT_FALSE(publishes("learner", "transitions"));
  EXPECT_TRUE(publishes("evaluator", "eval_reports"));
  EXPECT_TRUE(publishes("evaluator", "policy_reply"));
  EXPECT_FALSE(publishes("operator", "policy_reply"));
  EXPECT_FALSE(publishes("operator", "metrics"));
  EXPECT_TRUE(publishes("operator", "policy_request"));
  EXPECT_EQ(RoleOf("worker-x"), "");
  EXPECT_THROW(RoleGrants("admin", "*"), std::invalid_argument);
  EXPECT_EQ(RoleGrants("learner", "run42").subscribe.front(), "softarm_run42_transitions");
  // The learner hears the other learners of the run (LearnerApp: one learner per run).
  const std::vector<std::string> learner_reads = RoleGrants("learner", "run42").subscribe;
  EXPECT_NE(std::find(learner_reads.begin(), learner_reads.end(), "softarm_run42_metrics"),
            learner_reads.end());
}

TEST(RoleGrantsTest, OnlyTheRigPublishesRigStateAndItReadsItsClients) {
  auto has = [](const std::vector<std::string>& topics, const std::string& topic) {
    return std::find(topics.begin(), topics.end(), "softarm_*_" + topic) != topics.end();
  };
  EXPECT_EQ(RoleOf("rig"), "rig");
  const Grant rig = RoleGrants("rig", "*");
  EXPECT_TRUE(has(rig.publish, "rig_state"));
  EXPECT_TRUE(has(rig.publish, "metrics"));
  EXPECT_TRUE(has(rig.subscribe, "rig_command"));
  EXPECT_TRUE(has(rig.subscribe, "rig_control"));
  EXPECT_FALSE(has(rig.publish, "rig_command")) << "the rig does not command itself";
  EXPECT_FALSE(has(rig.subscribe, "weights"));
  for (const std::string id : {"learner", "evaluator", "operator", "worker-0"}) {
    SCOPED_TRACE(id);
    EXPECT_FALSE(has(RoleGrants(id, "*").publish, "rig_state"))
        << "only the rig says what the arm did";
  }
  const Grant op = RoleGrants("operator", "*");
  EXPECT_TRUE(has(op.publish, "rig_command"));
  EXPECT_TRUE(has(op.publish, "rig_control"));
  EXPECT_TRUE(has(op.subscribe, "rig_state"));
  const Grant worker = RoleGrants("worker-3", "*");
  EXPECT_TRUE(has(worker.publish, "rig_command"));
  EXPECT_TRUE(has(worker.subscribe, "rig_state"));
  EXPECT_FALSE(has(worker.publish, "rig_control")) << "e-stop and release are the operator's";
  EXPECT_FALSE(has(RoleGrants("learner", "*").publish, "rig_command"));
  EXPECT_FALSE(has(RoleGrants("evaluator", "*").publish, "rig_command"));
}

TEST_F(PkiTest, RefusesBadRequestsBeforeWritingAnything) {
  InitOptions o;
  o.dir = Dir("refuse");
  o.expired = {"nobody"};
  EXPECT_THROW(InitSecurityDir(o), std::invalid_argument);
  EXPECT_FALSE(fs::exists(o.dir));
  o.expired.clear();
  o.run_pattern = "a/b";
  EXPECT_THROW(InitSecurityDir(o), std::invalid_argument);
  o.run_pattern = "*";
  fs::create_directories(o.dir);
  std::ofstream(o.dir + "/x") << "keep";
  EXPECT_THROW(InitSecurityDir(o), std::invalid_argument);
  EXPECT_EQ(Read(o.dir + "/x"), "keep");
}

}  // namespace
}  // namespace softarm::security
