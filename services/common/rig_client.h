// A client of a run's `softarm-rig` (proto/rig.proto): what `softarm drive`, `softarm rig`
// and `softarm calibrate --rig` use to command the arm and read what it did.
//
// Contract
// - What it does: on a transport::Participant of the run, publishes RigCommand and
//   RigControl with its own ProcessIdentity (role "cli", a fresh incarnation per client)
//   and reads RigState. The rig serves one client at a time; this client becomes it with
//   its first command while none is active. It follows the first rig incarnation it
//   hears and ignores (counts) states of any other.
//   * Step(): lock-step. Publishes client_seq k and waits for the state that carries this
//     incarnation and k (with `--rig.realtime false` the rig steps once per command; with
//     realtime on the first state of the step that applied k).
//   * Send() streams a command without waiting; Latest() is the newest state heard.
//   * Finish() sends the last commands again with last=true: the rig releases this
//     client and holds at once instead of waiting for its watchdog.
//   * EStop()/Release() publish a RigControl (control_seq from 1) and wait for the state
//     that acknowledges it (RigState.control_seq, and the status it implies).
// - What blocks: WaitForRig(), Step(), EStop(), Release() up to their timeout; Send()
//   and Finish() at most the topic's max_blocking (20 ms).
// - What fails, as values (util::Result): no rig in time -> kUnavailable; a Step's answer
//   not in time -> kUnavailable naming the client_seq (or kBusy when the rig was heard
//   serving another client); a state with status FAULT or ESTOPPED while stepping, or
//   HOLDING that lets this client go (its watchdog) -> kUnavailable naming the rig's
//   status and status_text; commands that are not six
//   finite values -> kBadInput; a command the transport could not send -> kUnavailable.
// - Threading: one thread at a time (the state subscriber is polled by the caller).
#ifndef SOFTARM_SERVICES_COMMON_RIG_CLIENT_H_
#define SOFTARM_SERVICES_COMMON_RIG_CLIENT_H_

#include <chrono>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "libs/transport/pubsub.h"
#include "libs/util/result.h"
#include "proto/identity.pb.h"
#include "proto/rig.pb.h"

namespace softarm::services {

class RigClient {
 public:
  // `name` is the client's name on the wire ("drive-1234").
  RigClient(transport::Participant& participant, const std::string& name);
  RigClient(const RigClient&) = delete;
  RigClient& operator=(const RigClient&) = delete;

  const proto::ProcessIdentity& identity() const { return identity_; }

  // OK once a RigState has been heard, or once the rig's endpoints are matched (the
  // command topic's reader and the state topic's writer: a lock-step rig is silent until
  // commanded). Commands published before the rig's reader matched would be lost, so
  // call this before the first Step().
  util::Status WaitForRig(std::chrono::milliseconds timeout);

  // Sends `commands_mm` (six chamber commands) and returns the rig's answer to it.
  util::Result<proto::RigState> Step(std::span<const double> commands_mm,
                                     std::chrono::milliseconds timeout);
  // Sends without waiting for the answer (streaming); the client_seq it got.
  util::Result<std::uint64_t> Send(std::span<const double> commands_mm);
  // Drains the states heard so far and returns the newest (of the followed rig).
  std::optional<proto::RigState> Latest();
  // Every state of the followed rig heard since the last call (drains), oldest first;
  // Step(), EStop() and Release() consume the states they read.
  std::vector<proto::RigState> TakeStates();
  // last=true with the last commands sent; nothing to do when none was sent.
  util::Status Finish();

  // Latches the rig's e-stop / releases it, and waits for the acknowledgment.
  util::Result<proto::RigState> EStop(const std::string& reason, std::chrono::milliseconds timeout);
  util::Result<proto::RigState> Release(const std::string& reason,
                                        std::chrono::milliseconds timeout);

  // The next client_seq (the number of commands sent).
  std::uint64_t next_seq() const { return next_seq_; }
  // The rig's state that ended the last failed Step() (FAULT, ESTOPPED, HOLDING), if a
  // state did; cleared by every Step().
  const std::optional<proto::RigState>& stopped_by() const { return stopped_by_; }
  // States of a rig incarnation other than the followed one (a second rig in the run).
  std::uint64_t foreign_states() const { return foreign_states_; }

 private:
  using Clock = std::chrono::steady_clock;

  util::Status Publish(std::span<const double> commands_mm, bool last);
  // One state: into pending_ and latest_ when it is the followed rig's.
  void Accept(proto::RigState&& state);
  // Takes the pending states (Accept each).
  void Drain();
  // Whether a HOLDING state is the rig letting this client go (watchdog, last).
  bool ReleasesMe(const proto::RigState& state) const;
  // Waits for one state, at most until `deadline` (and kPoll), and Accepts it.
  void WaitForState(Clock::time_point deadline);
  util::Result<proto::RigState> Control(proto::RigControl::Action action, const std::string& reason,
                                        std::chrono::milliseconds timeout);

  proto::ProcessIdentity identity_;
  transport::Publisher<proto::RigCommand> commands_;
  transport::Publisher<proto::RigControl> controls_;
  transport::Subscriber<proto::RigState> states_;
  std::string rig_incarnation_;  // the followed rig; empty until one is heard
  std::optional<proto::RigState> latest_;
  std::optional<proto::RigState> stopped_by_;
  std::vector<proto::RigState> pending_;
  std::vector<double> last_commands_;
  std::uint64_t next_seq_ = 0;
  std::uint64_t next_control_seq_ = 1;
  std::uint64_t foreign_states_ = 0;
  // Finish() sent and no command answered since: the rig's "done" (a release of the ended
  // session) is expected whenever it arrives, and not an error of the next Step().
  bool finished_ = false;
};

// "ACTIVE", "HOLDING", "ESTOPPED", "FAULT" (or "UNSPECIFIED").
std::string RigStatusName(proto::RigState::Status status);

}  // namespace softarm::services

#endif  // SOFTARM_SERVICES_COMMON_RIG_CLIENT_H_
