// softarm-rig: the one process that talks to the arm; see rig_app.h and docs/rig.md.
#include <signal.h>

#include <atomic>

#include "services/common/service_runtime.h"
#include "services/rig/rig_app.h"

namespace {

std::atomic<softarm::services::RigApp*> g_app{nullptr};
// An e-stop signalled while the app is being built is carried out once it exists.
std::atomic<bool> g_early_estop{false};

// SIGUSR1 latches the e-stop, SIGUSR2 releases it: an atomic each, nothing else.
void OnEStopSignal(int) {
  if (auto* app = g_app.load()) {
    app->RequestEStop();
  } else {
    g_early_estop.store(true);
  }
}
void OnReleaseSignal(int) {
  if (auto* app = g_app.load()) {
    app->RequestRelease();
  } else {
    g_early_estop.store(false);
  }
}

void InstallEStopSignals() {
  struct sigaction sa {};
  sa.sa_handler = OnEStopSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  sigaction(SIGUSR1, &sa, nullptr);
  sa.sa_handler = OnReleaseSignal;
  sigaction(SIGUSR2, &sa, nullptr);
}

}  // namespace

int main(int argc, char** argv) {
  return softarm::services::ServiceMain(
      argc, argv,
      {"softarm-rig",
       "Rig: the one process of a run that talks to the arm. Starts the driver\n"
       "(--rig.driver sim, or a program speaking the driver protocol on stdin/stdout),\n"
       "serves one client's rig_command at a time through the safety envelope (bounds,\n"
       "rate limit, watchdog, e-stop by rig_control or SIGUSR1, release by SIGUSR2) and\n"
       "publishes one rig_state per control step. Exit 0 when stopped (at the safe\n"
       "command), 1 when the driver fails, 2 for a bad key. See docs/rig.md."},
      [](const softarm::services::RunConfig& c) {
        // Before anything else: SIGUSR1's default action would end the process.
        InstallEStopSignals();
        auto participant = softarm::transport::CreateParticipant(c.Transport("rig"));
        softarm::services::RigApp app(c, *participant);
        g_app.store(&app);
        if (g_early_estop.load()) app.RequestEStop();
        int code;
        {
          softarm::services::StopOnSignal stop_on_signal([&app] { app.Stop(); });
          code = app.Run();
        }
        signal(SIGUSR1, SIG_IGN);
        signal(SIGUSR2, SIG_IGN);
        g_app.store(nullptr);
        return code;
      });
}
