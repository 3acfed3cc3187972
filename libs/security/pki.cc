#include "libs/security/pki.h"

#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/rand.h>
#include <openssl/x509.h>
#include <openssl/x509v3.h>
#include <sys/stat.h>
#include <sys/types.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <memory>
#include <set>

#include "libs/util/atomic_file.h"

namespace softarm::security {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::system_clock;

struct Deleter {
  void operator()(EVP_PKEY* p) const { EVP_PKEY_free(p); }
  void operator()(X509* p) const { X509_free(p); }
  void operator()(BIO* p) const { BIO_free(p); }
  void operator()(PKCS7* p) const { PKCS7_free(p); }
  void operator()(X509_EXTENSION* p) const { X509_EXTENSION_free(p); }
};
using Key = std::unique_ptr<EVP_PKEY, Deleter>;
using Cert = std::unique_ptr<X509, Deleter>;
using Bio = std::unique_ptr<BIO, Deleter>;

[[noreturn]] void FailCrypto(const std::string& step) {
  char buf[256] = "unknown error";
  const unsigned long code = ERR_get_error();
  if (code != 0) ERR_error_string_n(code, buf, sizeof buf);
  ERR_clear_error();
  throw SecurityInitError("libcrypto: " + step + ": " + buf);
}

Key NewKey() {
  Key key(EVP_EC_gen("P-256"));
  if (!key) FailCrypto("EC P-256 key generation");
  return key;
}

std::string BioText(BIO* bio) {
  char* data = nullptr;
  const long n = BIO_get_mem_data(bio, &data);
  return std::string(data, static_cast<std::size_t>(n));
}

void AddExtension(X509* cert, X509* issuer, int nid, const char* value) {
  X509V3_CTX ctx;
  X509V3_set_ctx_nodb(&ctx);
  X509V3_set_ctx(&ctx, issuer, cert, nullptr, nullptr, 0);
  std::unique_ptr<X509_EXTENSION, Deleter> ext(X509V3_EXT_conf_nid(nullptr, &ctx, nid, value));
  if (!ext || X509_add_ext(cert, ext.get(), -1) != 1) FailCrypto("certificate extension");
}

// A certificate for `key` named `subject` (CN, O), signed by `issuer_key` (and named
// after `issuer`, or self-signed when issuer is null), valid [now + from_s, now + to_s].
Cert MakeCert(EVP_PKEY* key, const std::string& common_name, X509* issuer, EVP_PKEY* issuer_key,
              long from_s, long to_s, bool ca) {
  Cert cert(X509_new());
  if (!cert) FailCrypto("X509_new");
  X509_set_version(cert.get(), 2);  // v3
  unsigned char serial_bytes[16];
  if (RAND_bytes(serial_bytes, sizeof serial_bytes) != 1) FailCrypto("serial number");
  serial_bytes[0] &= 0x7f;  // positive
  BIGNUM* serial = BN_bin2bn(serial_bytes, sizeof serial_bytes, nullptr);
  if (serial == nullptr || BN_to_ASN1_INTEGER(serial, X509_get_serialNumber(cert.get())) == nullptr)
    FailCrypto("serial number");
  BN_free(serial);
  if (X509_gmtime_adj(X509_getm_notBefore(cert.get()), from_s) == nullptr ||
      X509_gmtime_adj(X509_getm_notAfter(cert.get()), to_s) == nullptr)
    FailCrypto("validity dates");
  X509_NAME* name = X509_get_subject_name(cert.get());
  const auto* cn = reinterpret_cast<const unsigned char*>(common_name.c_str());
  const auto* org = reinterpret_cast<const unsigned char*>("softarm");
  // O before CN: RFC 2253 prints the name in reverse, "CN=<name>,O=softarm", which is
  // the subject_name of the permissions (Fast DDS compares the two texts in order).
  if (X509_NAME_add_entry_by_txt(name, "O", MBSTRING_ASC, org, -1, -1, 0) != 1 ||
      X509_NAME_add_entry_by_txt(name, "CN", MBSTRING_ASC, cn, -1, -1, 0) != 1)
    FailCrypto("subject name");
  X509* signer = issuer != nullptr ? issuer : cert.get();
  if (X509_set_issuer_name(cert.get(), X509_get_subject_name(signer)) != 1 ||
      X509_set_pubkey(cert.get(), key) != 1)
    FailCrypto("issuer / public key");
  if (ca) {
    AddExtension(cert.get(), signer, NID_basic_constraints, "critical,CA:TRUE");
    AddExtension(cert.get(), signer, NID_key_usage,
                 "critical,keyCertSign,cRLSign,digitalSignature");
  } else {
    AddExtension(cert.get(), signer, NID_basic_constraints, "critical,CA:FALSE");
    AddExtension(cert.get(), signer, NID_key_usage, "critical,digitalSignature,keyAgreement");
  }
  AddExtension(cert.get(), signer, NID_subject_key_identifier, "hash");
  if (X509_sign(cert.get(), issuer_key, EVP_sha256()) == 0) FailCrypto("signing certificate");
  return cert;
}

std::string CertPem(X509* cert) {
  Bio bio(BIO_new(BIO_s_mem()));
  if (!bio || PEM_write_bio_X509(bio.get(), cert) != 1) FailCrypto("PEM certificate");
  return BioText(bio.get());
}

std::string KeyPem(EVP_PKEY* key) {
  Bio bio(BIO_new(BIO_s_mem()));
  if (!bio || PEM_write_bio_PrivateKey(bio.get(), key, nullptr, nullptr, 0, nullptr, nullptr) != 1)
    FailCrypto("PEM private key");
  return BioText(bio.get());
}

// S/MIME clear-signed `text` (what `openssl smime -sign -text` makes and what both
// vendors' Access-Permissions plugins verify against the permissions CA).
std::string SmimeSign(const std::string& text, X509* signer, EVP_PKEY* key) {
  const int flags = PKCS7_DETACHED | PKCS7_STREAM | PKCS7_TEXT;
  Bio in(BIO_new_mem_buf(text.data(), static_cast<int>(text.size())));
  if (!in) FailCrypto("S/MIME input");
  std::unique_ptr<PKCS7, Deleter> p7(PKCS7_sign(signer, key, nullptr, in.get(), flags));
  if (!p7) FailCrypto("S/MIME sign");
  Bio out(BIO_new(BIO_s_mem()));
  if (!out || SMIME_write_PKCS7(out.get(), p7.get(), in.get(), flags) != 1)
    FailCrypto("S/MIME write");
  return BioText(out.get());
}

std::string IsoTime(Clock::time_point t) {
  const std::time_t tt = Clock::to_time_t(t);
  std::tm tm{};
  gmtime_r(&tt, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  return buf;
}

void EscapeInto(std::string_view text, std::string* out) {
  for (char c : text) {
    switch (c) {
      case '<':
        *out += "&lt;";
        break;
      case '>':
        *out += "&gt;";
        break;
      case '&':
        *out += "&amp;";
        break;
      case '"':
        *out += "&quot;";
        break;
      default:
        *out += c;
    }
  }
}

std::string DomainsXml(const InitOptions& o, const char* indent) {
  std::string s = indent;
  s += "<domains><id_range><min>" + std::to_string(o.domain_min) + "</min><max>" +
       std::to_string(o.domain_max) + "</max></id_range></domains>\n";
  return s;
}

class Writer {
 public:
  void Dir(const fs::path& path) {
    if (::mkdir(path.c_str(), 0700) != 0 && errno != EEXIST) {
      throw SecurityInitError("cannot create " + path.string() + ": " + std::strerror(errno));
    }
  }
  void File(const fs::path& path, const std::string& text) {
    std::string error;
    if (!util::WriteFileAtomically(path.string(), text, &error)) {
      throw SecurityInitError("cannot write " + path.string() + ": " + error);
    }
    // The temporary file was made under umask 077; make the mode explicit anyway.
    ::chmod(path.c_str(), 0600);
    files.push_back(path.string());
  }
  std::vector<std::string> files;
};

// Restores the process umask when init ends (keys must never be group/world readable,
// not even for the instant between writing and chmod).
class UmaskGuard {
 public:
  UmaskGuard() : old_(::umask(077)) {}
  ~UmaskGuard() { ::umask(old_); }

 private:
  mode_t old_;
};

}  // namespace

std::string RoleOf(std::string_view identity) {
  if (identity == "learner" || identity == "evaluator" || identity == "operator" ||
      identity == "rig") {
    return std::string(identity);
  }
  constexpr std::string_view kWorker = "worker-";
  if (identity.starts_with(kWorker) && identity.size() > kWorker.size() &&
      identity.substr(kWorker.size()).find_first_not_of("0123456789") == std::string_view::npos) {
    return "worker";
  }
  return "";
}

Grant RoleGrants(std::string_view identity, std::string_view run_pattern) {
  auto topic = [&](std::string_view base) {
    std::string name = "softarm_";
    name += run_pattern;
    name += '_';
    name += base;
    return name;
  };
  const std::string role = RoleOf(identity);
  Grant g;
  if (role == "learner") {
    g.publish = {topic("weights"), topic("metrics")};
    // metrics: a learner hears any other learner of the run (one learner per run).
    g.subscribe = {topic("transitions"), topic("metrics")};
  } else if (role == "worker") {
    // rig_command and rig_state: a rig worker (softarm-worker --rig) steps the arm.
    g.publish = {topic("transitions"), topic("metrics"), topic("rig_command")};
    g.subscribe = {topic("weights"), topic("rig_state")};
  } else if (role == "evaluator") {
    g.publish = {topic("eval_reports"), topic("policy_reply"), topic("metrics")};
    g.subscribe = {topic("weights"), topic("policy_request")};
  } else if (role == "operator") {
    // rig_command and rig_control: drive, jog, calibrate --rig, estop and release.
    g.publish = {topic("policy_request"), topic("rig_command"), topic("rig_control")};
    g.subscribe = {topic("metrics"), topic("eval_reports"), topic("policy_reply"),
                   topic("rig_state")};
  } else if (role == "rig") {
    // The only publisher of rig_state: no other identity can fake what the arm did.
    g.publish = {topic("rig_state"), topic("metrics")};
    g.subscribe = {topic("rig_command"), topic("rig_control")};
  } else {
    throw std::invalid_argument("no role for identity '" + std::string(identity) +
                                "' (learner, evaluator, operator, rig or worker-<n>)");
  }
  return g;
}

std::string SubjectName(std::string_view identity) {
  return "CN=" + std::string(identity) + ",O=softarm";
}

std::vector<std::string> IdentityNames(int workers) {
  std::vector<std::string> names = {"learner", "evaluator", "operator", "rig"};
  for (int i = 0; i < workers; ++i) names.push_back("worker-" + std::to_string(i));
  return names;
}

std::string GovernanceXml(const InitOptions& o) {
  std::string s =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
      "xsi:noNamespaceSchemaLocation="
      "\"http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd\">\n"
      "  <domain_access_rules>\n"
      "    <domain_rule>\n";
  s += DomainsXml(o, "      ");
  s += "      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>\n"
       "      <enable_join_access_control>true</enable_join_access_control>\n"
       "      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>\n"
       "      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>\n"
       "      <rtps_protection_kind>ENCRYPT</rtps_protection_kind>\n"
       "      <topic_access_rules>\n"
       "        <topic_rule>\n"
       "          <topic_expression>*</topic_expression>\n"
       "          <enable_discovery_protection>true</enable_discovery_protection>\n"
       "          <enable_liveliness_protection>true</enable_liveliness_protection>\n"
       "          <enable_read_access_control>true</enable_read_access_control>\n"
       "          <enable_write_access_control>true</enable_write_access_control>\n"
       "          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>\n"
       "          <data_protection_kind>ENCRYPT</data_protection_kind>\n"
       "        </topic_rule>\n"
       "      </topic_access_rules>\n"
       "    </domain_rule>\n"
       "  </domain_access_rules>\n"
       "</dds>\n";
  return s;
}

std::string PermissionsXml(std::string_view identity, const Grant& grant,
                           Clock::time_point not_before, Clock::time_point not_after,
                           const InitOptions& o) {
  std::string s =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
      "xsi:noNamespaceSchemaLocation="
      "\"http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd\">\n"
      "  <permissions>\n"
      "    <grant name=\"";
  EscapeInto(identity, &s);
  s += "\">\n      <subject_name>";
  EscapeInto(SubjectName(identity), &s);
  s += "</subject_name>\n      <validity><not_before>" + IsoTime(not_before) +
       "</not_before><not_after>" + IsoTime(not_after) + "</not_after></validity>\n";
  s += "      <allow_rule>\n";
  s += DomainsXml(o, "        ");
  auto topics = [&](const char* what, const std::vector<std::string>& names) {
    if (names.empty()) return;
    s += std::string("        <") + what + ">\n          <topics>\n";
    for (const std::string& n : names) {
      s += "            <topic>";
      EscapeInto(n, &s);
      s += "</topic>\n";
    }
    // softarm uses no partitions; Cyclone 0.10 allows the default partition only when
    // a rule names one that matches "" (no <partitions> matches nothing there).
    s += "          </topics>\n          <partitions><partition>*</partition></partitions>\n";
    s += std::string("        </") + what + ">\n";
  };
  topics("publish", grant.publish);
  topics("subscribe", grant.subscribe);
  s += "      </allow_rule>\n      <default>DENY</default>\n    </grant>\n  "
       "</permissions>\n</dds>\n";
  return s;
}

InitResult InitSecurityDir(const InitOptions& o) {
  if (o.dir.empty()) throw std::invalid_argument("no directory given");
  if (o.workers < 1 || o.workers > 64) throw std::invalid_argument("workers must be 1..64");
  if (o.days < 1 || o.ca_days < o.days) throw std::invalid_argument("days must be 1..ca_days");
  if (o.domain_min < 0 || o.domain_max > 230 || o.domain_min > o.domain_max)
    throw std::invalid_argument("domains must lie in 0..230");
  for (char c : o.run_pattern) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '*' || c == '?';
    if (!ok) throw std::invalid_argument("run pattern may hold letters, digits, '_', '*' and '?'");
  }
  if (o.run_pattern.empty() || o.run_pattern.size() > 64)
    throw std::invalid_argument("run pattern must have 1..64 characters");
  const std::vector<std::string> names = IdentityNames(o.workers);
  const std::set<std::string> known(names.begin(), names.end());
  for (const std::string& e : o.expired) {
    if (!known.count(e)) throw std::invalid_argument("--expired: no identity '" + e + "'");
  }
  const fs::path dir(o.dir);
  std::error_code ec;
  if (fs::exists(dir, ec) && !(fs::is_directory(dir, ec) && fs::is_empty(dir, ec))) {
    throw std::invalid_argument(o.dir +
                                " exists and is not an empty folder (refusing to overwrite)");
  }

  UmaskGuard umask_guard;
  Writer w;
  w.Dir(dir);
  w.Dir(dir / "private");
  constexpr long kDay = 24 * 3600;
  const long skew = 3600;  // hosts' clocks may differ a little
  Key ca_key = NewKey();
  Cert ca = MakeCert(ca_key.get(), "softarm CA", nullptr, ca_key.get(), -skew, o.ca_days * kDay,
                     /*ca=*/true);
  w.File(dir / "private" / "ca_key.pem", KeyPem(ca_key.get()));
  w.File(dir / "ca.pem", CertPem(ca.get()));
  const std::string governance = GovernanceXml(o);
  w.File(dir / "governance.xml", governance);
  w.File(dir / "governance.p7s", SmimeSign(governance, ca.get(), ca_key.get()));

  const Clock::time_point now = Clock::now();
  for (const std::string& name : names) {
    const bool expired = std::count(o.expired.begin(), o.expired.end(), name) > 0;
    const long from = expired ? -2 * kDay : -skew;
    const long to = expired ? -kDay : o.days * kDay;
    Key key = NewKey();
    Cert cert = MakeCert(key.get(), name, ca.get(), ca_key.get(), from, to, /*ca=*/false);
    const fs::path sub = dir / name;
    w.Dir(sub);
    w.File(sub / "key.pem", KeyPem(key.get()));
    w.File(sub / "cert.pem", CertPem(cert.get()));
    const std::string permissions =
        PermissionsXml(name, RoleGrants(name, o.run_pattern), now + std::chrono::seconds(from),
                       now + std::chrono::seconds(to), o);
    w.File(sub / "permissions.xml", permissions);
    w.File(sub / "permissions.p7s", SmimeSign(permissions, ca.get(), ca_key.get()));
  }
  return InitResult{names, w.files};
}

}  // namespace softarm::security
