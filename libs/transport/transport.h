// Vendor-neutral DDS transport: participants, topics and raw envelope readers/writers.
//
// Contract
// - What it does: CreateParticipant() joins a DDS domain with one of two vendor
//   backends (Fast DDS or Cyclone DDS, chosen at run time; a third, in-process backend
//   serves tests without a network, see inprocess/inprocess_participant.h) configured for this
//   project (UDPv4 only, tuned for 2 MB samples, see deploy/dds/). Every topic carries
//   one wire type, softarm::wire::Envelope {seq, kind, payload}, whose payload holds
//   protobuf bytes; the two vendors interoperate on it. Topic names are prefixed with
//   the run id, so two runs on one network never see each other's data.
// - Typed use: most code wants pubsub.h (Publisher<Msg>/Subscriber<Msg>) and
//   request_reply.h, which sit on the raw interfaces declared here. RawWriter is public
//   for tools and tests that must put arbitrary (even invalid) bytes on a topic.
// - What blocks: RawWriter::Write() on a reliable topic blocks while the readers'
//   histories are full (back-pressure), at most TopicQos::max_blocking; WaitFor*()
//   block up to their timeout. Creating entities does not wait for discovery.
// - What fails: CreateParticipant() and Create*() throw TransportError with the cause
//   (bad settings, vendor refused the configuration, ...). Write() returns false when
//   back-pressure outlasted max_blocking (the sample was not sent) and throws
//   TransportError on other failures.
// - Threading: every class here is safe to use from several threads, except that one
//   RawReader must be drained (Take/WaitForData) by one thread at a time. The backend
//   runs its own network threads; nothing here calls user code on them: RawReader::Take
//   invokes its callback on the calling thread.
// - Ownership: readers and writers keep the vendor participant alive, so a Participant
//   may be destroyed before the readers/writers created from it (the domain is left
//   when the last one goes). Destroying a reader with samples pending is fine.
#ifndef SOFTARM_LIBS_TRANSPORT_TRANSPORT_H_
#define SOFTARM_LIBS_TRANSPORT_TRANSPORT_H_

#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "libs/config/keys.h"
#include "libs/transport/qos.h"
#include "libs/wire/limits.h"

namespace softarm::transport {

class TransportError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// kInProcess: topics within this process only, no network (inprocess/, for tests of the
// services without DDS).
enum class Backend { kFastDds, kCycloneDds, kInProcess };

// "fastdds" / "cyclonedds" / "inprocess" (the spelling of the CLI flag --dds).
std::string_view BackendName(Backend backend);
std::optional<Backend> ParseBackend(std::string_view name);

// DDS Security (OMG DDS Security 1.1 builtin plugins: PKI-DH authentication,
// Access-Permissions, AES-GCM-GMAC crypto), one participant's files. Filled in by the
// run configuration (libs/security, keys security.*), not a transport.* key. With
// `enabled`, both backends hand the files to the vendor's plugins; a participant whose
// identity, governance or permissions the vendor refuses is not created
// (TransportError), and one that cannot authenticate its peers discovers nothing.
struct SecurityFiles {
  bool enabled = false;
  std::string identity_ca;           // PEM CA certificate that signs identities
  std::string identity_certificate;  // PEM, this participant's identity
  std::string private_key;           // PEM, unencrypted
  std::string permissions_ca;        // PEM CA certificate that signs governance/permissions
  std::string governance;            // S/MIME-signed governance XML
  std::string permissions;           // S/MIME-signed permissions XML of this identity
  // Folder of Cyclone's plugin libraries (libdds_security_{auth,ac,crypto}.so).
  std::string cyclone_plugin_dir;
};

// Smallest TransportSettings::max_message_bytes, and what RTPS headers take of a
// datagram besides one fragment's data (Cyclone's FragmentSize = max - this).
inline constexpr std::uint32_t kMinMessageBytes = 1024;
inline constexpr std::uint32_t kRtpsFragmentOverheadBytes = 128;

struct TransportSettings {
  // Vendor implementation; both speak standard RTPS over UDPv4 and interoperate.
  Backend backend = Backend::kCycloneDds;
  // DDS domain (0..232): separates unrelated systems at the discovery level.
  std::uint32_t domain_id = 0;
  // Run identity, used as topic-name prefix ("softarm_<run_id>_<topic>") so two runs on
  // one network and domain do not mix. Letters, digits and '_' only, 1..64 chars.
  std::string run_id = "default";
  // Network interface to use, as an IPv4 address (both vendors accept it; Cyclone also
  // accepts a name such as "eth0"). Empty: the vendor's default choice.
  std::string interface_address;
  // All traffic on 127.0.0.1 with unicast discovery only (tests and single-host runs);
  // overrides interface_address, multicast and peers.
  bool loopback_only = false;
  // Use multicast for discovery. Set false on networks without multicast and list the
  // hosts in `peers`.
  bool multicast = true;
  // Unicast discovery peers (IPv4 addresses) for networks without multicast.
  std::vector<std::string> peers;
  // Fast DDS Discovery Server (`fastdds discovery`), as "IPv4:port" entries; the
  // position in the list is the server id (`fastdds discovery -i <position>`), from which
  // the server's GUID prefix follows. Non-empty: this participant is a discovery CLIENT
  // of these servers (no multicast, no peers; every participant of the run must use
  // them). Fast DDS only: Cyclone DDS does not speak the protocol, so CheckSettings()
  // refuses it with backend kCycloneDds.
  std::vector<std::string> discovery_servers;
  // Largest UDP datagram either vendor sends, in bytes (kMinMessageBytes..65500); 0: the
  // tuned 65500 of deploy/dds/ (fastest on loopback and clean networks). On a lossy
  // network use the path MTU's payload (1472 for MTU 1500, or less): a 64 KB datagram
  // is ~45 IP fragments and one lost fragment loses all of it (docs/operations.md
  // "Several hosts", measured by tests/net).
  std::uint32_t max_message_bytes = 0;
  // Per-topic payload ceilings in bytes (index: static_cast<size_t>(Topic)); a received
  // payload above it is dropped unparsed (wire::RejectReason::kOversized). 0: the QoS table's
  // default (DefaultQos(topic).max_payload_bytes).
  std::array<std::size_t, kTopicCount> max_payload_bytes{};
  // Content bounds every received sample is validated against (libs/wire/decode.h).
  wire::Limits limits;
  // Optional vendor configuration file replacing the embedded tuning
  // (deploy/dds/cyclonedds.xml or deploy/dds/fastdds.xml); empty: embedded copy.
  std::string vendor_config_file;
  // DDS Security; disabled by default (then nothing of it reaches the vendor).
  SecurityFiles security;
};

// One TransportSettings::discovery_servers entry, "IPv4:port" (port 1..65535): true and
// the parts (either pointer may be null) when it is well formed.
bool ParseDiscoveryServer(std::string_view text, std::string* ip, std::uint16_t* port);

// Throws TransportError when a setting is out of range (run id, domain id, addresses,
// a discovery server with a vendor other than Fast DDS).
void CheckSettings(const TransportSettings& settings);

// The configuration keys of TransportSettings (mounted as "transport.*"); run_id is the
// run's (run.id), not a transport key. The check is CheckSettings().
config::Keys<TransportSettings> TransportSettingsKeys();

// The DDS topic name of `topic` under `run_id`: "softarm_<run_id>_<base name>".
std::string QualifiedTopicName(std::string_view run_id, Topic topic);

// One received envelope. Views point into vendor-owned memory and are valid only during
// the RawReader::Take callback (no copy of a 2 MB payload is made before parsing).
struct RawSample {
  // Opaque, stable id of the sending DDS writer (hex); sequence numbers and reject
  // counters are kept per sender.
  std::string_view sender;
  std::uint64_t seq = 0;
  std::string_view kind;
  std::span<const std::uint8_t> payload;
};

class RawWriter {
 public:
  virtual ~RawWriter() = default;
  virtual Topic topic() const = 0;
  // Sends one envelope. Blocks under back-pressure up to TopicQos::max_blocking; returns
  // false when that ran out. Throws TransportError on any other failure.
  virtual bool Write(std::uint64_t seq, std::string_view kind,
                     std::span<const std::uint8_t> payload) = 0;
  // Readers currently matched (discovered, QoS compatible).
  virtual std::size_t MatchedReaders() const = 0;
  // Blocks until every matched reliable reader acknowledged everything written, or the
  // timeout; returns whether they did.
  virtual bool WaitForAcknowledgments(std::chrono::milliseconds timeout) = 0;
  // Polls MatchedReaders() until it reaches `count` or the timeout.
  bool WaitForMatched(std::size_t count, std::chrono::milliseconds timeout) const;
};

class RawReader {
 public:
  virtual ~RawReader() = default;
  virtual Topic topic() const = 0;
  // Removes up to `max` samples from the reader and calls `fn` for each, on the calling
  // thread; returns how many were taken. Never blocks for data. Exceptions from `fn`
  // propagate after the vendor's loan is returned.
  virtual std::size_t Take(std::size_t max, const std::function<void(const RawSample&)>& fn) = 0;
  // Blocks until samples may be available, Wake() is called, or the timeout; returns
  // true when data may be available (spurious true is allowed).
  virtual bool WaitForData(std::chrono::nanoseconds timeout) = 0;
  // Makes a concurrent or the next WaitForData() return early (used for shutdown).
  virtual void Wake() = 0;
  virtual std::size_t MatchedWriters() const = 0;
  bool WaitForMatched(std::size_t count, std::chrono::milliseconds timeout) const;
};

class Participant {
 public:
  virtual ~Participant() = default;
  virtual Backend backend() const = 0;
  virtual const TransportSettings& settings() const = 0;
  // QoS of `topic` as this participant applies it (DefaultQos with the settings'
  // payload ceilings).
  TopicQos QosFor(Topic topic) const;
  // Entities on the run-qualified topic with QosFor(topic). Throw TransportError.
  virtual std::unique_ptr<RawWriter> CreateRawWriter(Topic topic) = 0;
  virtual std::unique_ptr<RawReader> CreateRawReader(Topic topic) = 0;
};

// Joins the domain with settings.backend. Throws TransportError (with the vendor's
// complaint where it gives one) when the settings are invalid or the vendor refuses.
std::unique_ptr<Participant> CreateParticipant(const TransportSettings& settings);

}  // namespace softarm::transport

#endif  // SOFTARM_LIBS_TRANSPORT_TRANSPORT_H_
