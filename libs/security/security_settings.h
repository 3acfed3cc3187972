// Which DDS Security files a softarm process uses (keys security.*), and the check that
// they are there before the process joins DDS.
//
// Contract
// - SecuritySettings is what the configuration says: enabled, a folder made by
//   `softarm security init` and/or explicit paths. A process adds its identity
//   (learner, evaluator, worker-<n>, operator; `security.identity` overrides it) and
//   ResolveSecurityFiles() turns both into the files of transport::SecurityFiles:
//   an explicit path wins, else <dir>/ca.pem, <dir>/governance.p7s and
//   <dir>/<identity>/{cert.pem,key.pem,permissions.p7s}.
// - What fails: ResolveSecurityFiles() throws config::ConfigError naming the key
//   (security.dir, security.cert, ...) when security is on and a file is missing, not a
//   regular file or unreadable, or no identity is known. It only stats and opens files;
//   it does not parse certificates (the vendor plugins do, when the participant is
//   created). With security off it returns a disabled SecurityFiles and reads nothing.
#ifndef SOFTARM_LIBS_SECURITY_SECURITY_SETTINGS_H_
#define SOFTARM_LIBS_SECURITY_SECURITY_SETTINGS_H_

#include <string>
#include <string_view>

#include "libs/config/keys.h"
#include "libs/config/loader.h"
#include "libs/transport/transport.h"

namespace softarm::security {

struct SecuritySettings {
  // DDS Security on (authentication, access control, encryption) for every participant.
  bool enabled = false;
  // Folder made by `softarm security init`; the default place of every file below.
  std::string dir;
  // Identity of this process; empty: the process's own role (learner, evaluator,
  // worker.id for a worker, operator for watch, pull and train's monitor).
  std::string identity;
  // Explicit files, overriding those under dir.
  std::string ca;              // identity CA certificate
  std::string permissions_ca;  // permissions CA certificate (default: the same as ca)
  std::string governance;      // signed governance
  std::string cert;            // this identity's certificate
  std::string key;             // this identity's private key
  std::string permissions;     // this identity's signed permissions
  // Folder of Cyclone DDS's security plugins (libdds_security_{auth,ac,crypto}.so);
  // empty: DefaultCyclonePluginDir().
  std::string cyclone_plugins;
};

// Where the build found Cyclone's security plugins (Debian: .../libddsc0debian).
std::string_view DefaultCyclonePluginDir();

// Mounted as "security.*" in services/common/run_config.cc. The check (no I/O): with
// enabled, either dir or all of ca, governance, cert, key and permissions are set.
config::Keys<SecuritySettings> SecuritySettingsKeys();

// The files of `role` (used when settings.identity is empty), checked to be readable.
// Throws config::ConfigError naming the key.
transport::SecurityFiles ResolveSecurityFiles(const SecuritySettings& settings,
                                              std::string_view role);

}  // namespace softarm::security

#endif  // SOFTARM_LIBS_SECURITY_SECURITY_SETTINGS_H_
