#include "libs/transport/benchmark.h"

#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <sstream>
#include <thread>
#include <vector>

#include "libs/transport/pubsub.h"
#include "libs/wire/sample_messages.h"

namespace softarm::transport {
namespace {

using Clock = std::chrono::steady_clock;

std::int64_t UnixNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t i = std::min(v.size() - 1, static_cast<std::size_t>(p * (v.size() - 1) + 0.5));
  return v[i];
}

TransportSettings BenchSettings(const TransportBenchmarkOptions& o, const std::string& run_id) {
  TransportSettings s;
  s.backend = o.backend;
  s.domain_id = o.domain_id;
  s.run_id = run_id;
  s.loopback_only = true;
  return s;
}

void WriteAll(int fd, const std::string& text) {
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n <= 0) return;
    done += static_cast<std::size_t>(n);
  }
}

std::string ReadAll(int fd) {
  std::string text;
  char buf[4096];
  while (true) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n <= 0) break;
    text.append(buf, static_cast<std::size_t>(n));
  }
  return text;
}

// The child: counts transitions, measures weight latency, acknowledges each weight
// version on the metrics topic, and reports on `result_fd` once `done_fd` closes.
int RunReceiver(const TransportBenchmarkOptions& o, const std::string& run_id, int result_fd,
                int done_fd) {
  std::unique_ptr<Participant> participant = CreateParticipant(BenchSettings(o, run_id));
  std::atomic<std::uint64_t> transitions{0};
  std::atomic<std::uint64_t> batches{0};
  std::mutex mu;
  Clock::time_point first_batch;
  Clock::time_point last_batch;
  std::uint64_t first_count = 0;
  std::vector<double> latency_ms;
  Publisher<proto::Metrics> acks(*participant);
  Subscriber<proto::TransitionBatch> transition_sub(
      *participant, [&](proto::TransitionBatch&& b, const SampleMeta&) {
        const auto now = Clock::now();
        std::lock_guard lock(mu);
        if (batches.fetch_add(1) == 0) {
          first_batch = now;
          first_count = b.count();
        }
        last_batch = now;
        transitions += b.count();
      });
  Subscriber<proto::ActorWeights> weights_sub(
      *participant, [&](proto::ActorWeights&& w, const SampleMeta&) {
        const double ms = static_cast<double>(UnixNs() - w.publish_time_ns()) / 1e6;
        {
          std::lock_guard lock(mu);
          latency_ms.push_back(ms);
        }
        proto::Metrics ack = wire::SampleMetrics("bench_receiver", w.version());
        acks.Publish(ack);
      });
  char c;
  while (::read(done_fd, &c, 1) > 0) {
  }
  std::ostringstream r;
  {
    std::lock_guard lock(mu);
    const double span = std::chrono::duration<double>(last_batch - first_batch).count();
    const std::uint64_t counted = transitions.load() - first_count;
    r << "transitions_received=" << transitions.load() << "\n";
    r << "batches_received=" << batches.load() << "\n";
    r << "transitions_per_s=" << (span > 0 ? static_cast<double>(counted) / span : 0.0) << "\n";
    r << "weights_received=" << latency_ms.size() << "\n";
    r << "weights_p50_ms=" << Percentile(latency_ms, 0.50) << "\n";
    r << "weights_p99_ms=" << Percentile(latency_ms, 0.99) << "\n";
    r << "weights_max_ms=" << Percentile(latency_ms, 1.0) << "\n";
    const RejectStats ts = transition_sub.Stats();
    const RejectStats ws = weights_sub.Stats();
    r << "rejected=" << ts.rejected_total() + ws.rejected_total() << "\n";
    r << "gaps=" << ts.gaps + ws.gaps << "\n";
  }
  WriteAll(result_fd, r.str());
  return 0;
}

int RunSender(const TransportBenchmarkOptions& o, const std::string& run_id, std::ostream& out) {
  std::unique_ptr<Participant> participant = CreateParticipant(BenchSettings(o, run_id));
  Publisher<proto::TransitionBatch> transitions(*participant);
  Publisher<proto::ActorWeights> weights(*participant);
  Subscriber<proto::Metrics> acks(*participant);
  const auto match_timeout = std::chrono::seconds(20);
  if (!transitions.WaitForMatched(1, match_timeout) || !weights.WaitForMatched(1, match_timeout) ||
      !acks.WaitForMatched(1, match_timeout)) {
    out << "error=receiver not matched within 20 s\n";
    return 1;
  }

  // Phase 1: transitions, a few distinct pre-built batches re-sent with fresh seq.
  std::vector<proto::TransitionBatch> pool;
  for (int i = 0; i < 4; ++i) {
    pool.push_back(
        wire::SampleTransitionBatch("bench_worker", i + 1, o.batch, o.obs_dim, o.action_dim));
  }
  const std::size_t batch_bytes = pool.front().ByteSizeLong();
  std::uint64_t sent = 0;
  std::uint64_t blocked = 0;
  const auto start = Clock::now();
  const auto stop = start + std::chrono::duration<double>(o.seconds);
  for (std::uint64_t seq = 1; Clock::now() < stop; ++seq) {
    proto::TransitionBatch& b = pool[seq % pool.size()];
    b.set_seq(seq);
    if (transitions.Publish(b)) {
      sent += b.count();
    } else {
      ++blocked;
    }
  }
  const double send_s = std::chrono::duration<double>(Clock::now() - start).count();
  transitions.WaitForAcknowledgments(std::chrono::seconds(10));

  // Phase 2: weights ping-pong.
  proto::ActorWeights w = wire::SampleActorWeights(1, o.weights_bytes);
  const std::size_t weight_bytes = w.ByteSizeLong();
  std::vector<double> rtt_ms;
  std::uint32_t lost = 0;
  for (std::uint64_t v = 1; v <= o.weights_samples; ++v) {
    w.set_version(v);
    const auto t0 = Clock::now();
    w.set_publish_time_ns(UnixNs());
    if (!weights.Publish(w)) {
      ++lost;
      continue;
    }
    bool acked = false;
    const auto deadline = t0 + std::chrono::seconds(2);
    while (!acked && Clock::now() < deadline) {
      auto m = acks.WaitFor(
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()));
      if (m && m->seq() == v) acked = true;
    }
    if (acked) {
      rtt_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    } else {
      ++lost;
    }
  }
  out << "backend=" << BackendName(o.backend) << "\n";
  out << "transitions_batch=" << o.batch << "\n";
  out << "transitions_batch_bytes=" << batch_bytes << "\n";
  out << "transitions_sent=" << sent << "\n";
  out << "transitions_send_per_s=" << static_cast<double>(sent) / send_s << "\n";
  out << "publish_timeouts=" << blocked << "\n";
  out << "weights_bytes=" << weight_bytes << "\n";
  out << "weights_sent=" << o.weights_samples << "\n";
  out << "weights_rtt_p50_ms=" << Percentile(rtt_ms, 0.5) << "\n";
  out << "weights_rtt_p99_ms=" << Percentile(rtt_ms, 0.99) << "\n";
  out << "weights_unacked=" << lost << "\n";
  return 0;
}

}  // namespace

int RunTransportBenchmark(const TransportBenchmarkOptions& options, std::ostream& out) {
  const std::string run_id =
      options.run_id.empty() ? "bench" + std::to_string(::getpid()) : options.run_id;
  int result_pipe[2];
  int done_pipe[2];
  if (::pipe(result_pipe) != 0 || ::pipe(done_pipe) != 0) {
    out << "error=pipe failed\n";
    return 1;
  }
  out.flush();
  std::fflush(nullptr);
  const pid_t child = ::fork();
  if (child < 0) {
    out << "error=fork failed\n";
    return 1;
  }
  if (child == 0) {
    ::close(result_pipe[0]);
    ::close(done_pipe[1]);
    int rc = 1;
    try {
      rc = RunReceiver(options, run_id, result_pipe[1], done_pipe[0]);
    } catch (const std::exception& e) {
      WriteAll(result_pipe[1], std::string("error=receiver: ") + e.what() + "\n");
    }
    ::close(result_pipe[1]);
    // _exit: the child must not run the parent's atexit handlers or return into its
    // caller's code (a test runner, the CLI).
    ::_exit(rc);
  }
  ::close(result_pipe[1]);
  ::close(done_pipe[0]);
  int rc = 1;
  std::ostringstream sender_out;
  try {
    rc = RunSender(options, run_id, sender_out);
  } catch (const std::exception& e) {
    sender_out << "error=sender: " << e.what() << "\n";
  }
  ::close(done_pipe[1]);  // tells the receiver to report
  const std::string receiver_out = ReadAll(result_pipe[0]);
  ::close(result_pipe[0]);
  int status = 0;
  ::waitpid(child, &status, 0);
  out << sender_out.str() << receiver_out;
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    out << "error=receiver exited abnormally\n";
    rc = 1;
  }
  if (receiver_out.find("error=") != std::string::npos) rc = 1;
  return rc;
}

}  // namespace softarm::transport
