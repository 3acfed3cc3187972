// One learner and one evaluator per run (services/common/run_lock.h, incarnation.h):
// a second one refuses to start naming the holder, followers ignore a foreign learner
// (the probe: one resumed from a forged checkpoint claiming 1e9 updates), and
// every message carries its sender's identity.
#include <gtest/gtest.h>
#include <unistd.h>

#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <thread>

#include "libs/rl/checkpoint.h"
#include "libs/rl/checkpoint_rotation.h"
#include "libs/rl/learner.h"
#include "libs/transport/request_reply.h"
#include "libs/util/atomic_file.h"
#include "proto/checkpoint.pb.h"
#include "services/common/incarnation.h"
#include "services/common/metric_names.h"
#include "services/common/process_identity.h"
#include "services/common/run_lock.h"
#include "services/evaluator/evaluator_app.h"
#include "services/learner/learner_app.h"
#include "services/worker/worker_app.h"
#include "tests/services/app_test_support.h"

namespace softarm::services {
namespace {

using namespace std::chrono_literals;
using testing::Eventually;
using testing::MetricValue;
using testing::RunningApp;
using testing::SmallRun;

TEST(RunLockTest, SecondHolderIsRefusedAndTheNextOneNamesThePrevious) {
  SmallRun run;
  const proto::ProcessIdentity first = MakeProcessIdentity("learner", "learner");
  const proto::ProcessIdentity second = MakeProcessIdentity("learner", "learner");
  ASSERT_NE(first.incarnation(), second.incarnation());
  std::string error;
  {
    std::optional<RunLock> held = RunLock::Acquire(run.dir().string(), "learner", first, &error);
    ASSERT_TRUE(held) << error;
    EXPECT_EQ(held->previous_incarnation(), "") << "the first learner of a run";
    EXPECT_FALSE(RunLock::Acquire(run.dir().string(), "learner", second, &error));
    EXPECT_NE(error.find("already running"), std::string::npos) << error;
    EXPECT_NE(error.find("pid=" + std::to_string(first.pid())), std::string::npos) << error;
    EXPECT_NE(error.find(first.incarnation()), std::string::npos) << error;
    std::string holder;
    EXPECT_TRUE(RunLock::Held(run.dir().string(), "learner", &holder));
    EXPECT_NE(holder.find(first.incarnation()), std::string::npos);
    // Another role of the same run is another lock.
    EXPECT_TRUE(RunLock::Acquire(run.dir().string(), "evaluator", second, &error)) << error;
  }
  EXPECT_FALSE(RunLock::Held(run.dir().string(), "learner", nullptr));
  std::optional<RunLock> next = RunLock::Acquire(run.dir().string(), "learner", second, &error);
  ASSERT_TRUE(next) << error;
  EXPECT_EQ(next->previous_incarnation(), first.incarnation());
}

// Writes a lock record as a holder elsewhere would have left it (without holding the
// flock: its lock does not reach this process, as across hosts on a shared folder).
void WriteRecord(const std::filesystem::path& run_dir, const std::string& host, long long pid,
                 long long alive) {
  std::filesystem::create_directories(run_dir);
  std::ofstream out(run_dir / "learner.lock", std::ios::trunc);
  out << "role=learner\nname=learner\nhost=" << host << "\npid=" << pid
      << "\nincarnation=0123456789abcdef\nstarted=elsewhere\nalive=" << alive << "\n";
}

TEST(RunLockTest, RefusesAFreeLockWhoseRecordIsAliveElsewhere) {
  SmallRun run;
  const proto::ProcessIdentity me = MakeProcessIdentity("learner", "learner");
  const long long now = static_cast<long long>(std::time(nullptr));
  std::string error;
  // Another host, heartbeat 1 s old, never released: refused, naming that host.
  WriteRecord(run.dir(), "other-host", 4242, now - 1);
  EXPECT_FALSE(RunLock::Acquire(run.dir().string(), "learner", me, &error));
  EXPECT_NE(error.find("may be running elsewhere"), std::string::npos) << error;
  EXPECT_NE(error.find("host other-host"), std::string::npos) << error;
  // This host, a pid that runs (our parent), fresh: refused too (a second path to the
  // folder whose locks are separate).
  WriteRecord(run.dir(), me.host(), static_cast<long long>(::getppid()), now);
  EXPECT_FALSE(RunLock::Acquire(run.dir().string(), "learner", me, &error));
  EXPECT_NE(error.find("which is running"), std::string::npos) << error;
  // Stale, released, or a dead pid of this host: taken over.
  WriteRecord(run.dir(), "other-host", 4242, now - RunLock::kStaleAfter.count() - 1);
  EXPECT_TRUE(RunLock::Acquire(run.dir().string(), "learner", me, &error)) << error;
  WriteRecord(run.dir(), "other-host", 4242, 0);
  EXPECT_TRUE(RunLock::Acquire(run.dir().string(), "learner", me, &error)) << error;
  WriteRecord(run.dir(), me.host(), 999999999, now);
  EXPECT_TRUE(RunLock::Acquire(run.dir().string(), "learner", me, &error)) << error;
}

TEST(RunLockTest, TheRecordBeatsWhileHeldAndIsReleasedAtTheEnd) {
  SmallRun run;
  const proto::ProcessIdentity me = MakeProcessIdentity("learner", "learner");
  auto alive = [&] {
    std::ifstream in(run.dir() / "learner.lock");
    std::string line;
    long long value = -1;
    while (std::getline(in, line)) {
      if (line.rfind("alive=", 0) == 0) value = std::stoll(line.substr(6));
    }
    return value;
  };
  std::string error;
  {
    std::optional<RunLock> held = RunLock::Acquire(run.dir().string(), "learner", me, &error);
    ASSERT_TRUE(held) << error;
    const long long first = alive();
    EXPECT_GE(first, static_cast<long long>(std::time(nullptr)) - 1);
    std::this_thread::sleep_for(RunLock::kHeartbeatPeriod + std::chrono::milliseconds(1100));
    EXPECT_GT(alive(), first) << "the heartbeat did not rewrite alive=";
  }
  EXPECT_EQ(alive(), 0) << "a released lock's record is marked alive=0";
}

TEST(RunLockTest, NetworkAndFuseFilesystemsAreNotLocal) {
  EXPECT_EQ(NetworkFilesystemName(0x6969), "nfs");
  EXPECT_EQ(NetworkFilesystemName(0xFF534D42), "cifs");
  EXPECT_EQ(NetworkFilesystemName(0xFE534D42), "smb2");
  EXPECT_NE(NetworkFilesystemName(0x65735546), std::nullopt);  // fuse
  EXPECT_EQ(NetworkFilesystemName(0xEF53), std::nullopt);      // ext2/3/4
  EXPECT_EQ(NetworkFilesystemName(0x01021994), std::nullopt);  // tmpfs
  EXPECT_EQ(NetworkFilesystemName(0x58465342), std::nullopt);  // xfs
  SmallRun run;
  RunConfig config = run.config();
  config.run_root = (run.dir() / "not" / "yet" / "there").string();  // its ancestor decides
  EXPECT_NO_THROW(CheckLocalRunRoot(config));                        // /tmp is local here
}

proto::ActorWeights From(const proto::ProcessIdentity& learner, std::uint64_t updates,
                         const std::string& previous = "", std::uint64_t resumed = 0) {
  proto::ActorWeights w;
  *w.mutable_sender() = learner;
  w.set_updates(updates);
  w.set_version(updates + 1);
  w.set_previous_incarnation(previous);
  w.set_resumed_updates(resumed);
  return w;
}

TEST(IncarnationFollowerTest, FollowsOneLearnerAndOnlyItsProvenSuccessor) {
  const auto a = MakeProcessIdentity("learner", "learner");
  const auto b = MakeProcessIdentity("learner", "learner");
  const auto rogue = MakeProcessIdentity("learner", "learner");
  IncarnationFollower f(FollowerSlackUpdates(50));
  EXPECT_TRUE(f.Consider(From(a, 0)).accept) << "the first learner heard is followed";
  EXPECT_TRUE(f.Consider(From(a, 5000)).accept);
  // A foreign learner (its own run folder: no predecessor, or another one) is refused,
  // however many updates it claims.
  const auto foreign = f.Consider(From(rogue, 1'000'000'000, "", 1'000'000'000));
  EXPECT_FALSE(foreign.accept);
  EXPECT_NE(foreign.log.find("not the successor"), std::string::npos) << foreign.log;
  EXPECT_FALSE(f.Consider(From(rogue, 1'000'000'001)).accept);
  EXPECT_TRUE(f.Consider(From(rogue, 1'000'000'002)).log.empty()) << "logged once";
  // One that took the run's lock after `a` but claims a checkpoint `a` never reached
  // (a forged one) is refused too.
  const auto forged = f.Consider(From(rogue, 1'000'000'000, a.incarnation(), 1'000'000'000));
  EXPECT_FALSE(forged.accept);
  EXPECT_EQ(f.followed(), a.incarnation());
  EXPECT_EQ(f.refused(), 4u);
  EXPECT_EQ(f.foreign(), 1u);
  // The real successor: after `a`, from a checkpoint `a` announced.
  const auto next = f.Consider(From(b, 5000, a.incarnation(), 5000));
  EXPECT_TRUE(next.accept);
  EXPECT_TRUE(next.switched);
  EXPECT_EQ(f.followed(), b.incarnation());
  EXPECT_FALSE(f.Consider(From(a, 5050)).accept) << "no way back to the predecessor";
}

TEST(OwnershipTest, SecondLearnerAndSecondEvaluatorOfARunRefuseToStart) {
  SmallRun run;
  auto side = run.Join();
  RunningApp<LearnerApp> learner(run.config(), *side);
  try {
    LearnerApp second(run.config(), *side);
    ADD_FAILURE() << "a second learner of the run started";
  } catch (const RunHeldError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("learner.lock is held by"), std::string::npos) << what;
    EXPECT_NE(what.find("pid=" + std::to_string(::getpid())), std::string::npos) << what;
  }
  RunningApp<EvaluatorApp> evaluator(run.config(), *side);
  EXPECT_THROW(EvaluatorApp(run.config(), *side), std::runtime_error);
  EXPECT_EQ(learner.Join(), 0);
  EXPECT_EQ(evaluator.Join(), 0);
}

// Latest metrics snapshot per source, from the run's metrics topic.
class MetricsLog {
 public:
  explicit MetricsLog(transport::Participant& p)
      : sub_(p, [this](proto::Metrics&& m, const transport::SampleMeta&) {
          std::lock_guard lock(mu_);
          latest_[m.source()] = std::move(m);
        }) {}
  std::optional<proto::Metrics> Of(const std::string& source) {
    std::lock_guard lock(mu_);
    auto it = latest_.find(source);
    if (it == latest_.end()) return std::nullopt;
    return it->second;
  }

 private:
  std::mutex mu_;
  std::map<std::string, proto::Metrics> latest_;
  transport::Subscriber<proto::Metrics> sub_;
};

// A second learner of the run id with its own run folder (as on another host: the run
// lock cannot see it) hears the first one announce itself on the metrics topic and steps
// down before it takes or publishes anything; the first goes on and ignores it.
TEST(OwnershipTest, ALearnerOfTheRunElsewhereStepsDownNamingTheHolder) {
  SmallRun run;
  run.config().learner_service.ownership_probe_s = 1.0;
  auto side = run.Join();
  MetricsLog metrics(*side);
  transport::Subscriber<proto::ActorWeights> weights(*side);
  transport::Publisher<proto::TransitionBatch> batches(*side);
  RunningApp<LearnerApp> first(run.config(), *side);
  ASSERT_TRUE(Eventually([&] { return metrics.Of("learner").has_value(); }));
  const std::string holder = metrics.Of("learner")->sender().incarnation();

  RunConfig elsewhere = run.config();
  elsewhere.run_root = (std::filesystem::path(run.config().run_root) / "other_host").string();
  auto elsewhere_side = run.Join();
  const auto start = std::chrono::steady_clock::now();
  int rc = -1;
  {
    LearnerApp second(elsewhere, *elsewhere_side);
    ASSERT_TRUE(batches.Publish(run.Batch("w", 1, 16)));
    rc = second.Run();
  }
  EXPECT_EQ(rc, kExitNotOwner);
  EXPECT_LT(std::chrono::steady_clock::now() - start, 5s) << "steps down within seconds";
  for (const proto::ActorWeights& w : weights.Take()) {
    EXPECT_EQ(w.sender().incarnation(), holder) << "the second learner published weights";
  }
  EXPECT_FALSE(std::filesystem::exists(std::filesystem::path(elsewhere.RunDir()) / "checkpoints" /
                                       rl::CheckpointRotation::FileName(0)))
      << "no checkpoint from the one that stepped down";
  EXPECT_FALSE(first.Finished(0ms)) << "the first learner goes on";
  EXPECT_EQ(first.Join(), 0);
}

// The earlier one wins whichever starts listening first: the first learner, hearing a
// later one, neither steps down nor stops.
TEST(OwnershipTest, TheEarlierLearnerIgnoresALaterOne) {
  SmallRun run;
  auto side = run.Join();
  RunningApp<LearnerApp> first(run.config(), *side);
  std::this_thread::sleep_for(50ms);
  RunConfig elsewhere = run.config();
  elsewhere.run_root = (std::filesystem::path(run.config().run_root) / "other_host").string();
  elsewhere.learner_service.ownership_probe_s = 0;  // it does not wait: both run a while
  RunningApp<LearnerApp> second(elsewhere, *side);
  EXPECT_TRUE(second.Finished(5s)) << "the later learner steps down";
  EXPECT_EQ(second.Join(), kExitNotOwner);
  EXPECT_FALSE(first.Finished(300ms));
  EXPECT_EQ(first.Join(), 0);
}

TEST(OwnershipTest, LearnerResumedFromAForgedCheckpointDoesNotCaptureTheWorkers) {
  SmallRun run;
  auto side = run.Join();
  MetricsLog metrics(*side);
  auto learner_side = run.Join();
  RunningApp<LearnerApp> learner(run.config(), *learner_side);
  auto worker_side = run.Join();
  RunningApp<WorkerApp> worker(run.config(), *worker_side);
  ASSERT_TRUE(Eventually([&] {
    auto m = metrics.Of("worker-0");
    return m && MetricValue(*m, metric::kPolicyVersion) >= 1;
  }));

  // The rogue: same run id, its own run folder (so the run's lock cannot stop it), a
  // checkpoint claiming 1e9 updates.
  RunConfig rogue_config = run.config();
  rogue_config.run_root = run.config().run_root + "_rogue";
  // Not listening first: it publishes before it hears the learner and steps down.
  rogue_config.learner_service.ownership_probe_s = 0;
  testing::ForgeCheckpoint(rogue_config, 1'000'000'000, [](proto::Checkpoint& c) {
    c.mutable_learner()->set_updates(1'000'000'000);
  });
  auto rogue_side = run.Join();
  {
    RunningApp<LearnerApp> rogue(rogue_config, *rogue_side);
    ASSERT_TRUE(Eventually([&] {
      auto m = metrics.Of("worker-0");
      return m && MetricValue(*m, metric::kForeignWeights) >= 1;
    })) << "the worker must have heard the rogue and refused it";
    std::this_thread::sleep_for(300ms);
    auto m = metrics.Of("worker-0");
    ASSERT_TRUE(m);
    EXPECT_LT(MetricValue(*m, metric::kPolicyVersion), 1e9) << "captured by the rogue";
    EXPECT_EQ(rogue.Join(), kExitNotOwner);
  }
  std::filesystem::remove_all(rogue_config.run_root);
  // Still acting for the real learner.
  auto m = metrics.Of("learner");
  ASSERT_TRUE(m);
  EXPECT_EQ(m->sender().role(), "learner");
  EXPECT_EQ(m->sender().pid(), static_cast<std::uint32_t>(::getpid()));
  EXPECT_EQ(m->sender().incarnation().size(), 32u);
  EXPECT_EQ(worker.Join(), 0);
  EXPECT_EQ(learner.Join(), 0);
}

TEST(OwnershipTest, TwoEvaluatorsOfOneRunIdAnswerAsTwoSenders) {
  SmallRun run;
  RunConfig other = run.config();
  other.run_root = run.config().run_root + "_other";
  auto a_side = run.Join();
  auto b_side = run.Join();
  RunningApp<EvaluatorApp> a(run.config(), *a_side);
  RunningApp<EvaluatorApp> b(other, *b_side);
  auto client_side = run.Join();
  transport::PolicyClient client(*client_side, "pull-test");
  // Both answer once both are discovered; on a loaded machine the second may match after
  // the first call's settle window, so ask again (what pull's user would do) up to 5 times.
  std::set<std::string> senders;
  for (int attempt = 0; attempt < 5 && senders.size() < 2; ++attempt) {
    for (const auto& r : client.CallAll(proto::PolicyRequest(), 5s, 1500ms)) {
      senders.insert(r.sender().incarnation());
    }
  }
  EXPECT_EQ(senders.size(), 2u) << "pull must be able to tell the two apart";
  EXPECT_EQ(a.Join(), 0);
  EXPECT_EQ(b.Join(), 0);
  std::filesystem::remove_all(other.run_root);
}

}  // namespace
}  // namespace softarm::services
