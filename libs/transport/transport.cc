#include "libs/transport/transport.h"

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <netinet/in.h>

#include <charconv>
#include <thread>

#include "libs/transport/cyclonedds/cyclone_participant.h"
#include "libs/transport/fastdds/fastdds_participant.h"
#include "libs/transport/inprocess/inprocess_participant.h"

namespace softarm::transport {
namespace {

bool IsIpv4(std::string_view text) {
  int parts = 0;
  std::size_t i = 0;
  while (i <= text.size()) {
    std::size_t j = text.find('.', i);
    if (j == std::string_view::npos) j = text.size();
    std::string_view part = text.substr(i, j - i);
    if (part.empty() || part.size() > 3) return false;
    int value = 0;
    for (char c : part) {
      if (c < '0' || c > '9') return false;
      value = value * 10 + (c - '0');
    }
    if (value > 255) return false;
    ++parts;
    i = j + 1;
  }
  return parts == 4;
}

template <class CountFn>
bool PollUntil(std::size_t count, std::chrono::milliseconds timeout, CountFn fn) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (fn() < count) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

// transport.interface: empty, or an IPv4 address that one of this host's interfaces has
// (what both vendors bind to); an address the host does not have would start a process
// that never hears anybody.
std::optional<std::string> CheckInterface(const std::string& address) {
  if (address.empty()) return std::nullopt;
  if (!IsIpv4(address)) {
    return "transport.interface: '" + address + "' is not an IPv4 address (e.g. 10.0.0.5)";
  }
  ifaddrs* list = nullptr;
  if (::getifaddrs(&list) != 0) return std::nullopt;  // cannot tell; the vendor decides
  in_addr wanted{};
  ::inet_pton(AF_INET, address.c_str(), &wanted);
  bool found = false;
  std::string have;
  for (ifaddrs* a = list; a != nullptr; a = a->ifa_next) {
    if (a->ifa_addr == nullptr || a->ifa_addr->sa_family != AF_INET) continue;
    const in_addr got = reinterpret_cast<const sockaddr_in*>(a->ifa_addr)->sin_addr;
    char text[INET_ADDRSTRLEN] = {};
    ::inet_ntop(AF_INET, &got, text, sizeof(text));
    have += (have.empty() ? "" : ", ") + std::string(text);
    found = found || got.s_addr == wanted.s_addr;
  }
  ::freeifaddrs(list);
  if (found) return std::nullopt;
  return "transport.interface: no interface of this host has the address " + address + " (it has " +
         have + ")";
}

}  // namespace

std::string_view BackendName(Backend backend) {
  switch (backend) {
    case Backend::kFastDds:
      return "fastdds";
    case Backend::kCycloneDds:
      return "cyclonedds";
    case Backend::kInProcess:
      return "inprocess";
  }
  return "unknown";
}

std::optional<Backend> ParseBackend(std::string_view name) {
  if (name == "fastdds") return Backend::kFastDds;
  if (name == "cyclonedds") return Backend::kCycloneDds;
  if (name == "inprocess") return Backend::kInProcess;
  return std::nullopt;
}

bool ParseDiscoveryServer(std::string_view text, std::string* ip, std::uint16_t* port) {
  const std::size_t colon = text.rfind(':');
  if (colon == std::string_view::npos || !IsIpv4(text.substr(0, colon))) return false;
  const std::string_view digits = text.substr(colon + 1);
  if (digits.empty() || digits.size() > 5) return false;
  unsigned value = 0;
  for (char c : digits) {
    if (c < '0' || c > '9') return false;
    value = value * 10 + static_cast<unsigned>(c - '0');
  }
  if (value == 0 || value > 65535) return false;
  if (ip != nullptr) *ip = std::string(text.substr(0, colon));
  if (port != nullptr) *port = static_cast<std::uint16_t>(value);
  return true;
}

void CheckSettings(const TransportSettings& settings) {
  // RTPS well-known ports are 7400 + 250 * domain (+ offsets): above 232 they overflow.
  if (settings.domain_id > 232) {
    throw TransportError("domain id " + std::to_string(settings.domain_id) +
                         " out of range 0..232");
  }
  if (settings.run_id.empty() || settings.run_id.size() > 64) {
    throw TransportError("run id must have 1..64 characters");
  }
  for (char c : settings.run_id) {
    const bool ok =
        (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
    // Not '-': Cyclone DDS refuses it in topic names, and the run id is part of them.
    if (!ok) {
      throw TransportError("run id '" + settings.run_id +
                           "' may hold only letters, digits and '_'");
    }
  }
  for (const std::string& peer : settings.peers) {
    if (!IsIpv4(peer)) throw TransportError("peer '" + peer + "' is not an IPv4 address");
  }
  if (!settings.discovery_servers.empty()) {
    for (const std::string& server : settings.discovery_servers) {
      if (!ParseDiscoveryServer(server, nullptr, nullptr)) {
        throw TransportError("discovery server '" + server +
                             "' is not IPv4:port (e.g. 10.0.0.1:11811)");
      }
    }
    if (settings.backend == Backend::kCycloneDds) {
      throw TransportError(
          "a discovery server is Fast DDS only: Cyclone DDS does not speak the Fast DDS "
          "Discovery Server protocol (use transport.dds fastdds on every host of the run, or "
          "multicast or peers)");
    }
    if (!settings.peers.empty()) {
      throw TransportError(
          "discovery servers and peers exclude each other (clear transport.peers)");
    }
  }
  // Names go into XML configuration; refuse anything that could break out of it.
  for (char c : settings.interface_address) {
    if (c == '<' || c == '>' || c == '"' || c == '&' || c == '\'') {
      throw TransportError("bad character in interface '" + settings.interface_address + "'");
    }
  }
}

config::Keys<TransportSettings> TransportSettingsKeys() {
  using S = TransportSettings;
  config::Keys<S> keys;
  keys.AddCustom(
          "dds",
          "DDS vendor: fastdds or cyclonedds (they interoperate); inprocess: one process "
          "only (tests)",
          "VENDOR",
          [](S& s, std::string_view v) {
            auto backend = ParseBackend(v);
            if (!backend) {
              throw std::invalid_argument("must be fastdds, cyclonedds or inprocess, got '" +
                                          std::string(v) + "'");
            }
            s.backend = *backend;
          },
          [](const S& s) { return std::string(BackendName(s.backend)); })
      .Add("domain_id", &S::domain_id, "DDS domain id (0..232)", config::InRange(0u, 232u))
      .Add("loopback_only", &S::loopback_only, "all traffic on 127.0.0.1 (single host, tests)")
      .Add("multicast", &S::multicast, "multicast discovery")
      .Add("interface", &S::interface_address, "IPv4 address of the network interface to use")
      .Add("peers", &S::peers, "unicast discovery peers, comma-separated IPv4 addresses")
      .Add("discovery_server", &S::discovery_servers,
           "Fast DDS only: discovery servers (fastdds discovery -i N), comma-separated "
           "IPv4:port, the N-th entry is server id N; empty: multicast or peers")
      .AddCustom(
          "max_message_bytes",
          "largest UDP datagram, bytes (1024..65500; 0: the tuned 65500; on lossy networks "
          "the path MTU's payload, e.g. 1472)",
          "BYTES",
          [](S& s, std::string_view v) {
            std::uint32_t n = 0;
            const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), n);
            if (ec != std::errc() || end != v.data() + v.size() ||
                (n != 0 && (n < kMinMessageBytes || n > 65500))) {
              throw std::invalid_argument("must be 0 or " + std::to_string(kMinMessageBytes) +
                                          "..65500, got '" + std::string(v) + "'");
            }
            s.max_message_bytes = n;
          },
          [](const S& s) { return std::to_string(s.max_message_bytes); })
      .Add("vendor_config", &S::vendor_config_file,
           "vendor XML replacing the embedded tuning (deploy/dds/)")
      .AddCheck([](const S& s) -> std::optional<std::string> {
        try {
          TransportSettings checked = s;
          // The run id is checked as run.id. (assign(1, c): GCC 12 warns falsely,
          // -Wrestrict, on assigning a literal here.)
          checked.run_id.assign(1, 'x');
          CheckSettings(checked);
        } catch (const std::exception& e) {
          // Name the key a discovery-server problem comes from.
          const bool ds =
              std::string_view(e.what()).find("discovery server") != std::string_view::npos;
          return std::string(ds ? "transport.discovery_server: " : "transport: ") + e.what();
        }
        return std::nullopt;
      })
      .AddCheck([](const S& s) { return CheckInterface(s.interface_address); });
  return keys;
}

std::string QualifiedTopicName(std::string_view run_id, Topic topic) {
  std::string name = "softarm_";
  name += run_id;
  name += '_';
  name += TopicBaseName(topic);
  return name;
}

bool RawWriter::WaitForMatched(std::size_t count, std::chrono::milliseconds timeout) const {
  return PollUntil(count, timeout, [this] { return MatchedReaders(); });
}

bool RawReader::WaitForMatched(std::size_t count, std::chrono::milliseconds timeout) const {
  return PollUntil(count, timeout, [this] { return MatchedWriters(); });
}

TopicQos Participant::QosFor(Topic topic) const {
  TopicQos qos = DefaultQos(topic);
  const std::size_t ceiling = settings().max_payload_bytes[static_cast<std::size_t>(topic)];
  if (ceiling != 0) qos.max_payload_bytes = ceiling;
  return qos;
}

std::unique_ptr<Participant> CreateParticipant(const TransportSettings& settings) {
  CheckSettings(settings);
  switch (settings.backend) {
    case Backend::kFastDds:
      return fastdds::CreateFastDdsParticipant(settings);
    case Backend::kCycloneDds:
      return cyclonedds::CreateCycloneParticipant(settings);
    case Backend::kInProcess:
      return inprocess::CreateInProcessParticipant(settings);
  }
  throw TransportError("unknown backend");
}

}  // namespace softarm::transport

#if defined(__SANITIZE_ADDRESS__)
// Fast DDS 2.9.1 (Debian) itself trips AddressSanitizer when a DataReader is deleted:
// new-delete-type-mismatch inside RTPSReader::~RTPSReader for its StatisticsReaderImpl
// allocation (vendor code, sized delete of a derived object). Only that check is turned
// off, and only in sanitizer builds; ASAN_OPTIONS set by the user still take precedence.
// Defined here because transport.cc is linked into every program that uses the library.
extern "C" const char* __asan_default_options() { return "new_delete_type_mismatch=0"; }
#endif
