#include "services/common/process_identity.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <ctime>
#include <random>

namespace softarm::services {

std::string HostName() {
  char buf[256] = {};
  if (::gethostname(buf, sizeof(buf) - 1) != 0 || buf[0] == '\0') return "?";
  return buf;
}

proto::ProcessIdentity MakeProcessIdentity(const std::string& role, const std::string& name) {
  proto::ProcessIdentity id;
  id.set_role(role);
  id.set_name(name);
  id.set_host(HostName());
  id.set_pid(static_cast<std::uint32_t>(::getpid()));
  id.set_parent_pid(static_cast<std::uint32_t>(::getppid()));
  std::random_device random;
  char hex[33];
  for (int i = 0; i < 4; ++i) std::snprintf(hex + 8 * i, 9, "%08x", random());
  id.set_incarnation(hex);
  id.set_start_time_ns(std::chrono::duration_cast<std::chrono::nanoseconds>(
                           std::chrono::system_clock::now().time_since_epoch())
                           .count());
  return id;
}

std::string Describe(const proto::ProcessIdentity& id) {
  if (id.incarnation().empty())
    return (id.name().empty() ? "a process" : id.name()) + " (no identity)";
  const std::time_t start = static_cast<std::time_t>(id.start_time_ns() / 1'000'000'000);
  std::tm tm{};
  ::gmtime_r(&start, &tm);
  char when[32];
  std::strftime(when, sizeof(when), "%Y-%m-%d %H:%M:%S", &tm);
  return id.name() + " pid " + std::to_string(id.pid()) + " on " + id.host() + " (incarnation " +
         id.incarnation().substr(0, 8) + ", started " + when + " UTC)";
}

}  // namespace softarm::services
