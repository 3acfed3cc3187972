// Helpers of the service-app tests: a tiny, fast RunConfig over the in-process transport
// in a fresh run folder, an app running on its own thread, and the messages a test plays
// on the other side of the wire.
//
// Contract: SmallRun() makes a run folder under the temp directory named after the test
// and the process (removed by ~SmallRun), and settings small enough that learning,
// checkpointing and evaluation take milliseconds; every participant it creates shares
// the run's in-process topics and nothing else. RunningApp starts App::Run() on a thread
// and Stop()s and joins it in its destructor; Join() returns Run()'s result. Eventually()
// polls a condition for up to a few seconds.
#ifndef SOFTARM_TESTS_SERVICES_APP_TEST_SUPPORT_H_
#define SOFTARM_TESTS_SERVICES_APP_TEST_SUPPORT_H_

#include <gtest/gtest.h>
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <filesystem>
#include <functional>
#include <future>
#include <memory>
#include <random>
#include <string>
#include <thread>

#include "libs/agent/rollout.h"
#include "libs/agent/trainer.h"
#include "libs/nn/network_codec.h"
#include "libs/rl/checkpoint.h"
#include "libs/rl/checkpoint_rotation.h"
#include "libs/rl/learner.h"
#include "libs/transport/pubsub.h"
#include "libs/util/atomic_file.h"
#include "libs/wire/limits.h"
#include "libs/wire/sample_messages.h"
#include "proto/checkpoint.pb.h"
#include "services/common/run_config.h"

namespace softarm::services::testing {

class SmallRun {
 public:
  SmallRun() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    // Built piecewise: GCC 12 warns (-Wrestrict, falsely) on "s" + std::to_string(...).
    std::string run_id = "s";
    run_id += std::to_string(::getpid());
    run_id += '_';
    for (char c : std::string(info->name())) {
      run_id += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
    }
    run_id = run_id.substr(0, 60);
    std::string folder = "softarm_services_";
    folder += run_id;
    root_ = std::filesystem::temp_directory_path() / folder;
    std::filesystem::remove_all(root_);

    config_.run_id = run_id;
    config_.run_root = root_.string();
    config_.metrics_period_s = 0.05;
    config_.transport.backend = transport::Backend::kInProcess;
    config_.trainer = *agent::TrainerPreset("default");
    agent::TrainerSettings& t = config_.trainer;
    t.learner.actor_hidden = {8, 8};
    t.learner.critic_hidden = {8, 8};
    t.learner.batch_size = 8;
    t.learner.replay.capacity = 4096;
    t.learner.fit_replay_to_memory = false;
    t.rate_limiter.min_size_to_sample = 64;
    t.rate_limiter.samples_per_insert = 2.0;
    t.rate_limiter.error_buffer = 64.0;
    t.rollout.num_envs = 2;
    t.eval.heldout_count = 2;
    t.eval.position_steps = 20;
    t.eval.steady_state_window = 5;
    t.eval.include_curves = false;
    t.eval.keep_traces = false;
    t.eval.settle_steps = 2;
    t.eval.tracking_speed_mm_per_step = 20.0;
    config_.learner_service.publish_every_updates = 4;
    config_.learner_service.checkpoint_every_updates = 1'000'000;
    config_.learner_service.checkpoint_every_s = 1e6;
    config_.learner_service.ownership_probe_s = 0.2;
    config_.worker.batch_transitions = 16;
    config_.worker.credit_timeout_s = 60.0;
    config_.evaluator.baseline = false;
  }
  ~SmallRun() { std::filesystem::remove_all(root_); }
  SmallRun(const SmallRun&) = delete;
  SmallRun& operator=(const SmallRun&) = delete;

  RunConfig& config() { return config_; }
  std::filesystem::path dir() const { return root_ / config_.run_id; }
  // A participant on this run's in-process topics (the "other side" of a test).
  std::unique_ptr<transport::Participant> Join() const {
    transport::TransportSettings s = config_.transport;
    s.run_id = config_.run_id;
    return transport::CreateParticipant(s);
  }

  // Actor weights `version` of the configured architecture, seeded by `seed`.
  proto::ActorWeights Weights(std::uint64_t version, std::uint64_t seed = 1) const {
    const agent::TrainerSettings& t = config_.trainer;
    nn::Mlp actor = agent::MakeActor(env::ObservationSize(t.env.observation), env::kActionDim,
                                     t.learner.actor_hidden, t.learner.actor_anchor_keep);
    std::mt19937_64 rng(seed);
    actor.Initialize(rng, t.learner.final_layer_init);
    proto::ActorWeights w;
    w.set_schema_version(wire::kSchemaVersion);
    w.set_version(version);
    w.set_learner_id("test");
    *w.mutable_actor() = nn::MlpToProto(actor);
    return w;
  }

  // A batch of `count` valid transitions of the environment's widths.
  proto::TransitionBatch Batch(const std::string& worker, std::uint64_t seq,
                               std::uint32_t count) const {
    return wire::SampleTransitionBatch(
        worker, seq, count, env::ObservationSize(config_.trainer.env.observation), env::kActionDim);
  }

 private:
  std::filesystem::path root_;
  RunConfig config_;
};

template <class App>
class RunningApp {
 public:
  template <class... Args>
  explicit RunningApp(Args&&... args) : app_(std::forward<Args>(args)...) {
    result_ = std::async(std::launch::async, [this] { return app_.Run(); });
  }
  ~RunningApp() {
    if (result_.valid()) Join();
  }
  App& app() { return app_; }
  // Stops the app and returns what Run() returned.
  int Join() {
    app_.Stop();
    return result_.get();
  }
  // Waits (without stopping it) for Run() to return by itself, up to `timeout`.
  bool Finished(std::chrono::milliseconds timeout) {
    return result_.wait_for(timeout) == std::future_status::ready;
  }

 private:
  App app_;
  std::future<int> result_;
};

inline bool Eventually(const std::function<bool()>& condition,
                       std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!condition()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return true;
}

// Writes <run>/checkpoints/learner-<file_updates>.ckpt: a real checkpoint of a fresh
// learner of `config`, changed by `mutate` and framed again with a correct CRC (what an
// attacker with a text editor and zlib makes). ADD_FAILUREs on any problem.
inline void ForgeCheckpoint(const RunConfig& config, std::int64_t file_updates,
                            const std::function<void(proto::Checkpoint&)>& mutate) {
  rl::Learner learner(config.trainer.learner);
  const std::filesystem::path dir = std::filesystem::path(config.RunDir()) / "checkpoints";
  std::filesystem::create_directories(dir);
  const std::string real = (dir / "real.tmp").string();
  if (const util::Status saved = learner.SaveCheckpoint(real); !saved.ok()) {
    return ADD_FAILURE() << saved.error().message(), void();
  }
  auto bytes = util::ReadFile(real);
  std::filesystem::remove(real);
  if (!bytes.ok()) return ADD_FAILURE() << bytes.error().message(), void();
  const util::Result<util::Unframed> unframed = rl::UnframeCheckpoint(*bytes);
  if (!unframed.ok()) return ADD_FAILURE() << unframed.error().message(), void();
  const std::string_view message = unframed->message, raw = unframed->trailer;
  proto::Checkpoint ckpt;
  if (!ckpt.ParseFromArray(message.data(), static_cast<int>(message.size()))) {
    return ADD_FAILURE() << "checkpoint does not parse", void();
  }
  mutate(ckpt);
  const std::string forged = rl::FrameCheckpoint(ckpt.SerializeAsString(), raw.size(),
                                                 [&](std::string* out) { out->append(raw); });
  if (const util::Status written = util::WriteFileAtomically(
          (dir / rl::CheckpointRotation::FileName(file_updates)).string(), forged);
      !written.ok()) {
    ADD_FAILURE() << written.error().message();
  }
}

// The newest value of counter or gauge `name` in `m`, or -1 when absent.
inline double MetricValue(const proto::Metrics& m, const std::string& name) {
  for (const auto& c : m.counters()) {
    if (c.name() == name) return static_cast<double>(c.value());
  }
  for (const auto& g : m.gauges()) {
    if (g.name() == name) return g.value();
  }
  return -1;
}

}  // namespace softarm::services::testing

#endif  // SOFTARM_TESTS_SERVICES_APP_TEST_SUPPORT_H_
