// softarm-rig: the one process of a run that talks to the arm (docs/rig.md).
//
// Data flow: rig_command (RigCommand, any client) and rig_control (RigControl: e-stop,
// release) -> rig::RigLoop (one active client, watchdog, e-stop latch, envelope) -> the
// driver (rig.driver: the built-in sim or a child process speaking the driver protocol)
// -> rig_state (one RigState per control step) and metrics (source "rig", every
// proto::RigCounters field, the loop's jitter).
//
// Pacing: rig.realtime true steps every 10 ms on absolute deadlines (clock_nanosleep);
// false steps once per new command of the active client (lock-step) and for every
// change the clients must see (e-stop, release, watchdog, a refused command), while the
// watchdog runs on wall time.
//
// The driver's first answer may take rig.start_timeout_ms; later ones are stale after
// rig.measurement_timeout_ms.
//
// Contract: the caller owns the transport and keeps it alive while the app lives. The
// constructor subscribes and builds the driver (from config.rig unless one is given)
// but does not start it. Run() starts the driver and steps until Stop() (then sends the
// safe command once more and returns 0) or until the driver fails (it publishes the
// FAULT state, logs why and returns 1; also 1 when the driver cannot start). Stop(),
// EStop() and Release() may be called from any thread; RequestEStop() and
// RequestRelease() only set an atomic and are safe in a signal handler (SIGUSR1/SIGUSR2
// in main.cc). The constructor and Run() throw TransportError when the transport fails.
#ifndef SOFTARM_SERVICES_RIG_RIG_APP_H_
#define SOFTARM_SERVICES_RIG_RIG_APP_H_

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include "libs/rig/driver.h"
#include "libs/rig/rig_loop.h"
#include "libs/transport/pubsub.h"
#include "proto/metrics.pb.h"
#include "proto/rig.pb.h"
#include "services/common/run_config.h"
#include "services/common/service_runtime.h"

namespace softarm::services {

class RigApp {
 public:
  RigApp(const RunConfig& config, transport::Participant& participant,
         std::unique_ptr<rig::Driver> driver = nullptr);
  RigApp(const RigApp&) = delete;
  RigApp& operator=(const RigApp&) = delete;

  int Run();
  void Stop();
  void EStop(const std::string& reason);
  void Release(const std::string& reason);
  // Async-signal-safe: the loop carries them out within a control step.
  void RequestEStop() { estop_requests_.fetch_add(1); }
  void RequestRelease() { release_requests_.fetch_add(1); }

  const proto::ProcessIdentity& identity() const { return identity_; }

 private:
  using Clock = std::chrono::steady_clock;

  // Waits for the next step: the absolute deadline (realtime) or a due step (lock-step).
  // False when stopped.
  bool WaitForStep();
  // One control step: plan, driver, state; returns the state published.
  proto::RigState Step();
  void TakeSignals();
  void LogEvents();
  void MaybePublishMetrics(bool force);

  const RunConfig config_;
  const rig::Envelope envelope_;
  const proto::ProcessIdentity identity_;
  std::unique_ptr<rig::Driver> driver_;
  StopSource stop_;
  std::atomic<std::uint64_t> estop_requests_{0}, release_requests_{0};
  std::uint64_t estops_taken_ = 0, releases_taken_ = 0;

  std::mutex mu_;  // guards loop_ (subscriber threads offer, the loop steps)
  std::condition_variable cv_;
  rig::RigLoop loop_;

  transport::Publisher<proto::RigState> states_;
  transport::Publisher<proto::Metrics> metrics_pub_;
  MetricsBuilder metrics_;
  Clock::time_point next_metrics_{};
  Clock::time_point next_step_{};
  std::uint64_t overruns_ = 0;
  std::vector<double> lateness_ms_;  // this metrics period's step lateness
  // The whole run's step lateness, 10 us bins up to 100 ms (the last bin: beyond), for
  // the summary line at the end.
  std::vector<std::uint64_t> lateness_histogram_ = std::vector<std::uint64_t>(10001, 0);
  double max_lateness_ms_ = 0;
  double last_latency_s_ = 0;
  bool answered_once_ = false;
  std::uint64_t rejected_seen_ = 0;  // the command subscriber's wire rejects, counted so far  //
                                     // the driver's first answer came (rig.start_timeout_ms)
  proto::RigState::Status last_status_ = proto::RigState::HOLDING;

  // Last: their threads call into the state above.
  transport::Subscriber<proto::RigCommand> commands_;
  transport::Subscriber<proto::RigControl> controls_;
};

}  // namespace softarm::services

#endif  // SOFTARM_SERVICES_RIG_RIG_APP_H_
