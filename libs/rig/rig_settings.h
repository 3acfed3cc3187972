// The `rig.*` keys of softarm-rig (docs/rig.md): which driver, how the loop is paced,
// the safety envelope (bounds, rate limit, watchdog, safe behaviour, stale
// measurements) and the built-in simulated arm's noise, latency and injected faults.
//
// Contract: plain settings. RigSettingsKeys() declares every key with its range;
// ResolveEnvelope() turns the bounds and the safe command into numbers for one arm
// (empty lists mean the arm's chamber length range and its initial length) and names the
// key of the first problem (BadInput). Nothing blocks or throws.
#ifndef SOFTARM_LIBS_RIG_RIG_SETTINGS_H_
#define SOFTARM_LIBS_RIG_RIG_SETTINGS_H_

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "libs/arm/arm_params.h"
#include "libs/config/keys.h"
#include "libs/util/result.h"

namespace softarm::rig {

inline constexpr int kChambers = 6;
using Commands = std::array<double, kChambers>;

// The rig's control step, s: the arm's rate (equal to calib::kControlStepSeconds, the
// step the actuation model and the excitation plans assume; tests/rig checks it).
inline constexpr double kControlStepSeconds = 0.01;

struct SimSettings {
  // Standard deviation of the tracker's noise per axis, mm (seeded by rig.sim.seed).
  double tip_noise_mm = 0.0;
  std::uint64_t seed = 1;
  // The measurement of step N is the tip of step N - latency_steps (a tracker's delay).
  int latency_steps = 0;
  // Also report the chamber lengths (`meas,SEQ,x,y,z,l1..l6`).
  bool report_lengths = false;
  // Fault injection for tests, at a driver SEQ (-1: off): a `fault` line; no answer from
  // then on; the driver's exit; a line that is not the protocol.
  std::int64_t fault_at_step = -1;
  std::int64_t stall_at_step = -1;
  std::int64_t exit_at_step = -1;
  std::int64_t garbage_at_step = -1;
};

struct RigSettings {
  // "sim" (the built-in model of the run's arm.* and actuation.*) or a command line run
  // by /bin/sh -c that speaks the driver protocol (driver_protocol.h).
  std::string driver = "sim";
  // Pace the loop at the control step (true), or step once per command of the active
  // client (false: lock-step, for simulated drivers in tests and calibration plans).
  bool realtime = true;
  // SCHED_FIFO priority of the loop's thread (1..99; 0: the normal scheduler). Needs
  // CAP_SYS_NICE or an RLIMIT_RTPRIO (systemd: LimitRTPRIO=); without it the rig warns
  // and runs on the normal scheduler.
  int realtime_priority = 0;
  // The active client silent this long -> HOLDING with the safe behaviour.
  int watchdog_ms = 100;
  // A measurement later than this after its command is stale (counted; no tip).
  int measurement_timeout_ms = 8;
  // This many stale measurements in a row -> FAULT (the driver stalled).
  int max_stale_steps = 10;
  // The first answer of a driver may take this long (an interpreter starting, a serial
  // port opening); later ones rig.measurement_timeout_ms.
  int start_timeout_ms = 5000;
  // Per-chamber command bounds, mm: empty = the arm's [arm.min_length_mm,
  // arm.max_length_mm]; else one value for all chambers or six.
  std::vector<double> command_min_mm;
  std::vector<double> command_max_mm;
  // Largest change of a chamber's command per control step, mm (0: none).
  double max_step_mm = 5.0;
  // What the rig sends without a client, on the watchdog and on e-stop: "hold" (the last
  // applied command) or "command" (rig.safe_command_mm).
  std::string safe_mode = "hold";
  // The safe command, mm: empty = every chamber at arm.initial_length_mm; one or six.
  std::vector<double> safe_command_mm;
  SimSettings sim;
};

config::Keys<RigSettings> RigSettingsKeys();

// The numbers of the envelope for one arm.
struct Envelope {
  Commands min_mm{};
  Commands max_mm{};
  double max_step_mm = 0;
  bool hold = true;       // safe_mode hold
  Commands safe_mm{};     // safe_mode command: the safe command (within the bounds)
  Commands initial_mm{};  // what the arm holds at start (arm.initial_length_mm, clamped)
};

// BadInput naming rig.command_min_mm / rig.command_max_mm / rig.safe_command_mm when a
// bound is reversed or the safe command lies outside the bounds.
util::Result<Envelope> ResolveEnvelope(const RigSettings& settings, const arm::ArmParams& arm);

}  // namespace softarm::rig

#endif  // SOFTARM_LIBS_RIG_RIG_SETTINGS_H_
