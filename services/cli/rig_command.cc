// `softarm rig jog|estop|release|status --run.id RUN`: the operator's commands of a run's
// rig (softarm-rig, proto/rig.proto), through services/common/rig_client.h. Each prints
// the rig's state as key=value lines and a result= line, and exits 0 when the rig did
// what was asked, 1 when it did not answer or refused (fault, e-stop), 2 on bad flags
// (naming the flag), 3 when the rig serves another client.
#include <unistd.h>

#include <cmath>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "libs/wire/rig.h"
#include "services/cli/commands.h"
#include "services/cli/rig_session.h"
#include "services/common/process_identity.h"
#include "services/common/rig_client.h"

namespace softarm::cli {
namespace {

enum class RigAction { kJog, kEStop, kRelease, kStatus };

struct RigOptions {
  RigAction action = RigAction::kStatus;
  std::vector<double> command;
  std::string reason = "operator (softarm rig)";
  double timeout_s = 2.0;
  std::unique_ptr<services::ConfigOptions> config;
};

std::string Values(const google::protobuf::RepeatedField<double>& values) {
  std::ostringstream out;
  out.precision(10);
  for (int i = 0; i < values.size(); ++i) out << (i ? "," : "") << values[i];
  return out.str();
}

void PrintState(const proto::RigState& s) {
  const proto::RigCounters& c = s.counters();
  std::cout << "rig=" << services::Describe(s.sender())
            << "\nstatus=" << services::RigStatusName(s.status())
            << "\nstatus_text=" << s.status_text() << "\nstep=" << s.step() << "\nclient="
            << (s.client_incarnation().empty() ? "none" : s.client_incarnation().substr(0, 8))
            << "\nclient_seq=" << s.client_seq() << "\napplied_mm=" << Values(s.applied_mm())
            << "\ntip_mm=" << (s.tip_mm().empty() ? "stale" : Values(s.tip_mm()))
            << "\ncontrol_step_s=" << s.control_step_s()
            << "\ndriver_latency_ms=" << s.driver_latency_s() * 1e3
            << "\ncontrol_seq=" << s.control_seq() << "\nsteps=" << c.steps()
            << "\nclamped=" << c.clamped() << "\nrate_limited=" << c.rate_limited()
            << "\nwatchdog_trips=" << c.watchdog_trips() << "\nestops=" << c.estops()
            << "\nstale_measurements=" << c.stale_measurements()
            << "\ndriver_faults=" << c.driver_faults()
            << "\nrefused_commands=" << c.refused_commands() << "\n";
}

const char* ResultOf(const util::Error& error) {
  return error.code() == util::ErrorCode::kBusy ? "busy" : "failed";
}

int Fail(const char* command, const util::Error& error) {
  std::cerr << "softarm rig " << command << ": " << error.message() << "\n";
  std::cout << "result=" << ResultOf(error) << "\n";
  return error.exit_code();
}

int RunRig(const RigOptions& o, const char* command) {
  const std::optional<services::RunConfig> config =
      o.config->LoadOrReport(std::string("softarm rig ") + command);
  if (!config) return kExitUsage;
  if (util::Status run = CheckRunIdGiven(*o.config); !run.ok()) {
    std::cerr << "softarm rig " << command << ": " << run.error().message() << "\n";
    return kExitUsage;
  }
  if (o.action == RigAction::kJog) {
    if (o.command.size() != wire::kRigChambers) {
      std::cerr << "softarm rig jog: --command takes 6 values (C1 .. C6, mm), got "
                << o.command.size() << "\n";
      return kExitUsage;
    }
    for (size_t k = 0; k < o.command.size(); ++k) {
      if (!std::isfinite(o.command[k])) {
        std::cerr << "softarm rig jog: --command: C" << k + 1 << " is not a finite number\n";
        return kExitUsage;
      }
    }
  }
  const std::chrono::milliseconds timeout = TimeoutOf(o.timeout_s);
  util::Result<RigSession> session =
      OpenRig(*config, std::string("rig-") + command + "-" + std::to_string(::getpid()), timeout);
  if (!session.ok()) return Fail(command, session.error());
  services::RigClient& rig = *session->client;
  switch (o.action) {
    case RigAction::kJog: {
      util::Result<proto::RigState> state = rig.Step(o.command, timeout);
      const util::Status finished = rig.Finish();
      if (!state.ok()) return Fail(command, state.error());
      PrintState(*state);
      if (!finished.ok()) return Fail(command, finished.error());
      std::cout << "result=ok\n";
      return kExitOk;
    }
    case RigAction::kEStop:
    case RigAction::kRelease: {
      util::Result<proto::RigState> state = o.action == RigAction::kEStop
                                                ? rig.EStop(o.reason, timeout)
                                                : rig.Release(o.reason, timeout);
      if (!state.ok()) return Fail(command, state.error());
      PrintState(*state);
      std::cout << "result=ok\n";
      return kExitOk;
    }
    case RigAction::kStatus: {
      // A lock-step rig is silent while idle: wait the timeout for a state.
      const auto deadline = std::chrono::steady_clock::now() + timeout;
      std::optional<proto::RigState> state = rig.Latest();
      while (!state && std::chrono::steady_clock::now() < deadline) {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
        state = rig.Latest();
      }
      if (!state) {
        return Fail(command, util::Unavailable(
                                 "the rig of run '" + config->run_id +
                                 "' is there but sent no state within the timeout (a "
                                 "lock-step rig, --rig.realtime false, is silent while idle)"));
      }
      PrintState(*state);
      std::cout << "result=ok\n";
      return kExitOk;
    }
  }
  return kExitFailure;
}

CLI::App* AddRigSubcommand(CLI::App& rig, CommandTable& table, const char* name,
                           const char* summary, const char* description, RigAction action,
                           std::shared_ptr<RigOptions>* options) {
  auto o = std::make_shared<RigOptions>();
  o->action = action;
  CLI::App* app = AddSubcommand(rig, name, summary, description);
  app->add_option("--timeout", o->timeout_s, "seconds to wait for the rig")
      ->capture_default_str()
      ->check(CLI::Range(0.001, 600.0));
  *options = o;
  table.Bind(app, [o, name] { return RunRig(*o, name); });
  return app;
}

}  // namespace

void AddRigCommands(CLI::App& root, CommandTable& table) {
  CLI::App* rig =
      AddSubcommand(root, "rig", "the operator's commands of a run's rig: softarm rig --help");
  rig->require_subcommand(1);
  std::shared_ptr<RigOptions> o;
  CLI::App* jog = AddRigSubcommand(
      *rig, table, "jog", "send one command to the rig (a manual move)",
      "Sends C1 .. C6 (chamber commands, mm) as one command, prints the rig's answer (what\n"
      "it applied after its envelope, the measured tip) and releases the rig (last=true):\n"
      "it then holds. Exit 0 answered, 1 no answer / fault / e-stop, 2 bad flags, 3 the rig\n"
      "serves another client.",
      RigAction::kJog, &o);
  jog->add_option("--command", o->command, "the six chamber commands, mm")
      ->required()
      ->expected(1, 6)
      ->type_name("C1 .. C6");
  o->config = std::make_unique<services::ConfigOptions>(*jog);
  CLI::App* estop = AddRigSubcommand(
      *rig, table, "estop", "latch the rig's e-stop (safe command until release)",
      "Sends ESTOP and waits for the rig's acknowledgment (its state with this control_seq\n"
      "and status ESTOPPED). The rig sends its safe command from the next control step and\n"
      "ignores every command until `softarm rig release`. Exit 0 acknowledged, 1 not.",
      RigAction::kEStop, &o);
  estop->add_option("--reason", o->reason, "why, for the rig's log")->capture_default_str();
  o->config = std::make_unique<services::ConfigOptions>(*estop);
  CLI::App* release = AddRigSubcommand(
      *rig, table, "release", "release the rig's e-stop",
      "Sends RELEASE and waits for the acknowledgment (a state with this control_seq, no\n"
      "longer ESTOPPED). Exit 0 acknowledged, 1 not.",
      RigAction::kRelease, &o);
  release->add_option("--reason", o->reason, "why, for the rig's log")->capture_default_str();
  o->config = std::make_unique<services::ConfigOptions>(*release);
  CLI::App* status = AddRigSubcommand(
      *rig, table, "status", "print the rig's latest state and counters",
      "Prints the newest RigState as key=value lines: status, the client it serves, the\n"
      "commands applied, the measured tip, the counters (clamped, rate limited, watchdog\n"
      "trips, e-stops, stale measurements, driver faults, refused commands). Exit 0, or 1\n"
      "when no state came within --timeout.",
      RigAction::kStatus, &o);
  o->config = std::make_unique<services::ConfigOptions>(*status);
}

}  // namespace softarm::cli
