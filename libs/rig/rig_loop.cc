#include "libs/rig/rig_loop.h"

#include <cmath>
#include <utility>

#include "libs/rig/safety.h"
#include "libs/wire/limits.h"

namespace softarm::rig {
namespace {

// RigState.status_text is bounded by the wire (4 x max_identity_field_bytes).
constexpr std::size_t kMaxStatusText = 1000;

std::string Bounded(std::string text) {
  if (text.size() > kMaxStatusText) text.resize(kMaxStatusText);
  return text;
}

std::string NameOf(const proto::ProcessIdentity& id) {
  std::string name = id.name().empty() ? id.role() : id.name();
  return name + " (" + id.incarnation().substr(0, 8) + ")";
}

}  // namespace

RigLoop::RigLoop(const RigSettings& settings, const Envelope& envelope,
                 proto::ProcessIdentity identity)
    : settings_(settings),
      envelope_(envelope),
      identity_(std::move(identity)),
      held_(envelope.initial_mm) {}

void RigLoop::Event(std::string line) {
  // A new situation: the next refusal is worth a line again.
  if (!line.starts_with("refused")) last_refusal_.clear();
  events_.push_back(std::move(line));
}

std::vector<std::string> RigLoop::TakeEvents() { return std::exchange(events_, {}); }

Commands RigLoop::SafeCommand() const { return envelope_.hold ? held_ : envelope_.safe_mm; }

bool RigLoop::OfferCommand(const proto::RigCommand& command, Clock::time_point arrival) {
  const auto refuse = [&](const char* why) {
    counters_.set_refused_commands(counters_.refused_commands() + 1);
    // Logged when the sender or the reason changes, not once per command of a stream.
    std::string line = std::string("refused commands of ") + NameOf(command.sender()) + ": " + why;
    if (line != last_refusal_) {
      Event(line);
      last_refusal_ = std::move(line);
    }
    // Lock-step: without an active client nobody else makes a step, so one shows the
    // refused client why (ESTOPPED); with one, its own steps show who holds the rig.
    if (!active_) event_due_ = true;
    return false;
  };
  if (faulted_) return refuse("the rig is in FAULT");
  if (estop_) return refuse("e-stop latched");
  const std::string& incarnation = command.sender().incarnation();
  if (!active_) {
    active_ = Client{incarnation, NameOf(command.sender()), arrival, command.client_seq()};
    Event("client " + active_->name + " took the rig");
  } else if (active_->incarnation != incarnation) {
    return refuse("another client is active");
  } else if (command.client_seq() <= active_->last_seq &&
             (active_->applied_any || pending_.has_value())) {
    return refuse("client_seq not increasing");
  }
  active_->last_arrival = arrival;
  active_->last_seq = command.client_seq();
  pending_ = command;  // the newest replaces one not yet applied
  return true;
}

void RigLoop::OfferControl(const proto::RigControl& control) {
  control_seq_ = control.control_seq();
  const std::string why = control.reason().empty()
                              ? NameOf(control.sender())
                              : control.reason() + ", " + NameOf(control.sender());
  if (control.action() == proto::RigControl::ESTOP) {
    EStop(why);
  } else if (control.action() == proto::RigControl::RELEASE) {
    Release(why);
  }
}

void RigLoop::EStop(const std::string& reason) {
  event_due_ = true;
  if (estop_) return;
  estop_ = true;
  estop_reason_ = reason;
  counters_.set_estops(counters_.estops() + 1);
  if (active_) Event("e-stop releases client " + active_->name);
  active_.reset();
  pending_.reset();
  Event("e-stop latched: " + reason);
}

void RigLoop::Release(const std::string& reason) {
  event_due_ = true;
  if (!estop_) return;
  estop_ = false;
  hold_reason_ = "e-stop released (" + reason + "); no client";
  Event("e-stop released: " + reason);
}

void RigLoop::ReleaseClient(const std::string& reason) {
  event_due_ = true;
  if (active_) Event("client " + active_->name + " released: " + reason);
  active_.reset();
  pending_.reset();
  hold_reason_ = reason;
}

std::optional<RigLoop::Clock::time_point> RigLoop::WatchdogDeadline() const {
  if (!active_) return std::nullopt;
  return active_->last_arrival + std::chrono::milliseconds(settings_.watchdog_ms);
}

bool RigLoop::LockStepDue(Clock::time_point now) const {
  if (faulted_) return false;
  if (pending_ || event_due_) return true;
  const std::optional<Clock::time_point> w = WatchdogDeadline();
  return w && now >= *w;
}

StepPlan RigLoop::Plan(Clock::time_point now) {
  StepPlan plan;
  event_due_ = false;
  if (faulted_) {
    plan.seq = next_seq_;
    plan.send = false;
    plan.applied = held_;
    plan.status = proto::RigState::FAULT;
    plan.status_text = Bounded(fault_reason_);
    return plan;
  }
  if (const std::optional<Clock::time_point> w = WatchdogDeadline(); w && now >= *w) {
    const double silent_ms =
        std::chrono::duration<double, std::milli>(now - active_->last_arrival).count();
    counters_.set_watchdog_trips(counters_.watchdog_trips() + 1);
    hold_reason_ = "watchdog: no command from " + active_->name + " for " +
                   std::to_string(static_cast<long>(std::lround(silent_ms))) + " ms";
    Event(hold_reason_);
    active_.reset();
    pending_.reset();
  }
  Commands target = SafeCommand();
  bool from_client = false;
  if (estop_) {
    plan.status = proto::RigState::ESTOPPED;
    plan.status_text = Bounded("e-stop: " + estop_reason_);
  } else if (active_) {
    plan.status = proto::RigState::ACTIVE;
    plan.client_incarnation = active_->incarnation;
    if (pending_) {
      for (int k = 0; k < kChambers; ++k) target[k] = pending_->commands_mm(k);
      from_client = true;
      active_->applied_seq = pending_->client_seq();
      active_->applied_any = true;
    } else {
      target = held_;  // between a streaming client's commands: keep its last
    }
    plan.client_seq = active_->applied_seq;
    if (pending_ && pending_->last()) {
      hold_reason_ = "client " + active_->name + " done";
      Event(hold_reason_);
      active_.reset();
      event_due_ = true;  // lock-step: the HOLDING step follows at once
    }
    pending_.reset();
  } else {
    plan.status = proto::RigState::HOLDING;
    plan.status_text = Bounded(hold_reason_);
  }
  const Enveloped e = ApplyEnvelope(envelope_, target, held_);
  if (from_client && e.clamped) counters_.set_clamped(counters_.clamped() + 1);
  if (from_client && e.rate_limited) counters_.set_rate_limited(counters_.rate_limited() + 1);
  held_ = e.applied;
  plan.applied = e.applied;
  plan.send = true;
  plan.seq = next_seq_++;
  counters_.set_steps(counters_.steps() + 1);
  return plan;
}

void RigLoop::SetFault(std::string reason) {
  counters_.set_driver_faults(counters_.driver_faults() + 1);
  if (faulted_) return;
  faulted_ = true;
  fault_reason_ = std::move(reason);
  active_.reset();
  pending_.reset();
  Event("FAULT: " + fault_reason_);
}

void RigLoop::Fail(const util::Error& error) { SetFault(error.message()); }

proto::RigState RigLoop::Finish(const StepPlan& plan, const util::Result<DriverReply>& reply,
                                std::int64_t sent_time_ns, double driver_latency_s) {
  proto::RigState s;
  s.set_schema_version(wire::kSchemaVersion);
  *s.mutable_sender() = identity_;
  s.set_step(plan.seq);
  s.set_status(plan.status);
  s.set_status_text(plan.status_text);
  s.set_client_incarnation(plan.client_incarnation);
  s.set_client_seq(plan.client_seq);
  for (double c : plan.applied) s.add_applied_mm(c);
  s.set_sent_time_ns(sent_time_ns);
  s.set_driver_latency_s(std::isfinite(driver_latency_s) ? driver_latency_s : 0.0);
  s.set_control_seq(control_seq_);
  s.set_control_step_s(kControlStepSeconds);
  if (plan.send) {
    if (reply.ok()) {
      if (const auto* m = std::get_if<Measurement>(&*reply)) {
        stale_run_ = 0;
        for (double v : m->tip_mm) s.add_tip_mm(v);
        if (m->lengths_mm) {
          for (double v : *m->lengths_mm) s.add_lengths_mm(v);
        }
      } else {
        const auto& f = std::get<DriverFault>(*reply);
        SetFault("driver fault at SEQ " + std::to_string(f.seq) + ": " + f.text);
      }
    } else if (reply.error().code() == util::ErrorCode::kUnavailable) {
      counters_.set_stale_measurements(counters_.stale_measurements() + 1);
      if (++stale_run_ >= settings_.max_stale_steps) {
        SetFault("driver stalled: no measurement for " + std::to_string(stale_run_) +
                 " steps in a row (" + reply.error().message() + ")");
      }
    } else {
      SetFault(reply.error().message());
    }
  }
  if (faulted_) {
    s.set_status(proto::RigState::FAULT);
    s.set_status_text(Bounded(fault_reason_));
    s.set_client_incarnation("");
  }
  *s.mutable_counters() = counters_;
  return s;
}

}  // namespace softarm::rig
