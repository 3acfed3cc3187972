#include "services/common/rig_client.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <thread>

#include "libs/wire/limits.h"
#include "libs/wire/rig.h"
#include "services/common/process_identity.h"

namespace softarm::services {
namespace {

// States kept for TakeStates() before the oldest are dropped (40 s at 100 Hz): a
// caller that never takes them must not grow memory without bound.
constexpr std::size_t kMaxPendingStates = 4096;
// A Step() that hears this many states of another client's commands gives up at once
// (kBusy): the rig serves that client and refuses this one's.
constexpr int kOtherClientStates = 3;
// After the rig's endpoints matched without a state heard: DDS discovery is asymmetric
// (the rig's reader may not know this writer yet), so give it a moment before the first
// command, which would otherwise be lost (docs: libs/transport/qos.cc, transitions).
constexpr std::chrono::milliseconds kDiscoveryGrace(250);
// How long one wait on the state topic lasts before the deadline is checked again.
constexpr std::chrono::milliseconds kPoll(20);

std::string Ms(std::chrono::milliseconds d) { return std::to_string(d.count()) + " ms"; }

util::Status CheckCommands(std::span<const double> commands_mm) {
  if (commands_mm.size() != wire::kRigChambers) {
    return util::BadInput("a rig command is " + std::to_string(wire::kRigChambers) +
                          " chamber values, got " + std::to_string(commands_mm.size()));
  }
  for (std::size_t k = 0; k < commands_mm.size(); ++k) {
    if (!std::isfinite(commands_mm[k]) || std::abs(commands_mm[k]) > wire::kMaxGeometryMm) {
      return util::BadInput("chamber command c" + std::to_string(k + 1) + " = " +
                            std::to_string(commands_mm[k]) + " is not a finite length in mm");
    }
  }
  return util::OkStatus();
}

bool Halted(const proto::RigState& s) {
  return s.status() == proto::RigState::FAULT || s.status() == proto::RigState::ESTOPPED;
}

std::string StatusLine(const proto::RigState& s) {
  std::string line = RigStatusName(s.status());
  if (!s.status_text().empty()) line += ": " + s.status_text();
  return line;
}

// The error of a step the rig ended: "the rig <what> at step N: <status line>".
util::Error Stopped(const proto::RigState& s, const char* what) {
  return util::Unavailable("the rig " + std::string(what) + " at step " + std::to_string(s.step()) +
                           ": " + StatusLine(s));
}

}  // namespace

std::string RigStatusName(proto::RigState::Status status) {
  switch (status) {
    case proto::RigState::ACTIVE:
      return "ACTIVE";
    case proto::RigState::HOLDING:
      return "HOLDING";
    case proto::RigState::ESTOPPED:
      return "ESTOPPED";
    case proto::RigState::FAULT:
      return "FAULT";
    default:
      return "UNSPECIFIED";
  }
}

RigClient::RigClient(transport::Participant& participant, const std::string& name)
    : identity_(MakeProcessIdentity("cli", name)),
      commands_(participant),
      controls_(participant),
      states_(participant) {}

void RigClient::Accept(proto::RigState&& s) {
  if (rig_incarnation_.empty()) rig_incarnation_ = s.sender().incarnation();
  if (s.sender().incarnation() != rig_incarnation_) {
    ++foreign_states_;
    return;
  }
  latest_ = s;
  if (pending_.size() >= kMaxPendingStates) pending_.erase(pending_.begin());
  pending_.push_back(std::move(s));
}

void RigClient::Drain() {
  for (proto::RigState& s : states_.Take()) Accept(std::move(s));
}

void RigClient::WaitForState(Clock::time_point deadline) {
  const auto now = Clock::now();
  if (now >= deadline) return;
  const auto wait = std::min<Clock::duration>(deadline - now, kPoll);
  if (std::optional<proto::RigState> s =
          states_.WaitFor(std::chrono::duration_cast<std::chrono::milliseconds>(wait) +
                          std::chrono::milliseconds(1))) {
    Accept(std::move(*s));
  }
}

util::Status RigClient::WaitForRig(std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (true) {
    Drain();
    if (latest_) return util::OkStatus();
    if (commands_.MatchedReaders() > 0 && states_.MatchedWriters() > 0) {
      std::this_thread::sleep_for(kDiscoveryGrace);
      return util::OkStatus();
    }
    if (Clock::now() >= deadline) {
      return util::Unavailable("no rig answered within " + Ms(timeout) +
                               " (is softarm-rig running with this --run.id and transport?)");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

util::Status RigClient::Publish(std::span<const double> commands_mm, bool last) {
  SOFTARM_RETURN_IF_ERROR(CheckCommands(commands_mm));
  proto::RigCommand command;
  command.set_schema_version(wire::kSchemaVersion);
  *command.mutable_sender() = identity_;
  command.set_client_seq(next_seq_);
  for (double c : commands_mm) command.add_commands_mm(c);
  command.set_last(last);
  try {
    if (!commands_.Publish(command)) {
      return util::Unavailable("rig command " + std::to_string(next_seq_) +
                               " not sent: the rig's reader is full (back-pressure)");
    }
  } catch (const transport::TransportError& e) {
    return util::Unavailable(std::string("rig command not sent: ") + e.what());
  }
  last_commands_.assign(commands_mm.begin(), commands_mm.end());
  ++next_seq_;
  return util::OkStatus();
}

util::Result<proto::RigState> RigClient::Step(std::span<const double> commands_mm,
                                              std::chrono::milliseconds timeout) {
  Drain();
  stopped_by_.reset();
  // What came since the last answer answers nothing of this command, but a rig that has
  // stopped since will not serve it, and one that let this client go in between (its
  // watchdog) has stepped the arm without it: a lock-step log would miss that step.
  if (!pending_.empty() && Halted(pending_.back())) {
    stopped_by_ = pending_.back();
    pending_.clear();
    return Stopped(*stopped_by_, "stopped");
  }
  for (const proto::RigState& s : pending_) {
    if (s.status() != proto::RigState::HOLDING || !ReleasesMe(s)) continue;
    // After Finish() the rig's "done" (and any release of the ended session) is expected.
    if (finished_) continue;
    stopped_by_ = s;
    pending_.clear();
    return Stopped(*stopped_by_, "let this client go");
  }
  pending_.clear();
  const std::uint64_t seq = next_seq_;
  SOFTARM_RETURN_IF_ERROR(Publish(commands_mm, false));
  const auto deadline = Clock::now() + timeout;
  int other_states = 0;
  std::string other;
  while (true) {
    Drain();
    for (const proto::RigState& s : pending_) {
      if (Halted(s)) {
        stopped_by_ = s;
        pending_.clear();
        return Stopped(*stopped_by_, "stopped");
      }
      if (s.client_incarnation() == identity_.incarnation() && s.client_seq() == seq) {
        proto::RigState answer = s;
        pending_.clear();
        finished_ = false;  // a "done" still on its way is for the finished session
        // Any other status answers it too, and means it was not carried out (docs/rig.md).
        if (answer.status() != proto::RigState::ACTIVE) {
          stopped_by_ = answer;
          return util::Unavailable("the rig did not carry out client_seq " + std::to_string(seq) +
                                   ": " + StatusLine(answer));
        }
        return answer;
      }
      // Let go while this command was on its way (the watchdog, after a stall of either
      // side): it will not be carried out, and waiting for it would only time out.
      if (s.status() == proto::RigState::HOLDING && ReleasesMe(s)) {
        // Finish()'s "done" arriving after this command went out: the ended session's (this
        // one is not active before its first command is answered).
        if (finished_) continue;
        stopped_by_ = s;
        pending_.clear();
        return Stopped(*stopped_by_, "let this client go");
      }
      if (s.status() == proto::RigState::ACTIVE && !s.client_incarnation().empty() &&
          s.client_incarnation() != identity_.incarnation()) {
        other = s.client_incarnation();
        if (++other_states >= kOtherClientStates) {
          pending_.clear();
          return util::Busy("the rig is serving another client (incarnation " + other.substr(0, 8) +
                            "); its commands are refused until it ends");
        }
      }
    }
    pending_.clear();
    const auto now = Clock::now();
    if (now >= deadline) {
      if (other.empty() && latest_ && latest_->status() == proto::RigState::ACTIVE &&
          !latest_->client_incarnation().empty() &&
          latest_->client_incarnation() != identity_.incarnation()) {
        other = latest_->client_incarnation();
      }
      if (!other.empty()) {
        return util::Busy("the rig is serving another client (incarnation " + other.substr(0, 8) +
                          "); client_seq " + std::to_string(seq) + " not answered");
      }
      std::string last = latest_ ? " (its last state: step " + std::to_string(latest_->step()) +
                                       ", " + StatusLine(*latest_) + ")"
                                 : " (no state heard from a rig; a lock-step rig serving "
                                   "another client says nothing)";
      return util::Unavailable("the rig did not answer client_seq " + std::to_string(seq) +
                               " within " + Ms(timeout) + last);
    }
    WaitForState(deadline);
  }
}

bool RigClient::ReleasesMe(const proto::RigState& s) const {
  if (s.client_incarnation() == identity_.incarnation()) return true;
  // The rig names the client it let go in the status text ("watchdog: no command from
  // drive-123 (1a2b3c4d) for 143 ms"). Built piecewise: GCC 12 warns (-Wrestrict, falsely)
  // on "(" + std::string.
  std::string tag = "(";
  tag.append(identity_.incarnation(), 0, 8);
  tag += ')';
  return s.status_text().find(tag) != std::string::npos;
}

util::Result<std::uint64_t> RigClient::Send(std::span<const double> commands_mm) {
  const std::uint64_t seq = next_seq_;
  SOFTARM_RETURN_IF_ERROR(Publish(commands_mm, false));
  return seq;
}

std::optional<proto::RigState> RigClient::Latest() {
  Drain();
  return latest_;
}

std::vector<proto::RigState> RigClient::TakeStates() {
  Drain();
  std::vector<proto::RigState> out;
  out.swap(pending_);
  return out;
}

util::Status RigClient::Finish() {
  if (last_commands_.empty()) return util::OkStatus();
  const std::vector<double> commands = last_commands_;
  SOFTARM_RETURN_IF_ERROR(Publish(commands, true));
  finished_ = true;  // the rig's "done" that follows is no news to a next Step()
  return util::OkStatus();
}

util::Result<proto::RigState> RigClient::Control(proto::RigControl::Action action,
                                                 const std::string& reason,
                                                 std::chrono::milliseconds timeout) {
  Drain();
  pending_.clear();
  proto::RigControl control;
  control.set_schema_version(wire::kSchemaVersion);
  *control.mutable_sender() = identity_;
  control.set_action(action);
  control.set_reason(reason.substr(0, wire::Limits().max_identity_field_bytes));
  const std::uint64_t seq = next_control_seq_++;
  control.set_control_seq(seq);
  const char* what = action == proto::RigControl::ESTOP ? "e-stop" : "release";
  try {
    if (!controls_.Publish(control)) {
      return util::Unavailable(std::string(what) + " not sent: the rig's reader is full");
    }
  } catch (const transport::TransportError& e) {
    return util::Unavailable(std::string(what) + " not sent: " + e.what());
  }
  const auto deadline = Clock::now() + timeout;
  while (true) {
    Drain();
    for (const proto::RigState& s : pending_) {
      const bool estopped = s.status() == proto::RigState::ESTOPPED;
      if (s.control_seq() == seq && (action == proto::RigControl::ESTOP) == estopped) {
        proto::RigState answer = s;
        pending_.clear();
        finished_ = false;  // a "done" still on its way is for the finished session
        return answer;
      }
    }
    pending_.clear();
    if (Clock::now() >= deadline) {
      return util::Unavailable(std::string("the rig did not acknowledge the ") + what +
                               " (control_seq " + std::to_string(seq) + ") within " + Ms(timeout));
    }
    WaitForState(deadline);
  }
}

util::Result<proto::RigState> RigClient::EStop(const std::string& reason,
                                               std::chrono::milliseconds timeout) {
  return Control(proto::RigControl::ESTOP, reason, timeout);
}

util::Result<proto::RigState> RigClient::Release(const std::string& reason,
                                                 std::chrono::milliseconds timeout) {
  return Control(proto::RigControl::RELEASE, reason, timeout);
}

}  // namespace softarm::services
