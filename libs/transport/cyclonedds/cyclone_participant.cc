#include "libs/transport/cyclonedds/cyclone_participant.h"

#include <dds/dds.h>

#include <cinttypes>
#include <cstdio>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>

#include "libs/transport/cyclonedds/envelope.h"
#include "libs/transport/embedded_config.h"

namespace softarm::transport::cyclonedds {
namespace {

[[noreturn]] void Fail(const std::string& what, dds_return_t rc) {
  throw TransportError("cyclonedds: " + what + ": " + dds_strretcode(rc));
}

dds_duration_t ToDuration(std::chrono::nanoseconds d) {
  return d.count() <= 0 ? 0 : static_cast<dds_duration_t>(d.count());
}

// Cyclone accepts one configuration per domain and process (dds_create_domain fails the
// second time), while tests and tools create several participants on one domain. The
// registry shares the domain among them and refuses a conflicting configuration.
class DomainRegistry {
 public:
  static DomainRegistry& Get() {
    static DomainRegistry* registry = new DomainRegistry();  // never destroyed: used at exit
    return *registry;
  }

  void Acquire(dds_domainid_t id, const std::string& config) {
    std::lock_guard lock(mu_);
    auto it = domains_.find(id);
    if (it != domains_.end()) {
      if (it->second.config != config) {
        throw TransportError("cyclonedds: domain " + std::to_string(id) +
                             " already open in this process with other network settings");
      }
      ++it->second.refs;
      return;
    }
    const dds_entity_t domain = dds_create_domain(id, config.c_str());
    if (domain < 0)
      Fail("cannot create domain " + std::to_string(id) + " (bad configuration?)", domain);
    domains_.emplace(id, Entry{domain, config, 1});
  }

  void Release(dds_domainid_t id) {
    std::lock_guard lock(mu_);
    auto it = domains_.find(id);
    if (it == domains_.end()) return;
    if (--it->second.refs == 0) {
      dds_delete(it->second.domain);
      domains_.erase(it);
    }
  }

 private:
  struct Entry {
    dds_entity_t domain;
    std::string config;
    int refs;
  };
  std::mutex mu_;
  std::map<dds_domainid_t, Entry> domains_;
};

// Owns the Cyclone participant; shared by the Participant handle and every reader and
// writer, so the participant goes last whatever order the user destroys things in.
struct Context {
  dds_domainid_t domain_id = 0;
  bool domain_acquired = false;
  dds_entity_t participant = 0;
  TransportSettings settings;

  ~Context() {
    if (participant > 0) dds_delete(participant);
    if (domain_acquired) DomainRegistry::Get().Release(domain_id);
  }
};

// QoS of our TopicQos plus XCDR1, the representation Fast DDS 2.9 understands.
class Qos {
 public:
  Qos(const TopicQos& q, bool writer) : qos_(dds_create_qos()) {
    dds_qset_reliability(qos_,
                         q.reliability == Reliability::kReliable ? DDS_RELIABILITY_RELIABLE
                                                                 : DDS_RELIABILITY_BEST_EFFORT,
                         ToDuration(q.max_blocking));
    dds_qset_durability(qos_, q.durability == Durability::kTransientLocal
                                  ? DDS_DURABILITY_TRANSIENT_LOCAL
                                  : DDS_DURABILITY_VOLATILE);
    const std::int32_t depth = writer ? q.writer_depth : q.depth;
    if (q.history == History::kKeepAll) {
      dds_qset_history(qos_, DDS_HISTORY_KEEP_ALL, 0);
      dds_qset_resource_limits(qos_, depth, DDS_LENGTH_UNLIMITED, depth);
    } else {
      dds_qset_history(qos_, DDS_HISTORY_KEEP_LAST, depth);
    }
    if (writer && q.durability == Durability::kTransientLocal) {
      // What the writer keeps for late joiners (Cyclone's default is keep-last 1):
      // the newest writer_depth samples, never blocking for lack of a reader.
      dds_qset_durability_service(qos_, 0, DDS_HISTORY_KEEP_LAST, q.writer_depth,
                                  DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
    }
    const dds_data_representation_id_t xcdr1 = DDS_DATA_REPRESENTATION_XCDR1;
    dds_qset_data_representation(qos_, 1, &xcdr1);
  }
  ~Qos() { dds_delete_qos(qos_); }
  Qos(const Qos&) = delete;
  Qos& operator=(const Qos&) = delete;
  const dds_qos_t* get() const { return qos_; }

 private:
  dds_qos_t* qos_;
};

dds_entity_t MakeTopic(const Context& ctx, Topic topic) {
  const std::string name = QualifiedTopicName(ctx.settings.run_id, topic);
  const dds_entity_t t = dds_create_topic(ctx.participant, &softarm_wire_Envelope_desc,
                                          name.c_str(), nullptr, nullptr);
  if (t < 0) Fail("cannot create topic " + name, t);
  return t;
}

class CycloneWriter final : public RawWriter {
 public:
  CycloneWriter(std::shared_ptr<Context> ctx, Topic topic, const TopicQos& qos)
      : ctx_(std::move(ctx)), topic_(topic) {
    topic_entity_ = MakeTopic(*ctx_, topic);
    Qos q(qos, /*writer=*/true);
    writer_ = dds_create_writer(ctx_->participant, topic_entity_, q.get(), nullptr);
    if (writer_ < 0) {
      dds_delete(topic_entity_);
      Fail("cannot create writer", writer_);
    }
  }
  ~CycloneWriter() override {
    dds_delete(writer_);
    dds_delete(topic_entity_);
  }

  Topic topic() const override { return topic_; }

  bool Write(std::uint64_t seq, std::string_view kind,
             std::span<const std::uint8_t> payload) override {
    // The sample only borrows the caller's bytes (_release = false): Cyclone serializes
    // straight from them, so a 2 MB payload is copied once, into the wire buffer. The
    // kind needs a NUL-terminated copy; a local keeps Write() safe across threads.
    std::string kind_z(kind);
    softarm_wire_Envelope sample{};
    sample.seq = seq;
    sample.kind = kind_z.data();
    sample.payload._maximum = static_cast<std::uint32_t>(payload.size());
    sample.payload._length = static_cast<std::uint32_t>(payload.size());
    sample.payload._buffer = const_cast<std::uint8_t*>(payload.data());
    sample.payload._release = false;
    const dds_return_t rc = dds_write(writer_, &sample);
    if (rc == DDS_RETCODE_TIMEOUT) return false;
    if (rc < 0) Fail("write failed", rc);
    return true;
  }

  std::size_t MatchedReaders() const override {
    dds_publication_matched_status_t st{};
    if (dds_get_publication_matched_status(writer_, &st) < 0) return 0;
    return st.current_count;
  }

  bool WaitForAcknowledgments(std::chrono::milliseconds timeout) override {
    return dds_wait_for_acks(writer_, ToDuration(timeout)) == DDS_RETCODE_OK;
  }

 private:
  std::shared_ptr<Context> ctx_;
  Topic topic_;
  dds_entity_t topic_entity_ = 0;
  dds_entity_t writer_ = 0;
};

class CycloneReader final : public RawReader {
 public:
  CycloneReader(std::shared_ptr<Context> ctx, Topic topic, const TopicQos& qos)
      : ctx_(std::move(ctx)), topic_(topic) {
    topic_entity_ = MakeTopic(*ctx_, topic);
    Qos q(qos, /*writer=*/false);
    reader_ = dds_create_reader(ctx_->participant, topic_entity_, q.get(), nullptr);
    if (reader_ < 0) {
      dds_delete(topic_entity_);
      Fail("cannot create reader", reader_);
    }
    // A waitset instead of a listener: the draining thread is ours, so user code never
    // runs on Cyclone's receive threads and cannot stall them.
    waitset_ = dds_create_waitset(ctx_->participant);
    readcond_ = dds_create_readcondition(reader_, DDS_ANY_STATE);
    guard_ = dds_create_guardcondition(ctx_->participant);
    if (waitset_ < 0 || readcond_ < 0 || guard_ < 0 ||
        dds_waitset_attach(waitset_, readcond_, 0) < 0 ||
        dds_waitset_attach(waitset_, guard_, 1) < 0) {
      Cleanup();
      throw TransportError("cyclonedds: cannot set up the reader's waitset");
    }
  }
  ~CycloneReader() override { Cleanup(); }

  // The sending writer's GUID as hex: stable across rediscovery (the publication handle
  // is not: a writer forgotten after its lease, e.g. in a partition, and discovered
  // again gets a new one, and its retained history would then pass the sequence
  // tracker again). Falls back to the handle when the writer is already gone.
  std::string_view SenderId(dds_instance_handle_t handle, char* fallback, std::size_t size) {
    auto it = senders_.find(handle);
    if (it != senders_.end()) return it->second;
    dds_builtintopic_endpoint_t* ep = dds_get_matched_publication_data(reader_, handle);
    if (ep == nullptr) {
      std::snprintf(fallback, size, "c%016" PRIx64, static_cast<std::uint64_t>(handle));
      return fallback;
    }
    std::string id = "g";
    char hex[3];
    for (unsigned char b : ep->key.v) {
      std::snprintf(hex, sizeof hex, "%02x", b);
      id += hex;
    }
    dds_builtintopic_free_endpoint(ep);
    return senders_.emplace(handle, std::move(id)).first->second;
  }

  Topic topic() const override { return topic_; }

  std::size_t Take(std::size_t max, const std::function<void(const RawSample&)>& fn) override {
    constexpr std::size_t kChunk = 16;
    std::size_t taken = 0;
    char sender[24];
    while (taken < max) {
      void* samples[kChunk] = {};  // null pointers: Cyclone lends its own samples
      dds_sample_info_t infos[kChunk];
      const std::size_t want = std::min(kChunk, max - taken);
      const dds_return_t n =
          dds_take(reader_, samples, infos, want, static_cast<std::uint32_t>(want));
      if (n < 0) Fail("take failed", n);
      if (n == 0) break;
      // Returns the loan even when fn throws.
      struct Loan {
        dds_entity_t reader;
        void** samples;
        dds_return_t n;
        ~Loan() { dds_return_loan(reader, samples, n); }
      } loan{reader_, samples, n};
      for (dds_return_t i = 0; i < n; ++i) {
        if (!infos[i].valid_data) continue;
        const auto* env = static_cast<const softarm_wire_Envelope*>(samples[i]);
        RawSample s;
        s.sender = SenderId(infos[i].publication_handle, sender, sizeof sender);
        s.seq = env->seq;
        s.kind = env->kind ? std::string_view(env->kind) : std::string_view();
        s.payload = {env->payload._buffer, env->payload._length};
        fn(s);
      }
      taken += static_cast<std::size_t>(n);
    }
    return taken;
  }

  bool WaitForData(std::chrono::nanoseconds timeout) override {
    dds_attach_t triggered[2];
    const dds_return_t n = dds_waitset_wait(waitset_, triggered, 2, ToDuration(timeout));
    bool data = false;
    for (dds_return_t i = 0; i < n; ++i) {
      if (triggered[i] == 0) data = true;
    }
    bool was_woken = false;
    dds_take_guardcondition(guard_, &was_woken);
    return data;
  }

  void Wake() override { dds_set_guardcondition(guard_, true); }

  std::size_t MatchedWriters() const override {
    dds_subscription_matched_status_t st{};
    if (dds_get_subscription_matched_status(reader_, &st) < 0) return 0;
    return st.current_count;
  }

 private:
  void Cleanup() {
    if (waitset_ > 0) dds_delete(waitset_);
    if (guard_ > 0) dds_delete(guard_);
    if (reader_ > 0) dds_delete(reader_);  // also deletes the read condition
    if (topic_entity_ > 0) dds_delete(topic_entity_);
  }

  std::shared_ptr<Context> ctx_;
  Topic topic_;
  dds_entity_t topic_entity_ = 0;
  dds_entity_t reader_ = 0;
  // Sender ids by publication handle (SenderId); used by the draining thread only.
  std::map<dds_instance_handle_t, std::string> senders_;
  dds_entity_t waitset_ = 0;
  dds_entity_t readcond_ = 0;
  dds_entity_t guard_ = 0;
};

class CycloneParticipant final : public Participant {
 public:
  explicit CycloneParticipant(std::shared_ptr<Context> ctx) : ctx_(std::move(ctx)) {}
  Backend backend() const override { return Backend::kCycloneDds; }
  const TransportSettings& settings() const override { return ctx_->settings; }
  std::unique_ptr<RawWriter> CreateRawWriter(Topic topic) override {
    return std::make_unique<CycloneWriter>(ctx_, topic, QosFor(topic));
  }
  std::unique_ptr<RawReader> CreateRawReader(Topic topic) override {
    return std::make_unique<CycloneReader>(ctx_, topic, QosFor(topic));
  }

 private:
  std::shared_ptr<Context> ctx_;
};

// DDS Security as participant QoS properties (not the XML Security section), so that
// several participants of one process and domain may hold different identities. The
// plugins are loaded from sec.cyclone_plugin_dir by full path: Debian installs them
// outside the loader's search path.
dds_qos_t* SecurityQos(const SecurityFiles& sec) {
  dds_qos_t* qos = dds_create_qos();
  auto set = [&](const char* name, const std::string& value) {
    dds_qset_prop(qos, name, value.c_str());
  };
  auto file = [](const std::string& path) { return "file:" + path; };
  const std::string dir = sec.cyclone_plugin_dir.empty() ? "" : sec.cyclone_plugin_dir + "/";
  set("dds.sec.auth.library.path", dir + "libdds_security_auth.so");
  set("dds.sec.auth.library.init", "init_authentication");
  set("dds.sec.auth.library.finalize", "finalize_authentication");
  set("dds.sec.crypto.library.path", dir + "libdds_security_crypto.so");
  set("dds.sec.crypto.library.init", "init_crypto");
  set("dds.sec.crypto.library.finalize", "finalize_crypto");
  set("dds.sec.access.library.path", dir + "libdds_security_ac.so");
  set("dds.sec.access.library.init", "init_access_control");
  set("dds.sec.access.library.finalize", "finalize_access_control");
  set("dds.sec.auth.identity_ca", file(sec.identity_ca));
  set("dds.sec.auth.identity_certificate", file(sec.identity_certificate));
  set("dds.sec.auth.private_key", file(sec.private_key));
  set("dds.sec.access.permissions_ca", file(sec.permissions_ca));
  set("dds.sec.access.governance", file(sec.governance));
  set("dds.sec.access.permissions", file(sec.permissions));
  return qos;
}

}  // namespace

std::string CycloneConfig(const TransportSettings& settings) {
  std::string base;
  if (settings.vendor_config_file.empty()) {
    base = std::string(kEmbeddedCycloneConfig);
  } else {
    std::ifstream in(settings.vendor_config_file);
    if (!in) throw TransportError("cannot read " + settings.vendor_config_file);
    std::stringstream text;
    text << in.rdbuf();
    base = text.str();
  }
  // Cyclone merges configuration fragments in order: the run's network choices go
  // after (and override) the tuning file.
  std::ostringstream net;
  net << "<CycloneDDS><Domain id=\"any\"><General>";
  const std::string address = settings.loopback_only ? "127.0.0.1" : settings.interface_address;
  if (!address.empty()) {
    const bool numeric = address.find_first_not_of("0123456789.") == std::string::npos;
    net << "<Interfaces><NetworkInterface " << (numeric ? "address" : "name") << "=\"" << address
        << "\"/></Interfaces>";
  }
  const bool multicast = settings.multicast && !settings.loopback_only;
  net << "<AllowMulticast>" << (multicast ? "default" : "false") << "</AllowMulticast>";
  if (settings.max_message_bytes != 0) {
    // Datagrams within the path MTU: RTPS fragments and repairs them, instead of IP
    // fragmenting 64 KB datagrams of which one lost packet loses all.
    net << "<MaxMessageSize>" << settings.max_message_bytes << "B</MaxMessageSize>"
        << "<FragmentSize>" << settings.max_message_bytes - kRtpsFragmentOverheadBytes
        << "B</FragmentSize>";
  }
  net << "</General><Discovery><Peers>";
  if (settings.loopback_only) {
    net << "<Peer address=\"127.0.0.1\"/>";
  } else {
    for (const std::string& peer : settings.peers) net << "<Peer address=\"" << peer << "\"/>";
  }
  net << "</Peers></Discovery></Domain></CycloneDDS>";
  return base + "," + net.str();
}

std::unique_ptr<Participant> CreateCycloneParticipant(const TransportSettings& settings) {
  auto ctx = std::make_shared<Context>();
  ctx->settings = settings;
  ctx->domain_id = settings.domain_id;
  DomainRegistry::Get().Acquire(settings.domain_id, CycloneConfig(settings));
  ctx->domain_acquired = true;
  dds_qos_t* qos = nullptr;
  if (settings.security.enabled) qos = SecurityQos(settings.security);
  ctx->participant = dds_create_participant(settings.domain_id, qos, nullptr);
  if (qos != nullptr) dds_delete_qos(qos);
  if (ctx->participant < 0) {
    const dds_return_t rc = ctx->participant;
    ctx->participant = 0;
    Fail("cannot create participant on domain " + std::to_string(settings.domain_id) +
             (settings.security.enabled
                  ? " (DDS Security refused this identity, governance or permissions: "
                    "expired, wrong CA, bad signature or missing plugins? the Cyclone log "
                    "above says which)"
                  : ""),
         rc);
  }
  return std::make_unique<CycloneParticipant>(std::move(ctx));
}

}  // namespace softarm::transport::cyclonedds
