#include "libs/transport/inprocess/inprocess_participant.h"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <map>
#include <mutex>
#include <utility>
#include <vector>

namespace softarm::transport::inprocess {
namespace {

using Clock = std::chrono::steady_clock;

// One written envelope; readers share the payload copy.
struct Sample {
  // Shared with the writer: a queued sample keeps its sender id after the writer is gone.
  std::shared_ptr<const std::string> sender;
  std::uint64_t seq = 0;
  std::string kind;
  std::shared_ptr<const std::vector<std::uint8_t>> payload;
};

struct ReaderState {
  TopicQos qos;
  std::deque<Sample> samples;
  bool woken = false;
  std::condition_variable data_cv;
  bool Full() const {
    return qos.history == History::kKeepAll &&
           samples.size() >= static_cast<std::size_t>(std::max(qos.depth, 1));
  }
};

struct WriterState {
  std::shared_ptr<const std::string> id;
  TopicQos qos;
  std::deque<Sample> retained;  // transient-local history for late joiners
};

// All endpoints of one run-qualified topic in one domain. Everything under mu.
struct Bus {
  std::mutex mu;
  std::condition_variable room_cv;  // a keep-all reader made room
  std::vector<ReaderState*> readers;
  std::vector<WriterState*> writers;

  void Deliver(ReaderState& r, const Sample& s) {
    if (r.qos.history == History::kKeepAll) {
      if (r.Full()) return;  // best-effort keep-all reader: dropped, like DDS
      r.samples.push_back(s);
    } else {
      r.samples.push_back(s);
      while (r.samples.size() > static_cast<std::size_t>(std::max(r.qos.depth, 1))) {
        r.samples.pop_front();
      }
    }
    r.data_cv.notify_all();
  }
};

// Process-wide topics, found by (domain, qualified topic name); a topic lives while an
// endpoint holds it.
class Registry {
 public:
  static Registry& Get() {
    static Registry* registry = new Registry();  // never destroyed: used at exit
    return *registry;
  }
  std::shared_ptr<Bus> Find(std::uint32_t domain, const std::string& name) {
    std::lock_guard lock(mu_);
    std::weak_ptr<Bus>& slot = buses_[{domain, name}];
    std::shared_ptr<Bus> bus = slot.lock();
    if (!bus) {
      bus = std::make_shared<Bus>();
      slot = bus;
    }
    // Forget topics nobody holds any more (bounded growth in long test runs).
    for (auto it = buses_.begin(); it != buses_.end();) {
      it = it->second.expired() ? buses_.erase(it) : std::next(it);
    }
    return bus;
  }

 private:
  std::mutex mu_;
  std::map<std::pair<std::uint32_t, std::string>, std::weak_ptr<Bus>> buses_;
};

std::shared_ptr<const std::string> NextSenderId() {
  static std::atomic<std::uint64_t> next{1};
  char id[24];
  std::snprintf(id, sizeof id, "i%016llx", static_cast<unsigned long long>(next.fetch_add(1)));
  return std::make_shared<const std::string>(id);
}

class InProcessWriter final : public RawWriter {
 public:
  InProcessWriter(std::shared_ptr<Bus> bus, Topic topic, const TopicQos& qos)
      : bus_(std::move(bus)), topic_(topic) {
    state_.id = NextSenderId();
    state_.qos = qos;
    std::lock_guard lock(bus_->mu);
    bus_->writers.push_back(&state_);
  }
  ~InProcessWriter() override {
    std::lock_guard lock(bus_->mu);
    std::erase(bus_->writers, &state_);
  }

  Topic topic() const override { return topic_; }

  bool Write(std::uint64_t seq, std::string_view kind,
             std::span<const std::uint8_t> payload) override {
    Sample s;
    s.sender = state_.id;
    s.seq = seq;
    s.kind = std::string(kind);
    s.payload = std::make_shared<const std::vector<std::uint8_t>>(payload.begin(), payload.end());
    std::unique_lock lock(bus_->mu);
    if (state_.qos.reliability == Reliability::kReliable) {
      // Back-pressure: a reliable sample is never dropped, so wait for room in every
      // keep-all reader (the others overwrite their oldest sample).
      const auto deadline = Clock::now() + state_.qos.max_blocking;
      const auto room = [this] {
        return std::none_of(bus_->readers.begin(), bus_->readers.end(),
                            [](const ReaderState* r) { return r->Full(); });
      };
      if (!bus_->room_cv.wait_until(lock, deadline, room)) return false;
    }
    for (ReaderState* r : bus_->readers) bus_->Deliver(*r, s);
    if (state_.qos.durability == Durability::kTransientLocal) {
      state_.retained.push_back(std::move(s));
      while (state_.retained.size() >
             static_cast<std::size_t>(std::max(state_.qos.writer_depth, 1))) {
        state_.retained.pop_front();
      }
    }
    return true;
  }

  std::size_t MatchedReaders() const override {
    std::lock_guard lock(bus_->mu);
    return bus_->readers.size();
  }

  bool WaitForAcknowledgments(std::chrono::milliseconds) override { return true; }

 private:
  std::shared_ptr<Bus> bus_;
  Topic topic_;
  WriterState state_;
};

class InProcessReader final : public RawReader {
 public:
  InProcessReader(std::shared_ptr<Bus> bus, Topic topic, const TopicQos& qos)
      : bus_(std::move(bus)), topic_(topic) {
    state_.qos = qos;
    std::lock_guard lock(bus_->mu);
    if (qos.durability == Durability::kTransientLocal) {
      for (const WriterState* w : bus_->writers) {
        for (const Sample& s : w->retained) bus_->Deliver(state_, s);
      }
    }
    bus_->readers.push_back(&state_);
  }
  ~InProcessReader() override {
    std::lock_guard lock(bus_->mu);
    std::erase(bus_->readers, &state_);
    bus_->room_cv.notify_all();  // a writer may have waited for this reader's room
  }

  Topic topic() const override { return topic_; }

  std::size_t Take(std::size_t max, const std::function<void(const RawSample&)>& fn) override {
    std::vector<Sample> taken;
    {
      std::lock_guard lock(bus_->mu);
      while (taken.size() < max && !state_.samples.empty()) {
        taken.push_back(std::move(state_.samples.front()));
        state_.samples.pop_front();
      }
      if (!taken.empty()) bus_->room_cv.notify_all();
    }
    // The callback runs without the lock: it may publish on the same topic.
    for (const Sample& s : taken) {
      RawSample raw;
      raw.sender = *s.sender;
      raw.seq = s.seq;
      raw.kind = s.kind;
      raw.payload = {s.payload->data(), s.payload->size()};
      fn(raw);
    }
    return taken.size();
  }

  bool WaitForData(std::chrono::nanoseconds timeout) override {
    std::unique_lock lock(bus_->mu);
    state_.data_cv.wait_for(lock, timeout,
                            [this] { return !state_.samples.empty() || state_.woken; });
    state_.woken = false;
    return !state_.samples.empty();
  }

  void Wake() override {
    std::lock_guard lock(bus_->mu);
    state_.woken = true;
    state_.data_cv.notify_all();
  }

  std::size_t MatchedWriters() const override {
    std::lock_guard lock(bus_->mu);
    return bus_->writers.size();
  }

 private:
  std::shared_ptr<Bus> bus_;
  Topic topic_;
  ReaderState state_;
};

class InProcessParticipant final : public Participant {
 public:
  explicit InProcessParticipant(const TransportSettings& settings) : settings_(settings) {}
  Backend backend() const override { return Backend::kInProcess; }
  const TransportSettings& settings() const override { return settings_; }
  std::unique_ptr<RawWriter> CreateRawWriter(Topic topic) override {
    return std::make_unique<InProcessWriter>(BusFor(topic), topic, QosFor(topic));
  }
  std::unique_ptr<RawReader> CreateRawReader(Topic topic) override {
    return std::make_unique<InProcessReader>(BusFor(topic), topic, QosFor(topic));
  }

 private:
  std::shared_ptr<Bus> BusFor(Topic topic) const {
    return Registry::Get().Find(settings_.domain_id, QualifiedTopicName(settings_.run_id, topic));
  }

  TransportSettings settings_;
};

}  // namespace

std::unique_ptr<Participant> CreateInProcessParticipant(const TransportSettings& settings) {
  return std::make_unique<InProcessParticipant>(settings);
}

}  // namespace softarm::transport::inprocess
