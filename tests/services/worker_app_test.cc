// WorkerApp over the in-process transport: the test plays the learner (weights with acks
// out, transitions in).
#include "services/worker/worker_app.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <optional>
#include <vector>

#include "services/common/metric_names.h"
#include "tests/services/app_test_support.h"

namespace softarm::services {
namespace {

using namespace std::chrono_literals;
using testing::Eventually;
using testing::MetricValue;
using testing::RunningApp;
using testing::SmallRun;

// Collects the worker's batches.
class BatchLog {
 public:
  explicit BatchLog(transport::Participant& p) : sub_(p) {}
  std::size_t Count() {
    for (auto& b : sub_.Take()) all_.push_back(std::move(b));
    return all_.size();
  }
  // Count() after `settle` of quiet, to show that nothing more comes.
  std::size_t CountAfter(std::chrono::milliseconds settle) {
    std::this_thread::sleep_for(settle);
    return Count();
  }
  const proto::TransitionBatch& at(std::size_t i) const { return all_.at(i); }

 private:
  transport::Subscriber<proto::TransitionBatch> sub_;
  std::vector<proto::TransitionBatch> all_;
};

proto::ActorWeights WithAck(proto::ActorWeights w, const std::string& worker, std::uint64_t seq) {
  proto::WorkerAck* a = w.add_acks();
  a->set_worker_id(worker);
  a->set_seq(seq);
  return w;
}

TEST(WorkerAppTest, WorkerWaitsForWeightsThenHoldsAtCreditWindow) {
  SmallRun run;
  run.config().worker.max_transitions_in_flight = 32;  // 2 batches of 16
  auto side = run.Join();
  auto worker_side = run.Join();
  BatchLog batches(*side);
  transport::Publisher<proto::ActorWeights> weights(*side);
  RunningApp<WorkerApp> worker(run.config(), *worker_side);
  const std::string id = run.config().worker.id;

  EXPECT_EQ(batches.CountAfter(200ms), 0u) << "no acting before the learner's weights";

  ASSERT_TRUE(weights.Publish(run.Weights(1)));
  ASSERT_TRUE(Eventually([&] { return batches.Count() >= 2; }));
  EXPECT_EQ(batches.CountAfter(300ms), 2u) << "two unacknowledged batches fill the window";
  EXPECT_EQ(batches.at(0).seq(), 1u);
  EXPECT_EQ(batches.at(1).seq(), 2u);
  EXPECT_EQ(batches.at(0).worker_id(), id);
  EXPECT_EQ(batches.at(0).policy_version(), 1u);
  EXPECT_EQ(batches.at(0).count(), 16u);

  // The learner took both: two more may go, and they are acted with the new weights
  // (batch 3 was built while waiting, so only batch 4 is certain to use them).
  ASSERT_TRUE(weights.Publish(WithAck(run.Weights(2), id, 2)));
  ASSERT_TRUE(Eventually([&] { return batches.Count() >= 4; }));
  EXPECT_EQ(batches.CountAfter(300ms), 4u);
  EXPECT_EQ(batches.at(3).seq(), 4u);
  EXPECT_EQ(batches.at(3).policy_version(), 2u);
  EXPECT_EQ(worker.Join(), 0);
}

TEST(WorkerAppTest, AReaderMatchedAgainAfterAPartitionFreesTheWindowWithoutTheTimeout) {
  SmallRun run;
  run.config().worker.max_transitions_in_flight = 32;  // 2 batches of 16
  run.config().worker.credit_timeout_s = 600;  // far beyond the test: only the write-off helps
  auto side = run.Join();
  auto worker_side = run.Join();
  auto batches = std::make_optional<BatchLog>(*side);
  transport::Publisher<proto::ActorWeights> weights(*side);
  transport::Subscriber<proto::Metrics> metrics(*side);
  RunningApp<WorkerApp> worker(run.config(), *worker_side);
  auto write_offs = [&] {
    double last = -1;
    for (auto& m : metrics.Take()) last = MetricValue(m, metric::kCreditWriteOffs);
    return last;
  };

  ASSERT_TRUE(weights.Publish(run.Weights(1)));
  ASSERT_TRUE(Eventually([&] { return batches->Count() >= 2; }));
  EXPECT_EQ(batches->CountAfter(300ms), 2u) << "held at the window, as without a partition";
  ASSERT_TRUE(Eventually([&] { return write_offs() == 0; }));

  // The learner's reader is forgotten (a cut longer than the lease), then found again: the
  // learner acks nothing before it has fetched what it missed, which the worker need not
  // wait for.
  batches.reset();
  std::this_thread::sleep_for(200ms);
  EXPECT_EQ(worker_side->CreateRawWriter(transport::Topic::kTransitions)->MatchedReaders(), 0u);
  batches.emplace(*side);
  // (This transport hands a new reader the topic's history too: batches 1 and 2 again.)
  auto max_seq = [&] {
    std::uint64_t max = 0;
    for (std::size_t i = 0; i < batches->Count(); ++i) max = std::max(max, batches->at(i).seq());
    return max;
  };
  ASSERT_TRUE(Eventually([&] { return max_seq() >= 4; }))
      << "the window was written off when the reader came back";
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(max_seq(), 4u) << "and applies again against the new reader";
  EXPECT_TRUE(Eventually([&] { return write_offs() == 1; })) << "counted for the operator";
  EXPECT_EQ(worker.Join(), 0);
}

// A step where episodes end emits their hindsight relabels at once (with 64 envs a
// 26 112-transition, 5.8 MB batch): the worker splits it into batches of at most
// worker.batch_transitions, and its credit window bounds the transitions in flight,
// not the batches.
TEST(WorkerAppTest, ABurstIsSplitAndTheWindowBoundsTransitionsInFlight) {
  SmallRun run;  // 2 envs, hindsight relabels at episode ends
  run.config().worker.batch_transitions = 8;
  run.config().worker.max_transitions_in_flight = 40;
  auto side = run.Join();
  auto worker_side = run.Join();
  BatchLog batches(*side);
  transport::Publisher<proto::ActorWeights> weights(*side);
  transport::Subscriber<proto::Metrics> metrics(*side);
  RunningApp<WorkerApp> worker(run.config(), *worker_side);
  const std::string id = run.config().worker.id;
  double splits = 0, episodes = 0;
  auto poll_metrics = [&] {
    for (auto& m : metrics.Take()) {
      splits = std::max(splits, MetricValue(m, metric::kSplitBursts));
      episodes = std::max(episodes, MetricValue(m, metric::kEpisodes));
    }
  };

  // Play a learner that takes everything, until episodes ended (each in a burst).
  ASSERT_TRUE(weights.Publish(run.Weights(1)));
  std::uint64_t acked = 0;
  ASSERT_TRUE(Eventually(
      [&] {
        const std::size_t n = batches.Count();
        if (n > 0 && batches.at(n - 1).seq() != acked) {
          acked = batches.at(n - 1).seq();
          EXPECT_TRUE(weights.Publish(WithAck(run.Weights(1), id, acked)));
        }
        poll_metrics();
        std::this_thread::sleep_for(5ms);
        return episodes > 0;
      },
      30s))
      << "no episode ended";
  // Then it takes nothing more: what the worker sends meanwhile fills the window, no more.
  std::this_thread::sleep_for(500ms);
  std::int64_t unacked = 0;
  const std::size_t n = batches.CountAfter(300ms);
  for (std::size_t i = 0; i < n; ++i) {
    const proto::TransitionBatch& b = batches.at(i);
    EXPECT_LE(b.count(), 8u) << "batch " << b.seq();
    EXPECT_EQ(b.seq(), i + 1) << "consecutive seqs";
    EXPECT_FALSE(b.worker_incarnation().empty());
    if (b.seq() > acked) unacked += b.count();
  }
  EXPECT_GT(splits, 0) << "the bursts were counted";
  EXPECT_LE(unacked, 40) << "the window bounds transitions";
  EXPECT_GT(unacked, 40 - 8) << "and lets it fill";
  EXPECT_EQ(worker.Join(), 0);
}

TEST(WorkerAppTest, WorkerSkipsWeightsOfAnotherArchitecture) {
  SmallRun run;
  auto side = run.Join();
  auto worker_side = run.Join();
  BatchLog batches(*side);
  transport::Subscriber<proto::Metrics> metrics(*side);
  transport::Publisher<proto::ActorWeights> weights(*side);
  RunningApp<WorkerApp> worker(run.config(), *worker_side);

  // Valid on the wire, but not the configured actor: the worker keeps waiting.
  ASSERT_TRUE(weights.Publish(wire::SampleActorWeights(1, 1000)));
  EXPECT_EQ(batches.CountAfter(200ms), 0u);
  ASSERT_TRUE(weights.Publish(run.Weights(2)));
  ASSERT_TRUE(Eventually([&] { return batches.Count() >= 1; }));
  EXPECT_EQ(batches.at(0).policy_version(), 2u);
  std::optional<proto::Metrics> last;
  ASSERT_TRUE(Eventually([&] {
    for (auto& m : metrics.Take()) last = std::move(m);
    return last.has_value();
  }));
  EXPECT_EQ(last->role(), metric::kRoleWorker);
  EXPECT_EQ(MetricValue(*last, metric::kBadWeights), 1);
  EXPECT_EQ(MetricValue(*last, metric::kPolicyVersion), 2);
  EXPECT_EQ(worker.Join(), 0);
}

TEST(WorkerAppTest, WorkerStopsAtMaxEnvStepsAndFlushes) {
  SmallRun run;
  run.config().worker.wait_for_weights = false;
  run.config().worker.max_transitions_in_flight = 0;  // no window: nobody acks here
  run.config().worker.max_env_steps = 40;
  auto side = run.Join();
  auto worker_side = run.Join();
  BatchLog batches(*side);
  RunningApp<WorkerApp> worker(run.config(), *worker_side);
  ASSERT_TRUE(worker.Finished(20s));
  EXPECT_EQ(worker.Join(), 0);
  std::uint64_t transitions = 0;
  for (std::size_t i = 0; i < batches.Count(); ++i) transitions += batches.at(i).count();
  EXPECT_GT(transitions, 0u);
  EXPECT_EQ(batches.at(0).policy_version(), 0u) << "acting with its own random actor";
}

TEST(WorkerAppTest, WorkerStoppedWhileWaitingForWeightsReturnsAtOnce) {
  SmallRun run;
  auto worker_side = run.Join();
  RunningApp<WorkerApp> worker(run.config(), *worker_side);
  worker.app().Stop();
  EXPECT_TRUE(worker.Finished(2s));
  EXPECT_EQ(worker.Join(), 0);
}

}  // namespace
}  // namespace softarm::services
