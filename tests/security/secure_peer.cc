// secure_peer: one participant of the DDS Security tests, in its own process (Cyclone
// DDS 0.10's access-control plugin keeps one local permissions document per process, so
// identities must not share one). Publishes or subscribes one topic on loopback, with the
// identity `--identity` from `--dir` (no --dir: no security).
//
//   secure_peer --dds fastdds|cyclonedds --role pub|sub --topic weights|transitions
//               --domain N --run-id ID [--dir DIR --identity NAME] [--timeout-ms N]
//
// pub: publishes every 100 ms until SIGTERM or the timeout. sub: waits for one sample.
// Exit status: 0 pub ran / sub received, 1 sub received nothing within the timeout,
// 2 usage, 3 the participant was refused (e.g. an expired identity), 4 the writer or
// reader was refused (not in the identity's permissions).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <iostream>
#include <memory>
#include <string>
#include <thread>

#include "libs/security/security_settings.h"
#include "libs/transport/pubsub.h"
#include "libs/wire/sample_messages.h"

namespace {

using namespace std::chrono_literals;
namespace tr = softarm::transport;
std::atomic<bool> g_stop{false};
extern "C" void OnSigterm(int) { g_stop = true; }

template <class Msg, class Make>
int Run(tr::Participant& p, const std::string& role, std::chrono::milliseconds timeout, Make make) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  if (role == "pub") {
    std::unique_ptr<tr::Publisher<Msg>> pub;
    try {
      pub = std::make_unique<tr::Publisher<Msg>>(p);
    } catch (const tr::TransportError& e) {
      std::cerr << "secure_peer: writer refused: " << e.what() << "\n";
      return 4;
    }
    std::uint64_t seq = 0;
    std::size_t matched = 0;
    while (!g_stop && std::chrono::steady_clock::now() < deadline) {
      matched = std::max(matched, pub->MatchedReaders());
      if (pub->MatchedReaders() > 0) pub->Publish(make(++seq));
      std::this_thread::sleep_for(100ms);
    }
    std::cout << "published=" << seq << " matched=" << matched << "\n";
    return 0;
  }
  std::unique_ptr<tr::Subscriber<Msg>> sub;
  try {
    sub = std::make_unique<tr::Subscriber<Msg>>(p);
  } catch (const tr::TransportError& e) {
    std::cerr << "secure_peer: reader refused: " << e.what() << "\n";
    return 4;
  }
  while (!g_stop && std::chrono::steady_clock::now() < deadline) {
    if (sub->WaitFor(100ms)) {
      std::cout << "received=1\n";
      return 0;
    }
  }
  std::cout << "received=0 matched=" << sub->MatchedWriters() << "\n";
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  std::string dds, role, topic, dir, identity, run_id = "peer";
  std::uint32_t domain = 0;
  long long timeout_ms = 10000;
  CLI::App app("A DDS Security test peer (one identity, one topic).", "secure_peer");
  app.add_option("--dds", dds)->required()->check(CLI::IsMember({"fastdds", "cyclonedds"}));
  app.add_option("--role", role)->required()->check(CLI::IsMember({"pub", "sub"}));
  app.add_option("--topic", topic)->required()->check(CLI::IsMember({"weights", "transitions"}));
  app.add_option("--domain", domain)->check(CLI::Range(0u, 230u));
  app.add_option("--run-id", run_id);
  app.add_option("--dir", dir);
  app.add_option("--identity", identity);
  app.add_option("--timeout-ms", timeout_ms)->check(CLI::PositiveNumber);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  std::signal(SIGTERM, OnSigterm);
  tr::TransportSettings s;
  s.backend = *tr::ParseBackend(dds);
  s.loopback_only = true;
  s.domain_id = domain;
  s.run_id = run_id;
  try {
    if (!dir.empty()) {
      softarm::security::SecuritySettings sec;
      sec.enabled = true;
      sec.dir = dir;
      s.security = softarm::security::ResolveSecurityFiles(sec, identity);
    }
  } catch (const std::exception& e) {
    std::cerr << "secure_peer: " << e.what() << "\n";
    return 2;
  }
  std::unique_ptr<tr::Participant> p;
  try {
    p = tr::CreateParticipant(s);
  } catch (const tr::TransportError& e) {
    std::cerr << "secure_peer: participant refused: " << e.what() << "\n";
    return 3;
  }
  const auto timeout = std::chrono::milliseconds(timeout_ms);
  if (topic == "weights") {
    return Run<softarm::proto::ActorWeights>(*p, role, timeout, [](std::uint64_t i) {
      return softarm::wire::SampleActorWeights(i, 4096);
    });
  }
  return Run<softarm::proto::TransitionBatch>(*p, role, timeout, [](std::uint64_t i) {
    return softarm::wire::SampleTransitionBatch("peer", i, 64);
  });
}
