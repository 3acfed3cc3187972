// A stand-in for `softarm-rig` in tests of its clients (RigClient, `softarm drive`,
// `softarm rig`, `calibrate --rig`): a thread on the in-process transport that answers
// RigCommands lock-step as proto/rig.proto says a rig does, with faults on demand.
//
// Contract: FakeRig(settings) joins the run's in-process topics and answers until
// destroyed (the destructor stops and joins its thread). One client at a time: the first
// command while none is active takes the rig; others' commands are refused (counted,
// and answered with nothing). Each command of the active client is one step: a RigState
// with its incarnation and client_seq, applied = the command clamped to the arm's
// bounds, tip = the arm model's tip of the applied lengths (plus `tip_offset`). `last`
// releases the client (a HOLDING state). ESTOP latches (an ESTOPPED state acknowledging
// its control_seq; commands refused, each with an ESTOPPED state, until RELEASE,
// acknowledged with a HOLDING state), as docs/rig.md's lock-step rig does.
// Faults on demand: after `fault_after` steps every command is answered FAULT; after
// `silent_after` steps nothing is answered; after `estop_after` steps the rig e-stops
// itself as an operator would. With `realtime` it steps every `period` instead, with the
// newest command of its client (holding the last one when none came), and publishes a
// state every step whether or not a client is active, as `--rig.realtime true` does.
#ifndef SOFTARM_TESTS_SERVICES_FAKE_RIG_H_
#define SOFTARM_TESTS_SERVICES_FAKE_RIG_H_

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "libs/arm/arm_params.h"
#include "libs/arm/pcc_model.h"
#include "libs/transport/pubsub.h"
#include "libs/wire/limits.h"
#include "proto/rig.pb.h"
#include "services/common/process_identity.h"

namespace softarm::services::testing {

struct FakeRigSettings {
  transport::TransportSettings transport;  // backend kInProcess, the run's id
  arm::ArmParams arm;
  Eigen::Vector3d tip_offset = Eigen::Vector3d::Zero();
  std::uint64_t fault_after = std::numeric_limits<std::uint64_t>::max();
  std::uint64_t silent_after = std::numeric_limits<std::uint64_t>::max();
  std::uint64_t estop_after = std::numeric_limits<std::uint64_t>::max();
  // After this many steps the next command finds the client let go by the watchdog (as
  // after a stall of the rig): a HOLDING state naming it, the command not carried out.
  std::uint64_t watchdog_after = std::numeric_limits<std::uint64_t>::max();
  bool realtime = false;
  std::chrono::milliseconds period{10};
};

class FakeRig {
 public:
  explicit FakeRig(FakeRigSettings settings)
      : settings_(std::move(settings)),
        model_(settings_.arm),
        identity_(MakeProcessIdentity("rig", "rig")),
        participant_(transport::CreateParticipant(settings_.transport)),
        commands_(*participant_),
        controls_(*participant_),
        states_(*participant_),
        hold_(Filled(settings_.arm.initial_length_mm)),
        thread_([this] { Loop(); }) {}
  ~FakeRig() {
    stop_ = true;
    thread_.join();
  }
  FakeRig(const FakeRig&) = delete;
  FakeRig& operator=(const FakeRig&) = delete;

  std::uint64_t steps() const { return steps_; }
  std::uint64_t refused() const { return refused_; }
  std::uint64_t estops() const { return estops_; }
  bool client_active() const {
    std::lock_guard<std::mutex> lock(mu_);
    return !active_.empty();
  }
  // Publishes a state of its own now (what a rig says between two commands).
  void Announce(proto::RigState::Status status, const std::string& text) {
    std::lock_guard<std::mutex> lock(mu_);
    Publish(State(status, text));
  }
  // Every command the rig applied, in order.
  std::vector<std::vector<double>> applied() const {
    std::lock_guard<std::mutex> lock(mu_);
    return applied_;
  }

 private:
  static std::array<double, 6> Filled(double v) {
    std::array<double, 6> a;
    a.fill(v);
    return a;
  }

  proto::RigState State(proto::RigState::Status status, const std::string& text) {
    proto::RigState s;
    s.set_schema_version(wire::kSchemaVersion);
    *s.mutable_sender() = identity_;
    s.set_step(step_seq_);
    s.set_status(status);
    s.set_status_text(text);
    for (int k = 0; k < 6; ++k) s.add_applied_mm(hold_[k]);
    s.set_sent_time_ns(std::chrono::duration_cast<std::chrono::nanoseconds>(
                           std::chrono::system_clock::now().time_since_epoch())
                           .count());
    s.set_control_step_s(0.01);
    s.set_control_seq(control_seq_);
    proto::RigCounters* c = s.mutable_counters();
    c->set_steps(steps_);
    c->set_refused_commands(refused_);
    c->set_estops(estops_);
    c->set_driver_faults(faults_);
    return s;
  }

  void Publish(const proto::RigState& s) {
    states_.Publish(s);
    ++step_seq_;
  }

  // Whether `c` is the active client's (taking the rig when none is active).
  bool Admit(const proto::RigCommand& c) {
    if (estopped_) {
      ++refused_;
      return false;
    }
    if (active_.empty()) active_ = c.sender().incarnation();
    if (c.sender().incarnation() != active_) {
      ++refused_;
      return false;
    }
    return true;
  }

  // One realtime tick: the newest admitted command (or the hold), published either way.
  void Tick(const std::optional<proto::RigCommand>& newest) {
    std::lock_guard<std::mutex> lock(mu_);
    if (newest) {
      Apply(*newest);
      return;
    }
    proto::RigState s = State(estopped_         ? proto::RigState::ESTOPPED
                              : active_.empty() ? proto::RigState::HOLDING
                                                : proto::RigState::ACTIVE,
                              "");
    if (!active_.empty()) {
      s.set_client_incarnation(active_);
      s.set_client_seq(last_seq_);
    }
    AddTip(&s);
    Publish(s);
  }

  void AddTip(proto::RigState* s) const {
    const Eigen::Vector3d tip =
        model_.Tip(Eigen::Map<const arm::Lengths>(hold_.data())) + settings_.tip_offset;
    for (int k = 0; k < 3; ++k) s->add_tip_mm(tip[k]);
  }

  void Handle(const proto::RigCommand& c) {
    std::lock_guard<std::mutex> lock(mu_);
    if (Admit(c)) {
      Apply(c);
    } else if (estopped_) {
      // Lock-step, a command refused under the e-stop is a step the client must see.
      Publish(State(proto::RigState::ESTOPPED, "e-stop latched"));
    }
  }

  void Apply(const proto::RigCommand& c) {
    if (steps_ >= settings_.silent_after) return;
    if (steps_ >= settings_.fault_after) {
      ++faults_;
      Publish(State(proto::RigState::FAULT, "driver exited with status 1"));
      return;
    }
    if (steps_ >= settings_.watchdog_after && !tripped_) {
      tripped_ = true;
      active_.clear();
      Publish(State(proto::RigState::HOLDING, "watchdog: no command from " + c.sender().name() +
                                                  " (" + c.sender().incarnation().substr(0, 8) +
                                                  ") for 143 ms"));
      return;
    }
    if (steps_ >= settings_.estop_after) {
      estopped_ = true;
      ++estops_;
      active_.clear();
      Publish(State(proto::RigState::ESTOPPED, "e-stop: operator"));
      return;
    }
    for (int k = 0; k < 6; ++k) {
      hold_[k] =
          std::clamp(c.commands_mm(k), settings_.arm.min_length_mm, settings_.arm.max_length_mm);
    }
    applied_.emplace_back(hold_.data(), hold_.data() + 6);
    ++steps_;
    proto::RigState s = State(c.last() ? proto::RigState::HOLDING : proto::RigState::ACTIVE,
                              c.last() ? "client done" : "");
    s.set_client_incarnation(c.sender().incarnation());
    s.set_client_seq(c.client_seq());
    last_seq_ = c.client_seq();
    AddTip(&s);
    s.set_driver_latency_s(0.0001);
    if (c.last()) active_.clear();
    Publish(s);
  }

  void Handle(const proto::RigControl& c) {
    std::lock_guard<std::mutex> lock(mu_);
    control_seq_ = c.control_seq();
    if (c.action() == proto::RigControl::ESTOP) {
      estopped_ = true;
      ++estops_;
      active_.clear();
      Publish(State(proto::RigState::ESTOPPED, "e-stop: " + c.reason()));
    } else {
      estopped_ = false;
      Publish(State(proto::RigState::HOLDING, "released"));
    }
  }

  void Loop() {
    if (settings_.realtime) {
      auto next = std::chrono::steady_clock::now();
      while (!stop_) {
        next += settings_.period;
        std::this_thread::sleep_until(next);
        for (const proto::RigControl& c : controls_.Take()) Handle(c);
        std::optional<proto::RigCommand> newest;
        for (proto::RigCommand& c : commands_.Take()) {
          std::lock_guard<std::mutex> lock(mu_);
          if (Admit(c)) newest = std::move(c);
        }
        Tick(newest);
      }
      return;
    }
    while (!stop_) {
      for (const proto::RigControl& c : controls_.Take()) Handle(c);
      std::vector<proto::RigCommand> got = commands_.Take();
      if (got.empty()) {
        if (auto one = commands_.WaitFor(std::chrono::milliseconds(2))) got.push_back(*one);
      }
      for (const proto::RigCommand& c : got) Handle(c);
    }
  }

  const FakeRigSettings settings_;
  const arm::PccModel model_;
  const proto::ProcessIdentity identity_;
  std::unique_ptr<transport::Participant> participant_;
  transport::Subscriber<proto::RigCommand> commands_;
  transport::Subscriber<proto::RigControl> controls_;
  transport::Publisher<proto::RigState> states_;
  mutable std::mutex mu_;
  std::string active_;
  bool estopped_ = false;
  bool tripped_ = false;
  std::array<double, 6> hold_;
  std::vector<std::vector<double>> applied_;
  std::uint64_t step_seq_ = 0;
  std::uint64_t control_seq_ = 0;
  std::uint64_t last_seq_ = 0;
  std::atomic<std::uint64_t> steps_{0};
  std::atomic<std::uint64_t> refused_{0};
  std::atomic<std::uint64_t> estops_{0};
  std::uint64_t faults_ = 0;
  std::atomic<bool> stop_{false};
  std::thread thread_;  // last: starts after everything above exists
};

}  // namespace softarm::services::testing

#endif  // SOFTARM_TESTS_SERVICES_FAKE_RIG_H_
