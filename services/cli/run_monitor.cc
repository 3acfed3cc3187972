#include "services/cli/run_monitor.h"

#include "libs/eval/ranking.h"
#include "services/common/metric_names.h"

namespace softarm::cli {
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

double RunView::env_steps_per_s() const {
  double sum = 0;
  const auto now = std::chrono::steady_clock::now();
  for (const auto& [source, p] : processes) {
    if (p.metrics.role() == services::metric::kRoleWorker &&
        now - p.received < std::chrono::seconds(5)) {
      sum += p.Gauge(services::metric::kEnvStepsPerS);
    }
  }
  return sum;
}

int RunView::live(const std::string& role, std::chrono::seconds within) const {
  int n = 0;
  const auto now = std::chrono::steady_clock::now();
  for (const auto& [source, p] : processes) {
    n += p.metrics.role() == role && now - p.received < within;
  }
  return n;
}

RunMonitor::RunMonitor(transport::Participant& participant, const std::string& jsonl_path) {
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

void RunMonitor::OnMetrics(proto::Metrics&& m) {
  const std::string line = ToJson(m);
  std::lock_guard lock(mu_);
  Log(line);
  ProcessView& p = view_.processes[m.source()];
  p.metrics = std::move(m);
  p.received = std::chrono::steady_clock::now();
}

void RunMonitor::OnReport(proto::EvaluationReport&& r) {
  const std::string line = ToJson(r);
  std::lock_guard lock(mu_);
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

}  // namespace softarm::cli
