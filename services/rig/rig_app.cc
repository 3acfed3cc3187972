#include "services/rig/rig_app.h"

#include <pthread.h>
#include <sched.h>
#include <spdlog/spdlog.h>
#include <string.h>
#include <time.h>

#include <algorithm>
#include <cmath>

#include "services/common/metric_names.h"
#include "services/common/process_identity.h"

namespace softarm::services {
namespace {

constexpr auto kStep =
    std::chrono::nanoseconds(static_cast<std::int64_t>(rig::kControlStepSeconds * 1e9));

rig::Envelope EnvelopeOf(const RunConfig& c) {
  util::Result<rig::Envelope> e = rig::ResolveEnvelope(c.rig, c.trainer.env.arm);
  // LoadRunConfig ran the same check; a config built in code may still be wrong.
  if (!e.ok()) throw ConfigError(e.error().message());
  return *e;
}

void SleepUntil(std::chrono::steady_clock::time_point t) {
  // steady_clock is CLOCK_MONOTONIC on Linux: an absolute deadline does not drift.
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch());
  timespec ts{static_cast<time_t>(ns.count() / 1'000'000'000),
              static_cast<long>(ns.count() % 1'000'000'000)};
  while (::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

// The upper edge of the bin holding quantile q of a 10 us histogram, ms.
double HistogramQuantile(const std::vector<std::uint64_t>& h, double q) {
  std::uint64_t total = 0;
  for (std::uint64_t n : h) total += n;
  if (total == 0) return 0;
  const auto want = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(total)));
  std::uint64_t seen = 0;
  for (std::size_t i = 0; i < h.size(); ++i) {
    seen += h[i];
    if (seen >= want) return static_cast<double>(i + 1) / 100.0;
  }
  return static_cast<double>(h.size()) / 100.0;
}

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const std::size_t i = std::min(v.size() - 1, static_cast<std::size_t>(q * (v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(i), v.end());
  return v[i];
}

}  // namespace

RigApp::RigApp(const RunConfig& config, transport::Participant& participant,
               std::unique_ptr<rig::Driver> driver)
    : config_(config),
      envelope_(EnvelopeOf(config_)),
      identity_(MakeProcessIdentity(metric::kRoleRig, "rig")),
      driver_(driver ? std::move(driver)
                     : rig::MakeDriver(config_.rig, config_.trainer.env.arm,
                                       config_.trainer.env.actuation, envelope_.initial_mm)),
      loop_(config_.rig, envelope_, identity_),
      states_(participant),
      metrics_pub_(participant),
      metrics_("rig", metric::kRoleRig),
      commands_(participant,
                [this](proto::RigCommand&& c, const transport::SampleMeta&) {
                  const auto arrival = Clock::now();
                  {
                    std::lock_guard lock(mu_);
                    loop_.OfferCommand(c, arrival);
                  }
                  cv_.notify_all();
                }),
      controls_(participant, [this](proto::RigControl&& c, const transport::SampleMeta&) {
        {
          std::lock_guard lock(mu_);
          loop_.OfferControl(c);
        }
        cv_.notify_all();
      }) {
  metrics_.SetSender(identity_);
  spdlog::info("rig: {} with driver '{}', {} pacing, watchdog {} ms, safe mode {}",
               Describe(identity_), driver_->Describe(),
               config_.rig.realtime ? "realtime (10 ms)" : "lock-step", config_.rig.watchdog_ms,
               config_.rig.safe_mode);
}

void RigApp::Stop() {
  stop_.Stop();
  cv_.notify_all();
}

void RigApp::EStop(const std::string& reason) {
  {
    std::lock_guard lock(mu_);
    loop_.EStop(reason);
  }
  cv_.notify_all();
}

void RigApp::Release(const std::string& reason) {
  {
    std::lock_guard lock(mu_);
    loop_.Release(reason);
  }
  cv_.notify_all();
}

void RigApp::TakeSignals() {
  const std::uint64_t e = estop_requests_.load();
  const std::uint64_t r = release_requests_.load();
  if (e != estops_taken_) {
    estops_taken_ = e;
    loop_.EStop("SIGUSR1");
  }
  if (r != releases_taken_) {
    releases_taken_ = r;
    loop_.Release("SIGUSR2");
  }
}

bool RigApp::WaitForStep() {
  if (config_.rig.realtime) {
    SleepUntil(next_step_);
    const auto now = Clock::now();
    const double late_ms = std::chrono::duration<double, std::milli>(now - next_step_).count();
    lateness_ms_.push_back(late_ms);
    max_lateness_ms_ = std::max(max_lateness_ms_, late_ms);
    ++lateness_histogram_[std::min<std::size_t>(
        lateness_histogram_.size() - 1, static_cast<std::size_t>(std::max(0.0, late_ms) * 100.0))];
    next_step_ += kStep;
    if (now > next_step_) {
      // More than a whole step late (a stalled driver, a loaded host): resynchronise
      // instead of firing the missed steps back to back.
      ++overruns_;
      next_step_ = now + kStep;
    }
    return !stop_.stop_requested();
  }
  std::unique_lock lock(mu_);
  while (!stop_.stop_requested()) {
    TakeSignals();
    const auto now = Clock::now();
    if (loop_.LockStepDue(now)) return true;
    // Short slices: signals set only an atomic; the watchdog's deadline ends the wait.
    auto until = now + std::chrono::milliseconds(5);
    if (auto w = loop_.WatchdogDeadline()) until = std::min(until, *w);
    cv_.wait_until(lock, until);
    MaybePublishMetrics(false);  // an idle rig still reports (under mu_: no reentry)
  }
  return false;
}

proto::RigState RigApp::Step() {
  rig::StepPlan plan;
  {
    std::lock_guard lock(mu_);
    TakeSignals();
    // What the wire refused (malformed, forged) is refused_commands too, in the state.
    const std::uint64_t rejected = commands_.Stats().rejected_total();
    loop_.CountRejected(rejected - rejected_seen_);
    rejected_seen_ = rejected;
    plan = loop_.Plan(Clock::now());
  }
  util::Result<rig::DriverReply> reply = util::Unavailable("not sent");
  std::int64_t sent_ns = 0;
  double latency_s = 0;
  if (plan.send) {
    sent_ns = NowNs();
    const auto sent = Clock::now();
    if (util::Status s = driver_->Send(plan.seq, plan.applied); !s.ok()) {
      reply = std::move(s).error();
    } else {
      const int timeout_ms = answered_once_ ? config_.rig.measurement_timeout_ms
                                            : std::max(config_.rig.measurement_timeout_ms,
                                                       config_.rig.start_timeout_ms);
      reply = driver_->Receive(plan.seq, sent + std::chrono::milliseconds(timeout_ms));
      answered_once_ = answered_once_ || reply.ok();
    }
    latency_s = std::chrono::duration<double>(Clock::now() - sent).count();
  }
  proto::RigState state;
  {
    std::lock_guard lock(mu_);
    state = loop_.Finish(plan, reply, sent_ns, latency_s);
  }
  last_latency_s_ = latency_s;
  last_status_ = state.status();
  states_.Publish(state);
  LogEvents();
  return state;
}

void RigApp::LogEvents() {
  std::vector<std::string> events;
  {
    std::lock_guard lock(mu_);
    events = loop_.TakeEvents();
  }
  for (const std::string& e : events) {
    if (e.starts_with("FAULT")) {
      spdlog::error("rig: {}", e);
    } else if (e.starts_with("client")) {
      spdlog::info("rig: {}", e);
    } else {
      spdlog::warn("rig: {}", e);
    }
  }
}

void RigApp::MaybePublishMetrics(bool force) {
  const auto now = Clock::now();
  if (!force && now < next_metrics_) return;
  namespace m = metric;
  // Called with mu_ held: the subscribers' threads count refusals in the loop.
  const proto::RigCounters c = loop_.counters();
  const std::uint64_t rejected = commands_.Stats().rejected_total();
  metrics_.Counter(m::kRigSteps, "steps", c.steps())
      .Counter(m::kRigClamped, "commands", c.clamped())
      .Counter(m::kRigRateLimited, "commands", c.rate_limited())
      .Counter(m::kRigWatchdogTrips, "trips", c.watchdog_trips())
      .Counter(m::kRigEstops, "estops", c.estops())
      .Counter(m::kRigStaleMeasurements, "steps", c.stale_measurements())
      .Counter(m::kRigDriverFaults, "faults", c.driver_faults())
      .Counter(m::kRigRefusedCommands, "commands",
               c.refused_commands() + (rejected - rejected_seen_))
      .Counter(m::kRigRejectedCommands, "commands", rejected)
      .Counter(m::kRigRejectedControls, "controls", controls_.Stats().rejected_total())
      .Counter(m::kRigOverruns, "steps", overruns_)
      .Gauge(m::kRigStatus, "status", static_cast<double>(last_status_))
      .Gauge(m::kRigJitterP50Ms, "ms", Percentile(lateness_ms_, 0.5))
      .Gauge(m::kRigJitterP99Ms, "ms", Percentile(lateness_ms_, 0.99))
      .Gauge(
          m::kRigJitterMaxMs, "ms",
          lateness_ms_.empty() ? 0.0 : *std::max_element(lateness_ms_.begin(), lateness_ms_.end()))
      .Gauge(m::kRigDriverLatencyMs, "ms", last_latency_s_ * 1e3)
      .Gauge(m::kHealthy, "bool", loop_.faulted() ? 0.0 : 1.0);
  lateness_ms_.clear();
  metrics_pub_.Publish(metrics_.Take());
  next_metrics_ = After(now, config_.metrics_period_s);
}

int RigApp::Run() {
  if (const int prio = config_.rig.realtime_priority; prio > 0) {
    sched_param p{};
    p.sched_priority = prio;
    // The loop's thread only; the subscribers' threads keep the normal scheduler.
    if (const int e = ::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &p); e != 0) {
      spdlog::warn(
          "rig: rig.realtime_priority {}: cannot use SCHED_FIFO ({}); running on the "
          "normal scheduler",
          prio, ::strerror(e));
    } else {
      spdlog::info("rig: loop thread at SCHED_FIFO priority {}", prio);
    }
  }
  if (util::Status s = driver_->Start(); !s.ok()) {
    spdlog::error("rig: cannot start the driver '{}': {}", driver_->Describe(),
                  s.error().message());
    {
      std::lock_guard lock(mu_);
      loop_.Fail(s.error());
    }
    Step();  // publishes the FAULT state
    MaybePublishMetrics(true);
    return 1;
  }
  next_step_ = Clock::now();
  next_metrics_ = Clock::now();
  // Lock-step too starts with one HOLDING step: watchers and clients see the rig is up,
  // and the arm is where the envelope believes it is (arm.initial_length_mm).
  if (!config_.rig.realtime) Step();
  const auto faulted_now = [this] {
    std::lock_guard lock(mu_);
    return loop_.faulted();
  };
  while (!faulted_now() && WaitForStep()) {
    Step();
    std::lock_guard lock(mu_);
    MaybePublishMetrics(false);
  }
  bool faulted;
  {
    std::lock_guard lock(mu_);
    faulted = loop_.faulted();
    // Stopping: the safe command once more, with no client (ignored once FAULT).
    if (!faulted) loop_.ReleaseClient("rig stopping");
  }
  if (!faulted) Step();
  {
    std::lock_guard lock(mu_);
    MaybePublishMetrics(true);
  }
  driver_->Stop();
  states_.WaitForAcknowledgments(std::chrono::milliseconds(500));
  std::string reason;
  std::uint64_t steps;
  {
    std::lock_guard lock(mu_);  // the subscribers may still offer (and count) meanwhile
    reason = loop_.fault_reason();
    steps = loop_.counters().steps();
  }
  if (faulted) {
    spdlog::error("rig: stopped on a driver fault: {}", reason);
    return 1;
  }
  if (config_.rig.realtime) {
    spdlog::info(
        "rig: step lateness over the run: p50 {:.2f} ms, p99 {:.2f} ms, max {:.2f} ms, "
        "{} overruns",
        HistogramQuantile(lateness_histogram_, 0.5), HistogramQuantile(lateness_histogram_, 0.99),
        max_lateness_ms_, overruns_);
  }
  spdlog::info("rig: stopped after {} steps at the safe command", steps);
  return 0;
}

}  // namespace softarm::services
