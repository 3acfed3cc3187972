// DDS Security material for one softarm deployment: a CA, one identity per role, a
// signed governance document and signed permissions per identity (OMG DDS Security 1.1
// builtin plugins: PKI-DH, Access-Permissions, AES-GCM-GMAC; understood by Fast DDS 2.9
// and Cyclone DDS 0.10).
//
// Contract
// - What it does: InitSecurityDir() creates `dir` (it must not exist or be empty) and
//   writes, with libcrypto:
//     ca.pem                       the CA certificate (identity CA = permissions CA)
//     private/ca_key.pem           the CA's private key (keep it off the run hosts)
//     governance.xml, .p7s         the domain rules, and the S/MIME-signed copy
//     <identity>/cert.pem, key.pem the identity's certificate (CN=<identity>,O=softarm)
//     <identity>/permissions.xml, .p7s   its grant, and the signed copy
//   for the identities learner, evaluator, worker-0..N-1, operator and rig. Every file is
//   written atomically with mode 0600 (folders 0700). Keys are ECDSA P-256.
// - Permissions: see RoleGrants(); everything not granted is denied. Topic names are
//   the DDS names ("softarm_<run id>_<topic>", libs/transport), with the run id a
//   pattern ("*" by default, any run).
// - Expired material for tests: identities named in `expired` get a certificate and a
//   permissions validity that ended a day before now.
// - What fails: throws std::invalid_argument for bad options (before anything is
//   written: workers, days, domains, pattern, unknown --expired name, `dir` not empty)
//   and SecurityInitError naming the file or the libcrypto step. Nothing blocks except
//   disk I/O.
#ifndef SOFTARM_LIBS_SECURITY_PKI_H_
#define SOFTARM_LIBS_SECURITY_PKI_H_

#include <chrono>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace softarm::security {

class SecurityInitError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// What one identity may do, as DDS topic names (patterns).
struct Grant {
  std::vector<std::string> publish;
  std::vector<std::string> subscribe;
};

// The role an identity name stands for: "learner", "evaluator", "operator", "rig", or
// "worker" for "worker-<n>"; empty for any other name.
std::string RoleOf(std::string_view identity);

// The grant of `identity` for runs matching `run_pattern`: learner publishes weights and
// metrics and reads transitions; a worker publishes transitions, metrics and rig_command
// and reads weights and rig_state; the evaluator publishes eval_reports, policy_reply
// and metrics and reads weights and policy_request; an operator reads metrics,
// eval_reports, policy_reply and rig_state and publishes policy_request, rig_command and
// rig_control; the rig (softarm-rig), the only publisher of rig_state, publishes it and
// metrics and reads rig_command and rig_control. Throws std::invalid_argument for an
// unknown role.
Grant RoleGrants(std::string_view identity, std::string_view run_pattern);

// "CN=<identity>,O=softarm": the subject of the identity's certificate and permissions.
std::string SubjectName(std::string_view identity);

struct InitOptions {
  std::string dir;
  int workers = 2;
  // Run ids the permissions apply to (DDS topic-name pattern: * and ? wildcards).
  std::string run_pattern = "*";
  // Validity of the identity certificates and permissions, from now.
  int days = 365;
  // Validity of the CA certificate.
  int ca_days = 3650;
  // Identities whose certificate and permissions expired yesterday (tests).
  std::vector<std::string> expired;
  // Domain ids the governance and permissions cover.
  int domain_min = 0;
  int domain_max = 230;  // Cyclone 0.10 refuses a governance naming 231 or 232
};

// Every identity InitSecurityDir() makes for `workers` workers.
std::vector<std::string> IdentityNames(int workers);

struct InitResult {
  std::vector<std::string> identities;
  std::vector<std::string> files;  // every file written
};

InitResult InitSecurityDir(const InitOptions& options);

// The XML texts (exposed for tests).
std::string GovernanceXml(const InitOptions& options);
std::string PermissionsXml(std::string_view identity, const Grant& grant,
                           std::chrono::system_clock::time_point not_before,
                           std::chrono::system_clock::time_point not_after,
                           const InitOptions& options);

}  // namespace softarm::security

#endif  // SOFTARM_LIBS_SECURITY_PKI_H_
