#include "services/train/run_monitor.h"

#include <algorithm>

#include "libs/eval/ranking.h"
#include "services/common/metric_names.h"
#include "services/common/process_identity.h"

namespace softarm::train {
double ProcessView::Gauge(const std::string& name, double fallback) const {
  for (const auto& g : metrics.gauges()) {
    if (g.name() == name) return g.value();
  }
  return fallback;
}

double ProcessView::Counter(const std::string& name, double fallback) const {
  for (const auto& c : metrics.counters()) {
    if (c.name() == name) return static_cast<double>(c.value());
  }
  return fallback;
}

double RunView::env_steps() const {
  double sum = 0;
  for (const auto& [source, p] : processes) {
    if (p.metrics.role() == services::metric::kRoleWorker)
      sum += p.Counter(services::metric::kEnvSteps);
  }
  return sum;
}

double ProcessView::SmoothedRate(const std::string& counter,
                                 const std::string& fallback_gauge) const {
  if (history.size() >= 2) {
    const CounterSample& first = history.front();
    const CounterSample& last = history.back();
    const double span = std::chrono::duration<double>(last.at - first.at).count();
    const auto a = first.counters.find(counter), b = last.counters.find(counter);
    if (span >= 3.0 && a != first.counters.end() && b != last.counters.end()) {
      return std::max(0.0, (b->second - a->second) / span);
    }
  }
  return Gauge(fallback_gauge);
}

double RunView::env_steps_per_s() const {
  double sum = 0;
  const auto now = std::chrono::steady_clock::now();
  for (const auto& [source, p] : processes) {
    if (p.metrics.role() == services::metric::kRoleWorker &&
        now - p.received < std::chrono::seconds(5)) {
      sum += p.SmoothedRate(services::metric::kEnvSteps, services::metric::kEnvStepsPerS);
    }
  }
  return sum;
}

double RunView::workers_waiting_fraction() const {
  double sum = 0;
  int n = 0;
  const auto now = std::chrono::steady_clock::now();
  for (const auto& [source, p] : processes) {
    if (p.metrics.role() == services::metric::kRoleWorker &&
        now - p.received < std::chrono::seconds(5)) {
      sum += p.Gauge(services::metric::kWaitingFraction);
      ++n;
    }
  }
  return n > 0 ? sum / n : 0;
}

std::optional<RunView::TrainSuccess> RunView::train_success() const {
  double sum = 0, age = 0;
  int n = 0;
  const auto now = std::chrono::steady_clock::now();
  for (const auto& [source, p] : processes) {
    if (p.metrics.role() != services::metric::kRoleWorker) continue;
    const double rate = p.Gauge(services::metric::kSuccessRate, -1);
    if (rate < 0) continue;  // no episode ended yet
    sum += rate;
    // The worker's age of its episodes plus the time since its snapshot arrived.
    age = std::max(age, p.Gauge(services::metric::kEpisodeStatsAgeS) +
                            std::chrono::duration<double>(now - p.received).count());
    ++n;
  }
  if (n == 0) return std::nullopt;
  return TrainSuccess{sum / n, age};
}

int RunView::live(const std::string& role, std::chrono::seconds within) const {
  int n = 0;
  const auto now = std::chrono::steady_clock::now();
  for (const auto& [source, p] : processes) {
    n += p.metrics.role() == role && now - p.received < within;
  }
  return n;
}

double RunView::CounterOf(const std::string& role, const std::string& name) const {
  for (const auto& [source, p] : processes) {
    if (p.metrics.role() == role) return p.Counter(name);
  }
  return 0;
}

std::vector<std::string> RunView::Conflicts(std::chrono::seconds within) const {
  std::vector<std::string> out;
  const auto now = std::chrono::steady_clock::now();
  // More than two metrics periods of overlap: not a restart's hand-over.
  const auto kOverlap = std::chrono::milliseconds(2500);
  for (const auto& [who, by_incarnation] : senders) {
    std::vector<const Sender*> live;
    for (const auto& [incarnation, s] : by_incarnation) {
      if (now - s.last <= within) live.push_back(&s);
    }
    for (std::size_t i = 0; i < live.size(); ++i) {
      for (std::size_t j = i + 1; j < live.size(); ++j) {
        const auto from = std::max(live[i]->first, live[j]->first);
        const auto to = std::min(live[i]->last, live[j]->last);
        if (to - from < kOverlap) continue;
        const std::string& role = live[i]->identity.role();
        out.push_back("conflict: two " + (role.empty() ? who : role) +
                      " processes for one run: " + services::Describe(live[i]->identity) + " and " +
                      services::Describe(live[j]->identity));
      }
    }
  }
  return out;
}

RunMonitor::RunMonitor(transport::Participant& participant, const std::string& jsonl_path,
                       Accept accept)
    : accept_(std::move(accept)) {
  if (!jsonl_path.empty()) log_ = std::make_unique<report::MetricsLogWriter>(jsonl_path);
  metrics_ = std::make_unique<transport::Subscriber<proto::Metrics>>(
      participant,
      [this](proto::Metrics&& m, const transport::SampleMeta&) { OnMetrics(std::move(m)); });
  reports_ = std::make_unique<transport::Subscriber<proto::EvaluationReport>>(
      participant, [this](proto::EvaluationReport&& r, const transport::SampleMeta&) {
        OnReport(std::move(r));
      });
}

RunMonitor::~RunMonitor() {
  metrics_.reset();
  reports_.reset();
}

RunView RunMonitor::View() const {
  std::lock_guard lock(mu_);
  return view_;
}

void RunMonitor::Log(const std::string& line) {
  if (log_ != nullptr) log_->AppendLine(line);
}

void RunMonitor::Saw(const proto::ProcessIdentity& sender, const std::string& fallback_role,
                     const std::string& fallback_name) {
  if (sender.incarnation().empty()) return;  // a sender without identity: nothing to compare
  const std::string role = sender.role().empty() ? fallback_role : sender.role();
  // Workers are told apart by name; learners and evaluators are one per run.
  const std::string name = sender.name().empty() ? fallback_name : sender.name();
  const std::string who = role == services::metric::kRoleWorker ? role + ":" + name : role;
  RunView::Sender& s = view_.senders[who][sender.incarnation()];
  const auto now = std::chrono::steady_clock::now();
  if (s.identity.incarnation().empty()) {
    s.identity = sender;
    s.first = now;
  }
  s.last = now;
}

void RunMonitor::OnMetrics(proto::Metrics&& m) {
  const std::string line = ToJson(m);
  std::lock_guard lock(mu_);
  Saw(m.sender(), m.role(), m.source());
  if (accept_ && !accept_(m.sender())) return;
  Log(line);
  ProcessView& p = view_.processes[m.source()];
  const auto now = std::chrono::steady_clock::now();
  ProcessView::CounterSample sample{now, {}};
  for (const auto& c : m.counters()) sample.counters[c.name()] = static_cast<double>(c.value());
  auto& h = p.history;
  // A restarted process counts from 0 again (a new incarnation): its history starts anew.
  if (!h.empty() && p.metrics.sender().incarnation() != m.sender().incarnation()) h.clear();
  h.push_back(std::move(sample));
  while (h.size() > 2 && now - h.front().at > kRateWindow) h.pop_front();
  p.metrics = std::move(m);
  p.received = now;
}

void RunMonitor::OnReport(proto::EvaluationReport&& r) {
  const std::string line = ToJson(r);
  std::lock_guard lock(mu_);
  Saw(r.sender(), services::metric::kRoleEvaluator, r.evaluator_id());
  if (accept_ && !accept_(r.sender())) return;
  Log(line);
  if (r.baseline()) {
    view_.baseline = r;
    return;
  }
  // Transient-local history may replay reports already seen (a reconnect): keep one per
  // policy version.
  for (const auto& seen : view_.reports) {
    if (seen.policy_version() == r.policy_version() && seen.time_ns() == r.time_ns()) return;
  }
  if (!view_.best || eval::Outranks(r, *view_.best)) view_.best = r;
  view_.reports.push_back(std::move(r));
}

}  // namespace softarm::train
