// The backend-parameterised suite: every test runs on Fast DDS and on Cyclone DDS, with
// all entities in this process on 127.0.0.1, and on the in-process backend (the same
// semantics without a network).
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <thread>
#include <vector>

#include "libs/transport/pubsub.h"
#include "libs/transport/request_reply.h"
#include "libs/wire/limits.h"
#include "libs/wire/sample_messages.h"
#include "libs/wire/verdict.h"
#include "tests/transport/test_support.h"

namespace softarm::transport {
namespace {

using namespace std::chrono_literals;
using google::protobuf::util::MessageDifferencer;
using testing::LoopbackSettings;
// The messages, versions and reject reasons are libs/wire's.
using wire::kSchemaVersion;
using wire::RejectReason;
using wire::RejectReasonName;
using wire::SampleActorWeights;
using wire::SampleEvaluationReport;
using wire::SampleMetrics;
using wire::SampleTransitionBatch;

class TransportTest : public ::testing::TestWithParam<Backend> {
 protected:
  TransportSettings Settings(const std::string& suffix = "") {
    return LoopbackSettings(GetParam(), suffix);
  }
};

// Publishes `msg` until one copy arrives (best-effort topics may drop the first while
// matching settles) and returns what arrived.
template <class Msg>
std::optional<Msg> RoundTrip(Participant& a, Participant& b, const Msg& msg) {
  Publisher<Msg> pub(a);
  Subscriber<Msg> sub(b);
  EXPECT_TRUE(pub.WaitForMatched(1, 10s));
  EXPECT_TRUE(sub.WaitForMatched(1, 10s));
  for (int attempt = 0; attempt < 20; ++attempt) {
    EXPECT_TRUE(pub.Publish(msg));
    if (auto got = sub.WaitFor(500ms)) return got;
  }
  return std::nullopt;
}

TEST_P(TransportTest, EveryTopicRoundTrips) {
  auto a = CreateParticipant(Settings());
  auto b = CreateParticipant(Settings());
  {
    auto batch = SampleTransitionBatch("worker-1", 1, 50);
    auto got = RoundTrip(*a, *b, batch);
    ASSERT_TRUE(got.has_value());
    EXPECT_TRUE(MessageDifferencer::Equals(*got, batch));
  }
  {
    auto weights = SampleActorWeights(3, 20000);
    auto got = RoundTrip(*a, *b, weights);
    ASSERT_TRUE(got.has_value());
    EXPECT_TRUE(MessageDifferencer::Equals(*got, weights));
  }
  {
    auto metrics = SampleMetrics("worker-1", 1);
    auto got = RoundTrip(*a, *b, metrics);
    ASSERT_TRUE(got.has_value());
    EXPECT_TRUE(MessageDifferencer::Equals(*got, metrics));
  }
  {
    auto report = SampleEvaluationReport(4);
    auto got = RoundTrip(*a, *b, report);
    ASSERT_TRUE(got.has_value());
    EXPECT_TRUE(MessageDifferencer::Equals(*got, report));
  }
  {
    proto::PolicyRequest request;
    request.set_schema_version(kSchemaVersion);
    request.set_request_id(9);
    request.set_client_id("pull");
    auto got = RoundTrip(*a, *b, request);
    ASSERT_TRUE(got.has_value());
    EXPECT_TRUE(MessageDifferencer::Equals(*got, request));
  }
  {
    proto::PolicyReply reply;
    reply.set_schema_version(kSchemaVersion);
    reply.set_request_id(9);
    reply.set_client_id("pull");
    reply.set_found(true);
    *reply.mutable_policy() = SampleActorWeights(5, 2u << 20);  // 2 MB through the reply
    *reply.mutable_report() = SampleEvaluationReport(5);
    auto got = RoundTrip(*a, *b, reply);
    ASSERT_TRUE(got.has_value());
    EXPECT_TRUE(MessageDifferencer::Equals(*got, reply));
  }
}

TEST_P(TransportTest, LateJoinerGetsLatestWeightsOnly) {
  auto a = CreateParticipant(Settings());
  Publisher<proto::ActorWeights> pub(*a);
  for (std::uint64_t v = 1; v <= 3; ++v) ASSERT_TRUE(pub.Publish(SampleActorWeights(v, 2u << 20)));
  auto b = CreateParticipant(Settings());
  Subscriber<proto::ActorWeights> sub(*b);
  auto got = sub.WaitFor(10s);
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->version(), 3u);
  EXPECT_TRUE(MessageDifferencer::Equals(*got, SampleActorWeights(3, 2u << 20)));
  EXPECT_FALSE(sub.WaitFor(300ms).has_value()) << "keep-last 1 must not replay old weights";
}

TEST_P(TransportTest, TransitionsSentBeforeTheLearnerJoinedArrive) {
  auto a = CreateParticipant(Settings());
  Publisher<proto::TransitionBatch> pub(*a);
  for (int seq = 1; seq <= 10; ++seq) {
    ASSERT_TRUE(pub.Publish(SampleTransitionBatch("w", seq, 20)));
  }
  auto b = CreateParticipant(Settings());
  Subscriber<proto::TransitionBatch> sub(*b);
  for (std::uint64_t seq = 1; seq <= 10; ++seq) {
    auto got = sub.WaitFor(10s);
    ASSERT_TRUE(got.has_value()) << "batch " << seq;
    EXPECT_EQ(got->seq(), seq);
  }
}

TEST_P(TransportTest, BurstOfTwentyThousandTransitionsLosesNothing) {
  auto a = CreateParticipant(Settings());
  auto b = CreateParticipant(Settings());
  constexpr int kBatches = 200;
  constexpr std::uint32_t kPerBatch = 100;
  std::atomic<std::uint64_t> received{0};
  std::atomic<std::uint64_t> next_seq{1};
  std::atomic<int> out_of_order{0};
  Subscriber<proto::TransitionBatch> sub(*b,
                                         [&](proto::TransitionBatch&& batch, const SampleMeta&) {
                                           if (batch.seq() != next_seq.load()) ++out_of_order;
                                           next_seq = batch.seq() + 1;
                                           // A slow learner for the first batches, so the writer
                                           // must feel back-pressure.
                                           if (batch.seq() < 40) std::this_thread::sleep_for(2ms);
                                           received += batch.count();
                                         });
  Publisher<proto::TransitionBatch> pub(*a);
  ASSERT_TRUE(pub.WaitForMatched(1, 10s));
  ASSERT_TRUE(sub.WaitForMatched(1, 10s));
  std::vector<proto::TransitionBatch> pool;
  for (int i = 0; i < 4; ++i) pool.push_back(SampleTransitionBatch("w", i + 1, kPerBatch));
  for (int seq = 1; seq <= kBatches; ++seq) {
    auto& batch = pool[seq % 4];
    batch.set_seq(seq);
    const auto t0 = std::chrono::steady_clock::now();
    const bool ok = pub.Publish(batch);
    ASSERT_TRUE(ok) << "publish timed out at batch " << seq << " after "
                    << std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()
                    << " s with " << received.load() << " transitions received";
  }
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (received < kBatches * kPerBatch && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(10ms);
  }
  EXPECT_EQ(received.load(), std::uint64_t{kBatches} * kPerBatch);
  EXPECT_EQ(out_of_order.load(), 0);
  const RejectStats stats = sub.Stats();
  EXPECT_EQ(stats.accepted, static_cast<std::uint64_t>(kBatches));
  EXPECT_EQ(stats.gaps, 0u);
  EXPECT_EQ(stats.rejected_total(), 0u);
}

TEST_P(TransportTest, RequestReplyCorrelatesConcurrentClients) {
  auto server_participant = CreateParticipant(Settings());
  std::atomic<int> handled{0};
  PolicyServer server(*server_participant, [&](const proto::PolicyRequest& request) {
    ++handled;
    proto::PolicyReply reply;
    reply.set_found(true);
    *reply.mutable_policy() = SampleActorWeights(request.request_id(), 50000);
    reply.mutable_policy()->set_learner_id(request.client_id());  // echo for the check
    *reply.mutable_report() = SampleEvaluationReport(request.request_id());
    return reply;
  });
  auto client_participant = CreateParticipant(Settings());
  PolicyClient alice(*client_participant, "alice");
  PolicyClient bob(*client_participant, "bob");
  auto run = [](PolicyClient& client, int calls, std::atomic<int>& ok) {
    for (int i = 0; i < calls; ++i) {
      auto reply = client.Call(proto::PolicyRequest(), 10s);
      if (reply && reply->client_id() == client.client_id() &&
          reply->request_id() == static_cast<std::uint64_t>(i + 1) &&
          reply->policy().learner_id() == client.client_id() &&
          reply->policy().version() == reply->request_id()) {
        ++ok;
      }
    }
  };
  std::atomic<int> alice_ok{0};
  std::atomic<int> bob_ok{0};
  std::thread t1([&] { run(alice, 5, alice_ok); });
  std::thread t2([&] { run(bob, 5, bob_ok); });
  t1.join();
  t2.join();
  EXPECT_EQ(alice_ok.load(), 5);
  EXPECT_EQ(bob_ok.load(), 5);
  EXPECT_GE(handled.load(), 10);
}

TEST_P(TransportTest, RequestWithoutServerTimesOut) {
  auto p = CreateParticipant(Settings());
  PolicyClient client(*p, "lonely");
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_FALSE(client.Call(proto::PolicyRequest(), 300ms).has_value());
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 3s);
}

// Puts hand-made envelopes on the transitions topic and checks each reject reason.
TEST_P(TransportTest, EveryRejectReasonIsCountedAndDropped) {
  TransportSettings sub_settings = Settings();
  sub_settings.max_payload_bytes[static_cast<std::size_t>(Topic::kTransitions)] = 64 * 1024;
  auto a = CreateParticipant(Settings());
  auto b = CreateParticipant(sub_settings);
  auto raw = a->CreateRawWriter(Topic::kTransitions);
  Subscriber<proto::TransitionBatch> sub(*b);
  ASSERT_TRUE(raw->WaitForMatched(1, 10s));
  ASSERT_TRUE(sub.WaitForMatched(1, 10s));
  const std::string kind(KindOf(Topic::kTransitions));
  auto send = [&](std::uint64_t seq, const std::string& bytes, const std::string& k) {
    ASSERT_TRUE(
        raw->Write(seq, k, {reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()}));
  };
  auto good = SampleTransitionBatch("w", 1, 10);
  auto mutated = [&](auto change) {
    proto::TransitionBatch b2 = good;
    change(b2);
    return b2.SerializeAsString();
  };
  send(1, good.SerializeAsString(), kind);
  send(2, std::string(100 * 1024, 'x'), kind);                              // oversized
  send(3, std::string("\xff\xff\xff\xff", 4), kind);                        // unparsable
  send(4, mutated([](auto& m) { m.set_schema_version(2); }), kind);         // schema
  send(5, mutated([](auto& m) { m.mutable_obs()->RemoveLast(); }), kind);   // shape
  send(6, mutated([](auto& m) { m.set_reward(0, std::nanf("")); }), kind);  // non-finite
  send(7, mutated([](auto& m) { m.set_action(0, 1.5f); }), kind);           // bounds
  send(7, good.SerializeAsString(), kind);                                  // duplicate
  send(8, good.SerializeAsString(), std::string(KindOf(Topic::kMetrics)));  // wrong kind
  send(10, good.SerializeAsString(), kind);                                 // gap of 1
  std::vector<proto::TransitionBatch> accepted;
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  RejectStats stats;
  while (std::chrono::steady_clock::now() < deadline) {
    for (auto& m : sub.Take()) accepted.push_back(std::move(m));
    stats = sub.Stats();
    if (stats.accepted + stats.rejected_total() >= 10) break;
    std::this_thread::sleep_for(10ms);
  }
  EXPECT_EQ(accepted.size(), 2u);
  EXPECT_EQ(stats.accepted, 2u);
  for (RejectReason r :
       {RejectReason::kOversized, RejectReason::kUnparsable, RejectReason::kBadSchemaVersion,
        RejectReason::kBadShape, RejectReason::kNonFinite, RejectReason::kOutOfBounds,
        RejectReason::kDuplicate, RejectReason::kWrongKind}) {
    EXPECT_EQ(stats.rejected_for(r), 1u) << RejectReasonName(r);
  }
  EXPECT_EQ(stats.gaps, 1u);
  EXPECT_EQ(stats.missing, 1u);
  ASSERT_EQ(stats.senders.size(), 1u);
  EXPECT_EQ(stats.senders[0].accepted, 2u);
  std::uint64_t sender_rejected = 0;
  for (auto r : stats.senders[0].rejected) sender_rejected += r;
  EXPECT_EQ(sender_rejected, 8u);

  proto::Metrics metrics;
  AppendRejectCounters(stats, "learner", &metrics);
  bool found = false;
  for (const auto& c : metrics.counters()) {
    if (c.name() == "learner.transitions.rejected.duplicate") found = c.value() == 1;
  }
  EXPECT_TRUE(found);
}

TEST_P(TransportTest, BadWeightsShapeAndThrowingCallbackAreContained) {
  auto a = CreateParticipant(Settings());
  auto b = CreateParticipant(Settings());
  std::atomic<int> calls{0};
  Subscriber<proto::ActorWeights> sub(*b, [&](proto::ActorWeights&&, const SampleMeta&) {
    ++calls;
    throw std::runtime_error("user bug");
  });
  auto raw = a->CreateRawWriter(Topic::kWeights);
  ASSERT_TRUE(raw->WaitForMatched(1, 10s));
  ASSERT_TRUE(sub.WaitForMatched(1, 10s));
  auto w = SampleActorWeights(1, 10000);
  w.mutable_actor()->mutable_layers(1)->set_inputs(7);  // breaks layer chaining
  std::string bytes = w.SerializeAsString();
  const std::string kind(KindOf(Topic::kWeights));
  ASSERT_TRUE(
      raw->Write(1, kind, {reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()}));
  // Keep-last 1: the next sample would replace this one if it were not taken yet.
  auto wait_rejected = [&](std::uint64_t n) {
    const auto deadline = std::chrono::steady_clock::now() + 10s;
    while (sub.Stats().rejected_total() < n && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(5ms);
    }
  };
  wait_rejected(1);
  bytes = SampleActorWeights(2, 10000).SerializeAsString();
  ASSERT_TRUE(
      raw->Write(2, kind, {reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()}));
  wait_rejected(2);
  const RejectStats stats = sub.Stats();
  EXPECT_EQ(stats.rejected_for(RejectReason::kBadShape), 1u);
  EXPECT_EQ(stats.rejected_for(RejectReason::kCallbackError), 1u);
  EXPECT_EQ(calls.load(), 1);
  EXPECT_THROW(sub.Take(), TransportError);  // the dispatch thread owns the reader
}

TEST_P(TransportTest, DifferentRunIdsDoNotMix) {
  auto run_a = CreateParticipant(Settings("_a"));
  auto run_b = CreateParticipant(Settings("_b"));
  auto run_a2 = CreateParticipant(Settings("_a"));
  Publisher<proto::EvaluationReport> pub(*run_a);
  Subscriber<proto::EvaluationReport> same_run(*run_a2);
  Subscriber<proto::EvaluationReport> other_run(*run_b);
  ASSERT_TRUE(pub.WaitForMatched(1, 10s));
  ASSERT_TRUE(pub.Publish(SampleEvaluationReport(1)));
  EXPECT_TRUE(same_run.WaitFor(10s).has_value());
  EXPECT_FALSE(other_run.WaitFor(500ms).has_value());
  EXPECT_EQ(other_run.MatchedWriters(), 0u);
  EXPECT_EQ(pub.MatchedReaders(), 1u);
}

TEST_P(TransportTest, ShutdownWithPendingSamplesInAnyOrder) {
  auto a = CreateParticipant(Settings());
  auto b = CreateParticipant(Settings());
  auto pub = std::make_unique<Publisher<proto::TransitionBatch>>(*a);
  auto sub = std::make_unique<Subscriber<proto::TransitionBatch>>(
      *b, [](proto::TransitionBatch&&, const SampleMeta&) { std::this_thread::sleep_for(5ms); });
  auto polled = std::make_unique<Subscriber<proto::TransitionBatch>>(*b);  // never drained
  ASSERT_TRUE(pub->WaitForMatched(2, 10s));
  auto batch = SampleTransitionBatch("w", 1, 100);
  for (int i = 1; i <= 20; ++i) {
    batch.set_seq(i);
    pub->Publish(batch);
  }
  // Participants first, then the subscriber mid-stream, then the publisher.
  a.reset();
  b.reset();
  sub.reset();
  polled.reset();
  pub.reset();
  SUCCEED();
}

// The explicit-interface / unicast-peer path (what a multi-host run without multicast
// uses), pointed at loopback so the test stays on this host.
TEST_P(TransportTest, InterfaceAndPeerSettingsWork) {
  TransportSettings s = Settings();
  s.loopback_only = false;
  s.interface_address = "127.0.0.1";
  s.multicast = false;
  s.peers = {"127.0.0.1"};
  auto a = CreateParticipant(s);
  auto b = CreateParticipant(s);
  auto got = RoundTrip(*a, *b, SampleEvaluationReport(2));
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->policy_version(), 2u);
}

// The shipped tuning files load as run-time replacements of the embedded copies.
TEST_P(TransportTest, ShippedVendorConfigFileLoads) {
  TransportSettings s = Settings();
  s.vendor_config_file = std::string(SOFTARM_SOURCE_DIR) + "/deploy/dds/" +
                         (GetParam() == Backend::kFastDds ? "fastdds.xml" : "cyclonedds.xml");
  auto a = CreateParticipant(s);
  auto b = CreateParticipant(s);
  auto got = RoundTrip(*a, *b, SampleMetrics("cfg", 1));
  EXPECT_TRUE(got.has_value());
}

TEST_P(TransportTest, BadSettingsFailClearly) {
  TransportSettings s = Settings();
  s.run_id = "bad run!";
  EXPECT_THROW(CreateParticipant(s), TransportError);
  s.run_id = "run-1";  // Cyclone refuses '-' in topic names; refused up front for both
  EXPECT_THROW(CreateParticipant(s), TransportError);
  s = Settings();
  s.domain_id = 300;
  EXPECT_THROW(CreateParticipant(s), TransportError);
  s = Settings();
  s.peers = {"not-an-address"};
  EXPECT_THROW(CreateParticipant(s), TransportError);
  if (GetParam() == Backend::kInProcess) return;  // reads no vendor file
  s = Settings();
  s.vendor_config_file = "/nonexistent/dds.xml";
  EXPECT_THROW(CreateParticipant(s), TransportError);
}

INSTANTIATE_TEST_SUITE_P(Backends, TransportTest,
                         ::testing::Values(Backend::kFastDds, Backend::kCycloneDds,
                                           Backend::kInProcess),
                         [](const ::testing::TestParamInfo<Backend>& info) {
                           return std::string(BackendName(info.param));
                         });

TEST(BackendTest, ParsesFlagSpelling) {
  EXPECT_EQ(ParseBackend("fastdds"), Backend::kFastDds);
  EXPECT_EQ(ParseBackend("cyclonedds"), Backend::kCycloneDds);
  EXPECT_EQ(ParseBackend("inprocess"), Backend::kInProcess);
  EXPECT_EQ(BackendName(Backend::kInProcess), "inprocess");
  EXPECT_FALSE(ParseBackend("opendds").has_value());
  EXPECT_EQ(BackendName(Backend::kFastDds), "fastdds");
  EXPECT_EQ(QualifiedTopicName("run1", Topic::kWeights), "softarm_run1_weights");
  EXPECT_EQ(ParseTopic("eval_reports"), Topic::kEvalReports);
}

}  // namespace
}  // namespace softarm::transport
