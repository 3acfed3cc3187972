#include "libs/security/security_settings.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

namespace softarm::security {
namespace {

// Absolute, so the vendor sees the same file whatever its working folder.
std::string Absolute(const std::string& path) {
  std::error_code ec;
  std::filesystem::path p = std::filesystem::absolute(path, ec);
  return ec ? path : p.lexically_normal().string();
}

// A regular, readable, non-empty file of sane size; else ConfigError naming `key`.
std::string CheckFile(const std::string& path, const std::string& key, const std::string& what) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    throw config::ConfigError(key + ": " + what + " '" + path + "': " + std::strerror(errno));
  }
  if (!S_ISREG(st.st_mode)) {
    throw config::ConfigError(key + ": " + what + " '" + path + "' is not a regular file");
  }
  if (st.st_size <= 0 || st.st_size > (1 << 20)) {
    throw config::ConfigError(key + ": " + what + " '" + path + "' is empty or over 1 MiB");
  }
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    throw config::ConfigError(key + ": " + what + " '" + path + "': " + std::strerror(errno));
  }
  ::close(fd);
  return Absolute(path);
}

bool SafeIdentity(std::string_view id) {
  if (id.empty() || id.size() > 64) return false;
  for (char c : id) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-';
    if (!ok) return false;
  }
  return true;
}

}  // namespace

std::string_view DefaultCyclonePluginDir() { return SOFTARM_CYCLONE_SECURITY_PLUGIN_DIR; }

config::Keys<SecuritySettings> SecuritySettingsKeys() {
  using S = SecuritySettings;
  config::Keys<S> keys;
  keys.Add("enabled", &S::enabled,
           "DDS Security: authenticated, access-controlled, encrypted participants "
           "(files from security.dir, see softarm security init)")
      .Add("dir", &S::dir, "folder made by softarm security init (CA, governance, identities)")
      .Add("identity", &S::identity,
           "identity of this process (empty: its role: learner, evaluator, worker.id, "
           "operator)")
      .Add("ca", &S::ca, "identity CA certificate (empty: <dir>/ca.pem)")
      .Add("permissions_ca", &S::permissions_ca,
           "permissions CA certificate (empty: security.ca or <dir>/ca.pem)")
      .Add("governance", &S::governance, "signed governance (empty: <dir>/governance.p7s)")
      .Add("cert", &S::cert, "identity certificate (empty: <dir>/<identity>/cert.pem)")
      .Add("key", &S::key, "identity private key (empty: <dir>/<identity>/key.pem)")
      .Add("permissions", &S::permissions,
           "signed permissions (empty: <dir>/<identity>/permissions.p7s)")
      .Add("cyclone_plugins", &S::cyclone_plugins,
           "folder of Cyclone's security plugins (empty: " +
               std::string(DefaultCyclonePluginDir()) + ")")
      .AddCheck([](const S& s) -> std::optional<std::string> {
        if (!s.identity.empty() && !SafeIdentity(s.identity)) {
          return "security.identity: letters, digits, '_' and '-' only (1..64), got '" +
                 s.identity + "'";
        }
        if (!s.enabled || !s.dir.empty()) return std::nullopt;
        if (s.ca.empty() || s.governance.empty() || s.cert.empty() || s.key.empty() ||
            s.permissions.empty()) {
          return "security.dir: security.enabled needs security.dir (or every one of "
                 "security.ca, governance, cert, key and permissions)";
        }
        return std::nullopt;
      });
  return keys;
}

transport::SecurityFiles ResolveSecurityFiles(const SecuritySettings& s, std::string_view role) {
  transport::SecurityFiles f;
  if (!s.enabled) return f;
  const std::string identity = s.identity.empty() ? std::string(role) : s.identity;
  if (!SafeIdentity(identity)) {
    throw config::ConfigError("security.identity: no identity for this process (role '" + identity +
                              "')");
  }
  auto pick = [&](const std::string& explicit_path, const std::string& key,
                  const std::string& under_dir, const std::string& what) {
    if (!explicit_path.empty()) return CheckFile(explicit_path, "security." + key, what);
    if (s.dir.empty()) {
      throw config::ConfigError("security." + key + ": not set and no security.dir");
    }
    return CheckFile(
        s.dir + "/" + under_dir, "security.dir",
        what + (under_dir.find('/') != std::string::npos ? " of identity '" + identity + "'"
                                                         : std::string()));
  };
  f.enabled = true;
  f.identity_ca = pick(s.ca, "ca", "ca.pem", "identity CA");
  f.permissions_ca =
      s.permissions_ca.empty()
          ? (s.ca.empty() ? pick("", "permissions_ca", "ca.pem", "permissions CA") : f.identity_ca)
          : pick(s.permissions_ca, "permissions_ca", "", "permissions CA");
  f.governance = pick(s.governance, "governance", "governance.p7s", "governance");
  f.identity_certificate = pick(s.cert, "cert", identity + "/cert.pem", "certificate");
  f.private_key = pick(s.key, "key", identity + "/key.pem", "private key");
  f.permissions = pick(s.permissions, "permissions", identity + "/permissions.p7s", "permissions");
  const std::string plugins =
      s.cyclone_plugins.empty() ? std::string(DefaultCyclonePluginDir()) : s.cyclone_plugins;
  f.cyclone_plugin_dir = Absolute(plugins);
  return f;
}

}  // namespace softarm::security
