#include <algorithm>
#include <thread>

#include "libs/rig/driver.h"

namespace softarm::rig {

SimDriver::SimDriver(const arm::ArmParams& arm, const actuation::ActuationParams& actuation,
                     const SimSettings& sim, const Commands& initial_mm)
    : arm_(arm), sim_(sim), model_(arm), rng_(sim.seed) {
  if (!actuation.IsIdeal()) {
    actuator_.emplace_back(actuation, arm.initial_length_mm, arm.min_length_mm, arm.max_length_mm);
    actuator_.front().Rest(initial_mm);
  }
  for (int k = 0; k < kChambers; ++k) {
    lengths_[k] = std::clamp(actuator_.empty() ? initial_mm[k] : actuator_.front().lengths()[k],
                             arm.min_length_mm, arm.max_length_mm);
  }
  true_tip_ = model_.Tip(Eigen::Map<const arm::Lengths>(lengths_.data()));
}

util::Status SimDriver::Send(std::uint64_t seq, const Commands& commands_mm) {
  if (exited_) return util::IoError("driver exited with status 1 (rig.sim.exit_at_step)");
  const auto s = static_cast<std::int64_t>(seq);
  last_sent_ = s;
  if (s == sim_.exit_at_step) {
    exited_ = true;
    return util::OkStatus();  // the exit shows on the read side, as with a process
  }
  if (sim_.stall_at_step >= 0 && s >= sim_.stall_at_step) {
    stalled_ = true;
    return util::OkStatus();
  }
  // As the environment steps it (env::BatchedReachEnv::ApplyActuation): the actuator,
  // then the chambers stop at their mechanical bounds.
  if (actuator_.empty()) {
    lengths_ = commands_mm;
  } else {
    lengths_ = actuator_.front().Step(commands_mm);
  }
  for (double& l : lengths_) l = std::clamp(l, arm_.min_length_mm, arm_.max_length_mm);
  true_tip_ = model_.Tip(Eigen::Map<const arm::Lengths>(lengths_.data()));
  Measurement m;
  m.seq = seq;
  for (int i = 0; i < 3; ++i) {
    m.tip_mm[i] = true_tip_[i] + (sim_.tip_noise_mm > 0 ? sim_.tip_noise_mm * noise_(rng_) : 0.0);
  }
  if (sim_.report_lengths) m.lengths_mm = lengths_;
  history_.push_back(m);
  while (history_.size() > static_cast<std::size_t>(sim_.latency_steps) + 1) history_.pop_front();
  return util::OkStatus();
}

util::Result<DriverReply> SimDriver::Receive(std::uint64_t seq, Clock::time_point deadline) {
  const auto s = static_cast<std::int64_t>(seq);
  if (exited_) return util::IoError("driver exited with status 1 (rig.sim.exit_at_step)");
  if (s != last_sent_) return util::Internal("Receive for a SEQ not sent");
  if (stalled_) {
    std::this_thread::sleep_until(deadline);
    return util::Unavailable("no reply to SEQ " + std::to_string(seq) + " in time");
  }
  if (s == sim_.garbage_at_step) {
    return util::BadInput("driver wrote garbage: not a driver line (meas or fault): 'garbage'");
  }
  if (s == sim_.fault_at_step) {
    return DriverReply(DriverFault{seq, "injected fault (rig.sim.fault_at_step)"});
  }
  // The oldest kept is the tip latency_steps ago (or the first one early on).
  Measurement m = history_.front();
  m.seq = seq;
  return DriverReply(std::move(m));
}

std::unique_ptr<Driver> MakeDriver(const RigSettings& settings, const arm::ArmParams& arm,
                                   const actuation::ActuationParams& actuation,
                                   const Commands& initial_mm) {
  if (settings.driver == "sim") {
    return std::make_unique<SimDriver>(arm, actuation, settings.sim, initial_mm);
  }
  return std::make_unique<ProcessDriver>(settings.driver);
}

}  // namespace softarm::rig
