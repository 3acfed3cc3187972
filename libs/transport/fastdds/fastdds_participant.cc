#include "libs/transport/fastdds/fastdds_participant.h"

#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include <condition_variable>
#include <cstdio>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include "libs/transport/embedded_config.h"
#include "libs/transport/fastdds/envelope_type.h"

namespace softarm::transport::fastdds {
namespace {

namespace dds = eprosima::fastdds::dds;
using eprosima::fastrtps::Duration_t;
using eprosima::fastrtps::rtps::IPLocator;
using eprosima::fastrtps::rtps::Locator_t;
using ReturnCode = eprosima::fastrtps::types::ReturnCode_t;

constexpr char kParticipantProfile[] = "softarm_participant";
// Participant announcement period unless a profile sets one (Fast DDS's default: 3 s).
constexpr std::int32_t kAnnouncementPeriodS = 1;
constexpr std::int32_t kFastDdsDefaultAnnouncementPeriodS = 3;

Duration_t ToDuration(std::chrono::nanoseconds d) {
  const auto ns = std::max<std::int64_t>(0, d.count());
  return Duration_t(static_cast<std::int32_t>(ns / 1'000'000'000),
                    static_cast<std::uint32_t>(ns % 1'000'000'000));
}

// Profiles are process-global in Fast DDS and loading the same one twice fails, so each
// source (embedded text or a file) is loaded once.
void LoadProfiles(const std::string& file) {
  static std::mutex mu;
  static std::set<std::string> loaded;
  std::lock_guard lock(mu);
  if (loaded.count(file)) return;
  auto* factory = dds::DomainParticipantFactory::get_instance();
  const ReturnCode rc = file.empty()
                            ? factory->load_XML_profiles_string(kEmbeddedFastDdsConfig.data(),
                                                                kEmbeddedFastDdsConfig.size())
                            : factory->load_XML_profiles_file(file);
  if (rc != ReturnCode::RETCODE_OK) {
    throw TransportError(
        "fastdds: cannot load XML profiles from " +
        (file.empty() ? std::string("the embedded deploy/dds/fastdds.xml") : file));
  }
  loaded.insert(file);
}

Locator_t Udpv4Locator(const std::string& address) {
  Locator_t locator;
  locator.kind = LOCATOR_KIND_UDPv4;
  IPLocator::setIPv4(locator, address);
  // Port 0: Fast DDS tries the well-known ports of participant ids
  // 0..maxInitialPeersRange-1 on that host.
  return locator;
}

// DDS Security through the builtin plugins' participant properties. Fast DDS reads
// "file://" URIs (it strips those 7 characters, so an absolute path gives file:///...).
void AddSecurityProperties(const SecurityFiles& sec, dds::DomainParticipantQos* qos) {
  auto& props = qos->properties().properties();
  auto add = [&](const char* name, const std::string& value) { props.emplace_back(name, value); };
  auto file = [](const std::string& path) { return "file://" + path; };
  add("dds.sec.auth.plugin", "builtin.PKI-DH");
  add("dds.sec.auth.builtin.PKI-DH.identity_ca", file(sec.identity_ca));
  add("dds.sec.auth.builtin.PKI-DH.identity_certificate", file(sec.identity_certificate));
  add("dds.sec.auth.builtin.PKI-DH.private_key", file(sec.private_key));
  add("dds.sec.access.plugin", "builtin.Access-Permissions");
  add("dds.sec.access.builtin.Access-Permissions.permissions_ca", file(sec.permissions_ca));
  add("dds.sec.access.builtin.Access-Permissions.governance", file(sec.governance));
  add("dds.sec.access.builtin.Access-Permissions.permissions", file(sec.permissions));
  add("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
}

dds::DomainParticipantQos ParticipantQos(const TransportSettings& settings) {
  LoadProfiles(settings.vendor_config_file);
  dds::DomainParticipantQos qos;
  if (dds::DomainParticipantFactory::get_instance()->get_participant_qos_from_profile(
          kParticipantProfile, qos) != ReturnCode::RETCODE_OK) {
    throw TransportError(std::string("fastdds: no participant profile '") + kParticipantProfile +
                         "'");
  }
  const std::string address = settings.loopback_only ? "127.0.0.1" : settings.interface_address;
  bool have_udp = false;
  for (auto& transport : qos.transport().user_transports) {
    auto udp =
        std::dynamic_pointer_cast<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(transport);
    if (!udp) continue;
    // A copy: the profile's descriptor is shared by every participant of the process.
    auto copy = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(*udp);
    // Not with a discovery server: Fast DDS 2.9 clients with an interface whitelist never
    // met the server (measured in tests/net: no discovery at all; without it, at once),
    // so a client listens on every interface and the server tells its peers where.
    if (!address.empty() && settings.discovery_servers.empty()) {
      copy->interfaceWhiteList = {address};
    }
    // Datagrams within the path MTU (TransportSettings::max_message_bytes): RTPS
    // fragments and repairs the samples instead of IP fragmenting 64 KB datagrams.
    if (settings.max_message_bytes != 0) copy->maxMessageSize = settings.max_message_bytes;
    transport = copy;
    have_udp = true;
  }
  if (!have_udp || qos.transport().use_builtin_transports) {
    throw TransportError(
        "fastdds: the profile must use only a UDPv4 transport "
        "(useBuiltinTransports false), or shared memory breaks interop");
  }
  auto& builtin = qos.wire_protocol().builtin;
  if (settings.loopback_only) {
    builtin.initialPeersList.clear();
    builtin.initialPeersList.push_back(Udpv4Locator("127.0.0.1"));
  } else {
    for (const std::string& peer : settings.peers)
      builtin.initialPeersList.push_back(Udpv4Locator(peer));
  }
  if (!settings.discovery_servers.empty()) {
    // Discovery Server: this participant is a CLIENT that meets the others only through
    // the servers (`fastdds discovery -i <index>`), whose GUID prefix follows from its
    // index in the list; no multicast, no initial peers.
    auto& discovery = builtin.discovery_config;
    discovery.discoveryProtocol = eprosima::fastrtps::rtps::DiscoveryProtocol_t::CLIENT;
    builtin.initialPeersList.clear();
    builtin.metatrafficMulticastLocatorList.clear();
    builtin.avoid_builtin_multicast = true;
    for (std::size_t i = 0; i < settings.discovery_servers.size(); ++i) {
      std::string ip;
      std::uint16_t port = 0;
      if (!ParseDiscoveryServer(settings.discovery_servers[i], &ip, &port)) {
        throw TransportError("fastdds: bad discovery server '" + settings.discovery_servers[i] +
                             "'");
      }
      eprosima::fastdds::rtps::RemoteServerAttributes server;
      if (!eprosima::fastdds::rtps::get_server_client_default_guidPrefix(static_cast<int>(i),
                                                                         server.guidPrefix)) {
        throw TransportError("fastdds: no default GUID prefix for discovery server id " +
                             std::to_string(i));
      }
      Locator_t locator = Udpv4Locator(ip);
      IPLocator::setPhysicalPort(locator, port);
      server.metatrafficUnicastLocatorList.push_back(locator);
      discovery.m_DiscoveryServers.push_back(server);
    }
  } else {
    // Peers that lost this participant (a partition longer than the lease) find it
    // again at its next announcement. Fast DDS's default period is 3 s: a cut-off
    // worker then acted with current weights 2.7-3.0 s after the heal (tests/net); at
    // 1 s, 1.0-1.2 s. It costs one small datagram per participant per second. A
    // profile's own period is kept (one of exactly 3 s looks like the default).
    Duration_t& period = builtin.discovery_config.leaseDuration_announcementperiod;
    if (period == Duration_t(kFastDdsDefaultAnnouncementPeriodS, 0)) {
      period = Duration_t(kAnnouncementPeriodS, 0);
    }
    if (!settings.multicast || settings.loopback_only) {
      // Unicast-only discovery: announce on a unicast metatraffic locator and listen on
      // no multicast group.
      builtin.metatrafficMulticastLocatorList.clear();
      builtin.avoid_builtin_multicast = true;
    }
  }
  if (settings.security.enabled) AddSecurityProperties(settings.security, &qos);
  return qos;
}

}  // namespace

std::chrono::milliseconds AnnouncementPeriod(const TransportSettings& settings) {
  const Duration_t period = ParticipantQos(settings)
                                .wire_protocol()
                                .builtin.discovery_config.leaseDuration_announcementperiod;
  return std::chrono::milliseconds(std::int64_t{period.seconds} * 1000 +
                                   period.nanosec / 1'000'000);
}

namespace {

// Owns the Fast DDS participant and everything created in it; shared by the Participant
// handle and every reader/writer, so the participant is deleted last.
class Context {
 public:
  explicit Context(const TransportSettings& settings) : settings_(settings) {
    auto* factory = dds::DomainParticipantFactory::get_instance();
    participant_ = factory->create_participant(settings.domain_id, ParticipantQos(settings),
                                               nullptr, dds::StatusMask::none());
    if (participant_ == nullptr) {
      throw TransportError(
          "fastdds: cannot create participant on domain " + std::to_string(settings.domain_id) +
          (settings.security.enabled ? " (DDS Security refused this identity, governance or "
                                       "permissions: expired, wrong CA or bad signature? the "
                                       "Fast DDS log above says which)"
                                     : ""));
    }
    type_ = dds::TypeSupport(new EnvelopeType());
    if (type_.register_type(participant_) != ReturnCode::RETCODE_OK) {
      Destroy();
      throw TransportError("fastdds: cannot register type");
    }
    publisher_ = participant_->create_publisher(dds::PUBLISHER_QOS_DEFAULT, nullptr);
    subscriber_ = participant_->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT, nullptr);
    if (publisher_ == nullptr || subscriber_ == nullptr) {
      Destroy();
      throw TransportError("fastdds: cannot create publisher/subscriber");
    }
  }
  ~Context() { Destroy(); }

  const TransportSettings& settings() const { return settings_; }
  dds::Publisher* publisher() { return publisher_; }
  dds::Subscriber* subscriber() { return subscriber_; }

  // Topics are created once per name and live as long as the participant.
  dds::Topic* GetTopic(Topic topic) {
    std::lock_guard lock(mu_);
    auto it = topics_.find(topic);
    if (it != topics_.end()) return it->second;
    const std::string name = QualifiedTopicName(settings_.run_id, topic);
    dds::Topic* t = participant_->create_topic(name, kEnvelopeTypeName, dds::TOPIC_QOS_DEFAULT);
    if (t == nullptr) throw TransportError("fastdds: cannot create topic " + name);
    topics_.emplace(topic, t);
    return t;
  }

 private:
  void Destroy() {
    if (participant_ == nullptr) return;
    participant_->delete_contained_entities();
    dds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
    participant_ = nullptr;
  }

  TransportSettings settings_;
  dds::DomainParticipant* participant_ = nullptr;
  dds::TypeSupport type_;
  dds::Publisher* publisher_ = nullptr;
  dds::Subscriber* subscriber_ = nullptr;
  std::mutex mu_;
  std::map<Topic, dds::Topic*> topics_;
};

void ApplyCommon(const TopicQos& q, std::int32_t depth, dds::ReliabilityQosPolicy& reliability,
                 dds::DurabilityQosPolicy& durability, dds::HistoryQosPolicy& history,
                 dds::ResourceLimitsQosPolicy& limits, dds::RTPSEndpointQos& endpoint,
                 dds::DataSharingQosPolicy& data_sharing) {
  reliability.kind = q.reliability == Reliability::kReliable ? dds::RELIABLE_RELIABILITY_QOS
                                                             : dds::BEST_EFFORT_RELIABILITY_QOS;
  reliability.max_blocking_time = ToDuration(q.max_blocking);
  durability.kind = q.durability == Durability::kTransientLocal
                        ? dds::TRANSIENT_LOCAL_DURABILITY_QOS
                        : dds::VOLATILE_DURABILITY_QOS;
  history.kind =
      q.history == History::kKeepAll ? dds::KEEP_ALL_HISTORY_QOS : dds::KEEP_LAST_HISTORY_QOS;
  history.depth = depth;
  // Keyless topic: one instance. With keep-all these limits are what makes a full
  // reader push back on the writer.
  limits.max_instances = 1;
  limits.max_samples = depth;
  limits.max_samples_per_instance = depth;
  limits.allocated_samples = std::min<std::int32_t>(depth, 16);
  // Payloads range from 100 B to several MB: start small and grow per sample.
  endpoint.history_memory_policy = eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
  data_sharing.off();
}

class FastWriter final : public RawWriter {
 public:
  FastWriter(std::shared_ptr<Context> ctx, Topic topic, const TopicQos& q)
      : ctx_(std::move(ctx)), topic_(topic), max_blocking_(q.max_blocking) {
    dds::DataWriterQos qos = ctx_->publisher()->get_default_datawriter_qos();
    ApplyCommon(q, q.writer_depth, qos.reliability(), qos.durability(), qos.history(),
                qos.resource_limits(), qos.endpoint(), qos.data_sharing());
    // Synchronous sends from the caller's thread: lowest latency, and Fast DDS 2.9
    // fragments large samples in this mode too.
    qos.publish_mode().kind = dds::SYNCHRONOUS_PUBLISH_MODE;
    // Frequent heartbeats let a reader that was full ask for the rest soon after it
    // drained, instead of waiting the default 3 s.
    qos.reliable_writer_qos().times.heartbeatPeriod = Duration_t(0, 50'000'000);
    writer_ = ctx_->publisher()->create_datawriter(ctx_->GetTopic(topic), qos, nullptr,
                                                   dds::StatusMask::none());
    if (writer_ == nullptr) throw TransportError("fastdds: cannot create writer");
  }
  ~FastWriter() override { ctx_->publisher()->delete_datawriter(writer_); }

  Topic topic() const override { return topic_; }

  bool Write(std::uint64_t seq, std::string_view kind,
             std::span<const std::uint8_t> payload) override {
    Envelope e;
    e.seq = seq;
    e.kind.assign(kind);
    e.out = payload;
    // Fast DDS 2.9 does not block a full keep-all writer for max_blocking_time: it
    // returns TIMEOUT at the first acknowledgement event that does not free the oldest
    // sample (seen after ~5 ms). Retrying until our own deadline gives the documented
    // back-pressure; a refused write adds nothing to the history, so no gap appears.
    const auto deadline = std::chrono::steady_clock::now() + max_blocking_;
    while (true) {
      const ReturnCode rc = writer_->write(&e, eprosima::fastrtps::rtps::c_InstanceHandle_Unknown);
      if (rc == ReturnCode::RETCODE_OK) return true;
      if (rc != ReturnCode::RETCODE_TIMEOUT && rc != ReturnCode::RETCODE_OUT_OF_RESOURCES) {
        throw TransportError("fastdds: write failed (code " + std::to_string(rc()) + ")");
      }
      if (std::chrono::steady_clock::now() >= deadline) return false;
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
  }

  std::size_t MatchedReaders() const override {
    dds::PublicationMatchedStatus st;
    if (writer_->get_publication_matched_status(st) != ReturnCode::RETCODE_OK) return 0;
    return static_cast<std::size_t>(st.current_count);
  }

  bool WaitForAcknowledgments(std::chrono::milliseconds timeout) override {
    return writer_->wait_for_acknowledgments(ToDuration(timeout)) == ReturnCode::RETCODE_OK;
  }

 private:
  std::shared_ptr<Context> ctx_;
  Topic topic_;
  std::chrono::milliseconds max_blocking_;
  dds::DataWriter* writer_ = nullptr;
};

class FastReader final : public RawReader, private dds::DataReaderListener {
 public:
  FastReader(std::shared_ptr<Context> ctx, Topic topic, const TopicQos& q)
      : ctx_(std::move(ctx)), topic_(topic) {
    dds::DataReaderQos qos = ctx_->subscriber()->get_default_datareader_qos();
    ApplyCommon(q, q.depth, qos.reliability(), qos.durability(), qos.history(),
                qos.resource_limits(), qos.endpoint(), qos.data_sharing());
    reader_ = ctx_->subscriber()->create_datareader(ctx_->GetTopic(topic), qos, this,
                                                    dds::StatusMask::data_available());
    if (reader_ == nullptr) throw TransportError("fastdds: cannot create reader");
  }
  ~FastReader() override {
    // Detach first so no listener call reaches this object while it is destroyed.
    reader_->set_listener(nullptr);
    ctx_->subscriber()->delete_datareader(reader_);
  }

  Topic topic() const override { return topic_; }

  std::size_t Take(std::size_t max, const std::function<void(const RawSample&)>& fn) override {
    std::size_t taken = 0;
    char sender[40];
    dds::SampleInfo info;
    while (taken < max && reader_->take_next_sample(&sample_, &info) == ReturnCode::RETCODE_OK) {
      ++taken;
      if (!info.valid_data) continue;
      // The GUID prefix + entity id of the remote writer, as an opaque id.
      const auto& v = info.publication_handle.value;
      std::snprintf(sender, sizeof sender,
                    "f%02x%02x%02x%02x%02x%02x%02x%02x%02x%02x%02x%02x%02x%02x%02x%02x", v[0], v[1],
                    v[2], v[3], v[4], v[5], v[6], v[7], v[8], v[9], v[10], v[11], v[12], v[13],
                    v[14], v[15]);
      RawSample s;
      s.sender = sender;
      s.seq = sample_.seq;
      s.kind = sample_.kind;
      s.payload = sample_.in();
      fn(s);
    }
    return taken;
  }

  bool WaitForData(std::chrono::nanoseconds timeout) override {
    // Asked without holding mu_: Fast DDS calls on_data_available with the reader's
    // own mutex held and then takes mu_, so taking them in the other order deadlocks
    // (seen under load in the benchmark).
    if (reader_->get_unread_count() > 0) return true;
    std::unique_lock lock(mu_);
    // A sample arriving after the check above sets pending_ under mu_, so it is seen.
    cv_.wait_for(lock, timeout, [this] { return pending_ || woken_; });
    const bool data = pending_;
    pending_ = false;
    woken_ = false;
    return data;
  }

  void Wake() override {
    std::lock_guard lock(mu_);
    woken_ = true;
    cv_.notify_all();
  }

  std::size_t MatchedWriters() const override {
    dds::SubscriptionMatchedStatus st;
    if (reader_->get_subscription_matched_status(st) != ReturnCode::RETCODE_OK) return 0;
    return static_cast<std::size_t>(st.current_count);
  }

 private:
  // Runs on a Fast DDS thread: only signal, never call user code.
  void on_data_available(dds::DataReader*) override {
    std::lock_guard lock(mu_);
    pending_ = true;
    cv_.notify_all();
  }

  std::shared_ptr<Context> ctx_;
  Topic topic_;
  dds::DataReader* reader_ = nullptr;
  Envelope sample_;  // reused receive buffer; Take runs on one thread at a time
  std::mutex mu_;
  std::condition_variable cv_;
  bool pending_ = false;
  bool woken_ = false;
};

class FastParticipant final : public Participant {
 public:
  explicit FastParticipant(std::shared_ptr<Context> ctx) : ctx_(std::move(ctx)) {}
  Backend backend() const override { return Backend::kFastDds; }
  const TransportSettings& settings() const override { return ctx_->settings(); }
  std::unique_ptr<RawWriter> CreateRawWriter(Topic topic) override {
    return std::make_unique<FastWriter>(ctx_, topic, QosFor(topic));
  }
  std::unique_ptr<RawReader> CreateRawReader(Topic topic) override {
    return std::make_unique<FastReader>(ctx_, topic, QosFor(topic));
  }

 private:
  std::shared_ptr<Context> ctx_;
};

}  // namespace

std::unique_ptr<Participant> CreateFastDdsParticipant(const TransportSettings& settings) {
  return std::make_unique<FastParticipant>(std::make_shared<Context>(settings));
}

}  // namespace softarm::transport::fastdds
