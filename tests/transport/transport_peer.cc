// transport_peer: one side of a cross-process, cross-vendor check (spawned by
// interop_test). Publishes or subscribes one topic with the given backend on loopback
// and verifies content exactly (libs/wire/sample_messages.h).
//
//   transport_peer --dds fastdds|cyclonedds --role pub|sub|server|client|bench
//                  --topic transitions|weights|metrics|eval_reports|policy
//                  --domain N --run-id ID [--count N] [--bytes N] [--timeout-ms N]
//
// pub: waits for a reader, sends --count messages (weights: ~--bytes each), then stays
// until the reader leaves or the timeout. sub: exits 0 once it received and verified the
// expected messages (weights: the last version only, transient-local keep-last 1).
// server/client: policy request/reply; the client checks --count replies.
// bench: runs RunTransportBenchmark (what `softarm bench transport` runs) for --seconds.
// Exit status: 0 ok, 1 verification failed or timed out, 2 usage error.
#include <google/protobuf/util/message_differencer.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <csignal>
#include <iostream>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "libs/transport/benchmark.h"
#include "libs/transport/pubsub.h"
#include "libs/transport/request_reply.h"
#include "libs/wire/limits.h"
#include "libs/wire/sample_messages.h"

namespace softarm::transport {
namespace {

using namespace std::chrono_literals;
using google::protobuf::util::MessageDifferencer;
using Clock = std::chrono::steady_clock;
// The messages and versions are libs/wire's.
using wire::kSchemaVersion;
using wire::SampleActorWeights;
using wire::SampleEvaluationReport;
using wire::SampleMetrics;
using wire::SampleTransitionBatch;

// Set by SIGTERM: the test stops a publisher this way once its subscriber is done
// (Fast DDS notices a Cyclone reader's departure only when its lease expires, ~10 s).
std::atomic<bool> g_stop{false};
extern "C" void OnSigterm(int) { g_stop = true; }

struct Options {
  std::string role;
  std::string topic;
  std::uint64_t count = 1;
  std::size_t bytes = 2u << 20;
  std::chrono::milliseconds timeout{20000};
};

template <class Msg, class Make>
int Pub(Participant& p, const Options& o, Make make) {
  Publisher<Msg> pub(p);
  if (!pub.WaitForMatched(1, o.timeout)) {
    std::cerr << "pub: no reader\n";
    return 1;
  }
  const auto deadline = Clock::now() + o.timeout;
  const bool best_effort =
      DefaultQos(Publisher<Msg>::kTopic).reliability == Reliability::kBestEffort;
  // Best-effort metrics are re-sent until the reader leaves: any one copy may be lost.
  do {
    for (std::uint64_t i = 1; i <= o.count; ++i) {
      if (!pub.Publish(make(i))) {
        std::cerr << "pub: publish timed out\n";
        return 1;
      }
    }
    if (best_effort) std::this_thread::sleep_for(50ms);
  } while (best_effort && !g_stop && pub.MatchedReaders() > 0 && Clock::now() < deadline);
  while (!g_stop && pub.MatchedReaders() > 0 && Clock::now() < deadline) {
    std::this_thread::sleep_for(20ms);
  }
  return 0;
}

// sequential: every message 1..count must arrive in order (reliable topics). Otherwise
// any of them may be missed (keep-last 1 weights, best-effort metrics), but each one
// received must be one of them and the last one must come.
template <class Msg, class Make>
int Sub(Participant& p, const Options& o, Make make, bool sequential) {
  Subscriber<Msg> sub(p);
  const auto deadline = Clock::now() + o.timeout;
  std::uint64_t next = 1;
  bool done = false;
  while (!done && Clock::now() < deadline) {
    auto got =
        sub.WaitFor(std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()));
    if (!got) break;
    if (sequential) {
      if (!MessageDifferencer::Equals(*got, make(next))) {
        std::uint64_t which = 0;
        for (std::uint64_t i = 1; i <= o.count && which == 0; ++i) {
          if (MessageDifferencer::Equals(*got, make(i))) which = i;
        }
        const RejectStats st = sub.Stats();
        std::cerr << "sub: content mismatch at " << next << ": got message " << which << " (gaps "
                  << st.gaps << ", missing " << st.missing << ", rejected " << st.rejected_total()
                  << ")\n";
        return 1;
      }
      done = ++next > o.count;
      continue;
    }
    std::uint64_t which = 0;
    for (std::uint64_t i = o.count; i >= 1 && which == 0; --i) {
      if (MessageDifferencer::Equals(*got, make(i))) which = i;
    }
    if (which == 0) {
      std::cerr << "sub: received a message that was never sent\n";
      return 1;
    }
    done = which == o.count;
  }
  const RejectStats stats = sub.Stats();
  std::cout << "received=" << stats.accepted << " rejected=" << stats.rejected_total() << "\n";
  if (!done) {
    std::cerr << "sub: timed out\n";
    return 1;
  }
  return stats.rejected_total() == 0 ? 0 : 1;
}

proto::PolicyReply MakeReply(std::uint64_t request_id, std::size_t bytes) {
  proto::PolicyReply reply;
  reply.set_found(true);
  *reply.mutable_policy() = SampleActorWeights(request_id, bytes);
  *reply.mutable_report() = SampleEvaluationReport(request_id);
  return reply;
}

int Run(Participant& p, const Options& o) {
  const bool pub = o.role == "pub";
  if (o.topic == "transitions") {
    auto make = [](std::uint64_t i) { return SampleTransitionBatch("peer", i, 1000); };
    return pub ? Pub<proto::TransitionBatch>(p, o, make)
               : Sub<proto::TransitionBatch>(p, o, make, true);
  }
  if (o.topic == "weights") {
    auto make = [&](std::uint64_t i) { return SampleActorWeights(i, o.bytes); };
    // Keep-last 1: a subscriber that joined late sees the newest only; it must see it.
    return pub ? Pub<proto::ActorWeights>(p, o, make) : Sub<proto::ActorWeights>(p, o, make, false);
  }
  if (o.topic == "metrics") {
    auto make = [](std::uint64_t i) { return SampleMetrics("peer", i); };
    return pub ? Pub<proto::Metrics>(p, o, make) : Sub<proto::Metrics>(p, o, make, false);
  }
  if (o.topic == "eval_reports") {
    auto make = [](std::uint64_t i) { return SampleEvaluationReport(i); };
    return pub ? Pub<proto::EvaluationReport>(p, o, make)
               : Sub<proto::EvaluationReport>(p, o, make, true);
  }
  if (o.topic == "policy" && o.role == "server") {
    // Highest request id answered: a client may resend a request whose reply is slow, so
    // the number of replies sent overstates the requests served.
    std::atomic<std::uint64_t> served{0};
    PolicyServer server(p, [&](const proto::PolicyRequest& r) {
      std::uint64_t prev = served.load();
      while (prev < r.request_id() && !served.compare_exchange_weak(prev, r.request_id())) {
      }
      return MakeReply(r.request_id(), o.bytes);
    });
    const auto deadline = Clock::now() + o.timeout;
    while (!g_stop && served.load() < o.count && Clock::now() < deadline) {
      std::this_thread::sleep_for(20ms);
    }
    // Stay until told to stop (the test does once the client is done) or the timeout,
    // so a resent last request is answered too.
    while (!g_stop && Clock::now() < deadline) std::this_thread::sleep_for(20ms);
    return served.load() >= o.count ? 0 : 1;
  }
  if (o.topic == "policy" && o.role == "client") {
    PolicyClient client(p, "peer_client");
    for (std::uint64_t i = 1; i <= o.count; ++i) {
      auto reply = client.Call(proto::PolicyRequest(), o.timeout);
      if (!reply) {
        std::cerr << "client: no reply to request " << i << "\n";
        return 1;
      }
      proto::PolicyReply want = MakeReply(i, o.bytes);
      want.set_schema_version(kSchemaVersion);
      want.set_request_id(i);
      want.set_client_id("peer_client");
      if (!MessageDifferencer::Equals(*reply, want)) {
        std::cerr << "client: reply " << i << " differs\n";
        return 1;
      }
    }
    std::cout << "replies=" << o.count << "\n";
    return 0;
  }
  std::cerr << "unknown topic/role\n";
  return 2;
}

}  // namespace
}  // namespace softarm::transport

int main(int argc, char** argv) {
  using namespace softarm;
  transport::Options o;
  transport::TransportSettings s;
  std::string dds;
  std::uint32_t domain = 0;
  long long timeout_ms = 20000;
  double seconds = 5;
  std::uint32_t samples = 200;
  o.count = 1;
  o.bytes = 2 << 20;
  s.run_id = "peer";
  CLI::App app("A transport peer for the interop tests (one role, one topic).", "transport_peer");
  app.add_option("--dds", dds, "fastdds or cyclonedds")
      ->required()
      ->check(CLI::IsMember({"fastdds", "cyclonedds"}));
  app.add_option("--role", o.role, "pub, sub, server, client or bench")->required();
  app.add_option("--topic", o.topic, "transitions, weights, metrics, eval_reports or policy");
  app.add_option("--domain", domain, "DDS domain id")->check(CLI::Range(0u, 232u));
  app.add_option("--run-id", s.run_id, "run id (topic prefix)");
  app.add_option("--count", o.count, "messages");
  app.add_option("--bytes", o.bytes, "approximate weights size");
  app.add_option("--timeout-ms", timeout_ms, "overall timeout")->check(CLI::PositiveNumber);
  app.add_option("--seconds", seconds, "bench: transition phase length");
  app.add_option("--samples", samples, "bench: weight messages");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  s.backend = *transport::ParseBackend(dds);
  s.loopback_only = true;
  s.domain_id = domain;
  o.timeout = std::chrono::milliseconds(timeout_ms);
  if (o.role == "bench") {
    // Before any participant exists: the benchmark forks.
    transport::TransportBenchmarkOptions b;
    b.backend = s.backend;
    b.domain_id = s.domain_id;
    b.seconds = seconds;
    b.weights_bytes = o.bytes;
    b.weights_samples = samples;
    return transport::RunTransportBenchmark(b, std::cout);
  }
  std::signal(SIGTERM, transport::OnSigterm);
  try {
    auto participant = transport::CreateParticipant(s);
    return transport::Run(*participant, o);
  } catch (const std::exception& e) {
    std::cerr << "transport_peer: " << e.what() << "\n";
    return 1;
  }
}
