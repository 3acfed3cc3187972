// The hardware side of softarm-rig: a Driver takes one command per control step and
// answers it with a measurement or a fault (driver_protocol.h).
//
// - ProcessDriver runs `rig.driver` through /bin/sh -c in its own process group, with a
//   pipe to its stdin and one from its stdout; its stderr is the rig's (the log). Every
//   descriptor of the rig is close-on-exec, so the driver's stdin has one writer: this
//   rig. Stop() and the destructor close its stdin, wait up to 200 ms, then SIGKILL the
//   group and reap it.
// - SimDriver is the built-in arm (`rig.driver sim`): the run's geometry (arm.*) and
//   actuation model (actuation.*) stepped once per command as the environment steps them
//   (env::BatchedReachEnv: actuator, lengths clamped to the arm's range, PCC tip), plus
//   seeded tracker noise, a measurement latency and the rig.sim.*_at_step faults.
//
// Contract: one thread uses a driver. Start() once; Send() one command per SEQ (0, 1,
// ...); Receive(seq, deadline) returns the reply to `seq`, skipping late replies to
// earlier ones, or an Error: Unavailable when the deadline passed (a stall, or a late
// measurement), Io when the driver exited (its status in the message) or the pipe broke,
// BadInput for a line that is not the protocol or a SEQ from the future. After an Io or
// BadInput error the driver is broken; the rig stops using it. Nothing throws.
#ifndef SOFTARM_LIBS_RIG_DRIVER_H_
#define SOFTARM_LIBS_RIG_DRIVER_H_

#include <sys/types.h>

#include <chrono>
#include <cstdint>
#include <deque>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "libs/actuation/actuation_params.h"
#include "libs/actuation/actuator.h"
#include "libs/arm/arm_params.h"
#include "libs/arm/pcc_model.h"
#include "libs/rig/driver_protocol.h"
#include "libs/rig/rig_settings.h"
#include "libs/util/result.h"

namespace softarm::rig {

class Driver {
 public:
  using Clock = std::chrono::steady_clock;
  virtual ~Driver() = default;
  virtual util::Status Start() = 0;
  virtual util::Status Send(std::uint64_t seq, const Commands& commands_mm) = 0;
  virtual util::Result<DriverReply> Receive(std::uint64_t seq, Clock::time_point deadline) = 0;
  virtual void Stop() = 0;
  // For logs: "sim" or the command line.
  virtual std::string Describe() const = 0;
};

class ProcessDriver final : public Driver {
 public:
  explicit ProcessDriver(std::string command_line);
  ~ProcessDriver() override;
  ProcessDriver(const ProcessDriver&) = delete;
  ProcessDriver& operator=(const ProcessDriver&) = delete;

  util::Status Start() override;
  util::Status Send(std::uint64_t seq, const Commands& commands_mm) override;
  util::Result<DriverReply> Receive(std::uint64_t seq, Clock::time_point deadline) override;
  void Stop() override;
  std::string Describe() const override { return command_line_; }

  pid_t pid() const { return pid_; }
  // Late replies skipped so far (answers to a SEQ already given up on).
  std::uint64_t late_replies() const { return late_replies_; }

 private:
  // The exit of the child, once reaped: "exited with status 1", "killed by signal 9".
  util::Error Exited();
  // Reaps the child if it has exited; true then.
  bool Reap(bool block);

  const std::string command_line_;
  pid_t pid_ = -1;
  int to_driver_ = -1;
  int from_driver_ = -1;
  std::string buffer_;  // bytes read and not yet a whole line
  int exit_status_ = 0;
  bool reaped_ = false;
  std::uint64_t late_replies_ = 0;
};

class SimDriver final : public Driver {
 public:
  // `arm` and `actuation` as the run config holds them; throws std::invalid_argument
  // naming the key when they fail validation (the config loader checked them before).
  SimDriver(const arm::ArmParams& arm, const actuation::ActuationParams& actuation,
            const SimSettings& sim, const Commands& initial_mm);

  util::Status Start() override { return util::OkStatus(); }
  util::Status Send(std::uint64_t seq, const Commands& commands_mm) override;
  util::Result<DriverReply> Receive(std::uint64_t seq, Clock::time_point deadline) override;
  void Stop() override {}
  std::string Describe() const override { return "sim"; }

  // The noiseless tip and the lengths after the last command (tests).
  const Eigen::Vector3d& true_tip() const { return true_tip_; }
  const Commands& lengths() const { return lengths_; }

 private:
  const arm::ArmParams arm_;
  const SimSettings sim_;
  const arm::PccModel model_;
  std::vector<actuation::ArmActuator> actuator_;  // empty for ideal actuation
  Commands lengths_{};
  Eigen::Vector3d true_tip_;
  std::deque<Measurement> history_;  // newest last, at most latency_steps + 1
  std::mt19937_64 rng_;
  std::normal_distribution<double> noise_{0.0, 1.0};
  std::int64_t last_sent_ = -1;
  bool exited_ = false;
  bool stalled_ = false;
};

// The driver `settings.driver` names: SimDriver for "sim", else a ProcessDriver.
std::unique_ptr<Driver> MakeDriver(const RigSettings& settings, const arm::ArmParams& arm,
                                   const actuation::ActuationParams& actuation,
                                   const Commands& initial_mm);

}  // namespace softarm::rig

#endif  // SOFTARM_LIBS_RIG_DRIVER_H_
