// The one validation of a received message, end to end without DDS: a Subscriber over
// an in-memory reader refuses every bad sample with its reason, counts it per sender
// and logs a line that names the problem, and delivers only the good ones.
#include <gtest/gtest.h>
#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "libs/transport/pubsub.h"
#include "libs/wire/limits.h"
#include "libs/wire/sample_messages.h"
#include "libs/wire/verdict.h"

namespace softarm::transport {
namespace {

using wire::RejectReason;

struct QueuedSample {
  std::string sender;
  std::uint64_t seq;
  std::string kind;
  std::string payload;
};
using Queue = std::deque<QueuedSample>;

class QueueReader : public RawReader {
 public:
  QueueReader(Topic topic, std::shared_ptr<Queue> queue) : topic_(topic), queue_(queue) {}
  Topic topic() const override { return topic_; }
  std::size_t Take(std::size_t max, const std::function<void(const RawSample&)>& fn) override {
    std::size_t n = 0;
    for (; n < max && !queue_->empty(); ++n) {
      const QueuedSample s = std::move(queue_->front());
      queue_->pop_front();
      fn(RawSample{s.sender,
                   s.seq,
                   s.kind,
                   {reinterpret_cast<const std::uint8_t*>(s.payload.data()), s.payload.size()}});
    }
    return n;
  }
  bool WaitForData(std::chrono::nanoseconds) override { return !queue_->empty(); }
  void Wake() override {}
  std::size_t MatchedWriters() const override { return 1; }

 private:
  const Topic topic_;
  std::shared_ptr<Queue> queue_;
};

class QueueParticipant : public Participant {
 public:
  explicit QueueParticipant(TransportSettings settings) : settings_(std::move(settings)) {}
  Backend backend() const override { return settings_.backend; }
  const TransportSettings& settings() const override { return settings_; }
  std::unique_ptr<RawWriter> CreateRawWriter(Topic) override {
    throw TransportError("QueueParticipant has no writers");
  }
  std::unique_ptr<RawReader> CreateRawReader(Topic topic) override {
    return std::make_unique<QueueReader>(topic, queue);
  }
  std::shared_ptr<Queue> queue = std::make_shared<Queue>();

 private:
  TransportSettings settings_;
};

constexpr std::size_t kCeiling = 64 * 1024;

TEST(BoundaryTest, EveryBadSampleIsRejectedCountedAndNamed) {
  auto log = std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(64);
  spdlog::default_logger()->sinks().push_back(log);

  TransportSettings settings;
  settings.max_payload_bytes[static_cast<std::size_t>(Topic::kTransitions)] = kCeiling;
  QueueParticipant participant(settings);
  Subscriber<proto::TransitionBatch> sub(participant);

  const std::string kind = "softarm.proto.TransitionBatch";
  const auto good = wire::SampleTransitionBatch("w", 1, 10);
  std::uint64_t seq = 0;
  auto push = [&](const proto::TransitionBatch& b, std::string k = "") {
    participant.queue->push_back({"writer-a", ++seq, k.empty() ? kind : k, b.SerializeAsString()});
  };
  auto mutated = [&](auto&& f) {
    auto b = good;
    f(b);
    return b;
  };
  push(good);
  push(wire::SampleTransitionBatch("w", 2, 4000));  // > kCeiling bytes
  participant.queue->push_back({"writer-a", ++seq, kind, "\xff\xff\xff garbage"});
  push(mutated([](auto& b) { b.set_schema_version(2); }));
  push(mutated([](auto& b) { b.set_obs_dim(b.obs_dim() + 1); }));
  push(mutated([](auto& b) { b.set_reward(3, std::nanf("")); }));
  push(mutated([](auto& b) { b.mutable_horizon()->assign(b.count(), '\0'); }));
  push(good, "softarm.proto.Metrics");
  participant.queue->push_back({"writer-a", seq, kind, good.SerializeAsString()});  // dup
  push(good);

  const std::vector<proto::TransitionBatch> got = sub.Take();
  EXPECT_EQ(got.size(), 2u);
  const RejectStats stats = sub.Stats();
  EXPECT_EQ(stats.accepted, 2u);
  for (RejectReason r :
       {RejectReason::kOversized, RejectReason::kUnparsable, RejectReason::kBadSchemaVersion,
        RejectReason::kBadShape, RejectReason::kNonFinite, RejectReason::kOutOfBounds,
        RejectReason::kWrongKind, RejectReason::kDuplicate}) {
    EXPECT_EQ(stats.rejected_for(r), 1u) << wire::RejectReasonName(r);
  }
  ASSERT_EQ(stats.senders.size(), 1u);
  EXPECT_EQ(stats.senders[0].rejected[static_cast<std::size_t>(RejectReason::kNonFinite)], 1u);

  std::string lines;
  for (const std::string& line : log->last_formatted()) lines += line;
  for (const char* expected : {"oversized (", "unparsable (protobuf parse failed)",
                               "bad_schema_version (schema_version 2, expected 1)",
                               "bad_shape (obs has 120 values, expected 130)",
                               "non_finite (non-finite value in a transition)",
                               "out_of_bounds (horizon byte 0 (must be 1..255))",
                               "wrong_kind (kind 'softarm.proto.Metrics')", "duplicate (seq 8)"}) {
    EXPECT_NE(lines.find(expected), std::string::npos) << expected << "\nin:\n" << lines;
  }
  spdlog::default_logger()->sinks().pop_back();
}

TEST(BoundaryTest, ConfiguredLimitsReachTheValidator) {
  TransportSettings settings;
  settings.limits.max_batch_count = 5;
  QueueParticipant participant(settings);
  Subscriber<proto::TransitionBatch> sub(participant);
  participant.queue->push_back({"w", 1, "softarm.proto.TransitionBatch",
                                wire::SampleTransitionBatch("w", 1, 6).SerializeAsString()});
  EXPECT_TRUE(sub.Take().empty());
  EXPECT_EQ(sub.Stats().rejected_for(RejectReason::kBadShape), 1u);
}

}  // namespace
}  // namespace softarm::transport
