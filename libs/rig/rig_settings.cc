#include "libs/rig/rig_settings.h"

#include <algorithm>
#include <stdexcept>
#include <string_view>

namespace softarm::rig {
namespace {

// "" (the default), one number for every chamber, or six.
void AddChamberList(config::Keys<RigSettings>& keys, const char* name,
                    std::vector<double> RigSettings::*field, const char* help) {
  keys.AddCustom(
      name, help, "N|N,..,N",
      [field](RigSettings& s, std::string_view text) {
        std::vector<double> values;
        if (!text.empty()) {
          const std::vector<std::string> parts = config::SplitList(text);
          if (parts.size() != 1 && parts.size() != kChambers) {
            throw std::invalid_argument(
                "expected nothing, one number or 6 comma-separated "
                "numbers, got " +
                std::to_string(parts.size()));
          }
          for (const std::string& p : parts) values.push_back(config::ParseFinite(p, 1e6));
        }
        s.*field = std::move(values);
      },
      [field](const RigSettings& s) {
        std::string out;
        for (double v : s.*field) {
          if (!out.empty()) out.push_back(',');
          out += config::FormatDouble(v);
        }
        return out;
      });
}

Commands Expand(const std::vector<double>& v, double fallback) {
  Commands c;
  c.fill(fallback);
  if (v.size() == 1) c.fill(v[0]);
  if (v.size() == static_cast<std::size_t>(kChambers)) std::copy(v.begin(), v.end(), c.begin());
  return c;
}

}  // namespace

config::Keys<RigSettings> RigSettingsKeys() {
  using S = RigSettings;
  config::Keys<S> keys;
  keys.Add("driver", &S::driver,
           "the arm's driver: sim (the built-in model of arm.* and actuation.*) or a command "
           "line speaking the driver protocol on stdin/stdout (docs/rig.md)",
           config::Length(1, 4096))
      .Add("realtime", &S::realtime,
           "pace the loop at the 10 ms control step (false: one step per client command)")
      .Add("realtime_priority", &S::realtime_priority,
           "SCHED_FIFO priority of the loop's thread, 1..99 (0: normal scheduler; needs "
           "CAP_SYS_NICE or RLIMIT_RTPRIO)",
           config::InRange(0, 99))
      .Add("watchdog_ms", &S::watchdog_ms,
           "the active client silent this long (ms) -> HOLDING with the safe behaviour",
           config::InRange(10, 60000))
      .Add("measurement_timeout_ms", &S::measurement_timeout_ms,
           "a measurement later than this (ms) after its command is stale",
           config::InRange(1, 60000))
      .Add("max_stale_steps", &S::max_stale_steps,
           "this many stale measurements in a row -> FAULT (driver stalled)",
           config::InRange(1, 1000000))
      .Add("start_timeout_ms", &S::start_timeout_ms,
           "the driver's first answer may take this long (ms): its start-up",
           config::InRange(1, 600000));
  AddChamberList(keys, "command_min_mm", &S::command_min_mm,
                 "lowest chamber command, mm (empty: arm.min_length_mm)");
  AddChamberList(keys, "command_max_mm", &S::command_max_mm,
                 "highest chamber command, mm (empty: arm.max_length_mm)");
  keys.Add("max_step_mm", &S::max_step_mm,
           "largest change of a chamber command per control step, mm (0: no rate limit)",
           config::InRange(0.0, 1000.0))
      .Add("safe_mode", &S::safe_mode,
           "without a client, on the watchdog and on e-stop: hold (the last applied command) "
           "or command (rig.safe_command_mm)",
           [](const std::string& m) -> std::optional<std::string> {
             if (m == "hold" || m == "command") return std::nullopt;
             return "must be hold or command; got '" + m + "'";
           });
  AddChamberList(keys, "safe_command_mm", &S::safe_command_mm,
                 "the safe command of safe_mode command, mm (empty: arm.initial_length_mm)");
  keys.Add(
          "sim.tip_noise_mm", [](S& s) -> double& { return s.sim.tip_noise_mm; },
          "simulated tracker noise per axis, mm (std dev)", config::InRange(0.0, 100.0))
      .Add(
          "sim.seed", [](S& s) -> std::uint64_t& { return s.sim.seed; },
          "seed of the simulated tracker noise")
      .Add(
          "sim.latency_steps", [](S& s) -> int& { return s.sim.latency_steps; },
          "the simulated measurement of step N is the tip of step N - latency_steps",
          config::InRange(0, 1000))
      .Add(
          "sim.report_lengths", [](S& s) -> bool& { return s.sim.report_lengths; },
          "the simulated driver also reports the chamber lengths")
      .Add(
          "sim.fault_at_step", [](S& s) -> std::int64_t& { return s.sim.fault_at_step; },
          "tests: the simulated driver reports a fault at this SEQ (-1: never)",
          config::AtLeast<std::int64_t>(-1))
      .Add(
          "sim.stall_at_step", [](S& s) -> std::int64_t& { return s.sim.stall_at_step; },
          "tests: the simulated driver stops answering at this SEQ (-1: never)",
          config::AtLeast<std::int64_t>(-1))
      .Add(
          "sim.exit_at_step", [](S& s) -> std::int64_t& { return s.sim.exit_at_step; },
          "tests: the simulated driver exits at this SEQ (-1: never)",
          config::AtLeast<std::int64_t>(-1))
      .Add(
          "sim.garbage_at_step", [](S& s) -> std::int64_t& { return s.sim.garbage_at_step; },
          "tests: the simulated driver writes a non-protocol line at this SEQ (-1: never)",
          config::AtLeast<std::int64_t>(-1));
  return keys;
}

util::Result<Envelope> ResolveEnvelope(const RigSettings& s, const arm::ArmParams& arm) {
  Envelope e;
  e.min_mm = Expand(s.command_min_mm, arm.min_length_mm);
  e.max_mm = Expand(s.command_max_mm, arm.max_length_mm);
  for (int k = 0; k < kChambers; ++k) {
    if (!(e.min_mm[k] < e.max_mm[k])) {
      return util::BadInput("rig.command_min_mm / rig.command_max_mm: chamber " +
                            std::to_string(k + 1) + " has min " +
                            config::FormatDouble(e.min_mm[k]) + " >= max " +
                            config::FormatDouble(e.max_mm[k]));
    }
  }
  e.max_step_mm = s.max_step_mm;
  e.hold = s.safe_mode == "hold";
  e.safe_mm = Expand(s.safe_command_mm, arm.initial_length_mm);
  for (int k = 0; k < kChambers; ++k) {
    if (e.safe_mm[k] < e.min_mm[k] || e.safe_mm[k] > e.max_mm[k]) {
      return util::BadInput("rig.safe_command_mm: chamber " + std::to_string(k + 1) + " at " +
                            config::FormatDouble(e.safe_mm[k]) + " mm lies outside the bounds [" +
                            config::FormatDouble(e.min_mm[k]) + ", " +
                            config::FormatDouble(e.max_mm[k]) + "]");
    }
    e.initial_mm[k] = std::clamp(arm.initial_length_mm, e.min_mm[k], e.max_mm[k]);
  }
  return e;
}

}  // namespace softarm::rig
