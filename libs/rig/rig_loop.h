// The per-step logic of softarm-rig, without DDS and without real time: which client
// commands the arm, the watchdog, the e-stop latch, the envelope, stale measurements and
// driver faults, and the RigState of every step (proto/rig.proto holds the semantics).
//
// - One active client at a time: the first command while none is active makes its
//   sender (by incarnation) the client; others' commands are refused and counted. A
//   command with `last`, the watchdog (no command of the client for rig.watchdog_ms) and
//   an e-stop release the client.
// - Without a client the rig HOLDS: the last applied command (rig.safe_mode hold) or
//   rig.safe_command_mm (command), through the envelope's rate limit.
// - E-stop (a RigControl ESTOP, or EStop() from a signal) is latched: from the next
//   Plan() on, the safe command, status ESTOPPED, every command refused, until RELEASE.
// - A driver fault (a `fault` line, an exit, garbage) or rig.max_stale_steps stale
//   measurements in a row make the rig FAULT, for good: nothing more is sent.
//
// Contract: not thread-safe (the service guards it with one mutex). Plan() and Finish()
// alternate, one pair per control step; commands and controls may be offered at any
// time between them. Nothing blocks or throws.
#ifndef SOFTARM_LIBS_RIG_RIG_LOOP_H_
#define SOFTARM_LIBS_RIG_RIG_LOOP_H_

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "libs/rig/driver_protocol.h"
#include "libs/rig/rig_settings.h"
#include "libs/util/result.h"
#include "proto/rig.pb.h"

namespace softarm::rig {

// What one control step sends.
struct StepPlan {
  std::uint64_t seq = 0;
  bool send = false;  // false once FAULT: the driver is not used any more
  Commands applied{};
  proto::RigState::Status status = proto::RigState::HOLDING;
  std::string status_text;
  std::string client_incarnation;
  std::uint64_t client_seq = 0;
};

class RigLoop {
 public:
  using Clock = std::chrono::steady_clock;

  RigLoop(const RigSettings& settings, const Envelope& envelope, proto::ProcessIdentity identity);

  // A command that passed the wire's validator, received at `arrival`. True when it is
  // taken (the active client's, or it makes its sender the client).
  bool OfferCommand(const proto::RigCommand& command, Clock::time_point arrival);
  // ESTOP latches, RELEASE unlatches.
  void OfferControl(const proto::RigControl& control);
  void EStop(const std::string& reason);
  void Release(const std::string& reason);
  // Lets the active client go (the rig stops): the next Plan() HOLDS with `reason`.
  void ReleaseClient(const std::string& reason);
  // Commands the wire refused (malformed, forged): counted as refused.
  void CountRejected(std::uint64_t n) {
    counters_.set_refused_commands(counters_.refused_commands() + n);
  }

  // Lock-step pacing: a step is due for a new command of the client, or for a change
  // the clients must see (e-stop, release, the watchdog, a command refused meanwhile).
  bool LockStepDue(Clock::time_point now) const;
  // When the active client's watchdog expires (nullopt without a client).
  std::optional<Clock::time_point> WatchdogDeadline() const;

  StepPlan Plan(Clock::time_point now);
  // The step's outcome: the driver's reply to plan.seq (or its error; Unavailable is a
  // stale measurement), when the command went out and the round trip.
  proto::RigState Finish(const StepPlan& plan, const util::Result<DriverReply>& reply,
                         std::int64_t sent_time_ns, double driver_latency_s);
  // The driver failed before it could be asked (Start or Send): FAULT with `error`.
  void Fail(const util::Error& error);

  bool faulted() const { return faulted_; }
  const std::string& fault_reason() const { return fault_reason_; }
  bool estopped() const { return estop_; }
  bool has_client() const { return active_.has_value(); }
  const proto::RigCounters& counters() const { return counters_; }
  const Commands& last_applied() const { return held_; }
  // The safe command now: the held one or rig.safe_command_mm.
  Commands SafeCommand() const;
  // What happened since the last call, one line each, for the log.
  std::vector<std::string> TakeEvents();

 private:
  struct Client {
    std::string incarnation;
    std::string name;
    Clock::time_point last_arrival;
    std::uint64_t last_seq = 0;
    std::uint64_t applied_seq = 0;
    bool applied_any = false;
  };
  void Event(std::string line);
  void SetFault(std::string reason);

  const RigSettings settings_;
  const Envelope envelope_;
  const proto::ProcessIdentity identity_;
  proto::RigCounters counters_;
  std::optional<Client> active_;
  std::optional<proto::RigCommand> pending_;  // the client's newest command not yet applied
  bool estop_ = false;
  std::string estop_reason_;
  std::string hold_reason_ = "no client";
  bool event_due_ = false;  // lock-step: something the clients must see
  bool faulted_ = false;
  std::string fault_reason_;
  int stale_run_ = 0;
  std::uint64_t control_seq_ = 0;
  std::uint64_t next_seq_ = 0;
  Commands held_{};
  std::vector<std::string> events_;
  std::string last_refusal_;  // the last refusal logged
};

}  // namespace softarm::rig

#endif  // SOFTARM_LIBS_RIG_RIG_LOOP_H_
