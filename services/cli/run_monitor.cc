#include "services/cli/run_monitor.h"

#include <cmath>
#include <sstream>

#include "libs/eval/ranking.h"

namespace softarm::cli {
namespace {

std::string Quote(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof(buf), "\\u%04x", c);
          out += buf;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

std::string Num(double v) {
  if (!std::isfinite(v)) return "null";
  std::ostringstream out;
  out.precision(10);
  out << v;
  return out.str();
}

}  // namespace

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
    if (p.metrics.role() == "worker") sum += p.Counter("env_steps");
  }
  return sum;
}

double RunView::env_steps_per_s() const {
  double sum = 0;
  const auto now = std::chrono::steady_clock::now();
  for (const auto& [source, p] : processes) {
    if (p.metrics.role() == "worker" && now - p.received < std::chrono::seconds(5)) {
      sum += p.Gauge("env_steps_per_s");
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
  if (!jsonl_path.empty()) jsonl_ = std::fopen(jsonl_path.c_str(), "a");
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
  if (jsonl_ != nullptr) std::fclose(jsonl_);
}

RunView RunMonitor::View() const {
  std::lock_guard lock(mu_);
  return view_;
}

void RunMonitor::Log(const std::string& line) {
  if (jsonl_ == nullptr) return;
  std::fputs(line.c_str(), jsonl_);
  std::fputc('\n', jsonl_);
  std::fflush(jsonl_);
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

std::string ToJson(const proto::Metrics& m) {
  std::ostringstream out;
  out << "{\"type\":\"metrics\",\"source\":" << Quote(m.source()) << ",\"role\":" << Quote(m.role())
      << ",\"time_ns\":" << m.time_ns() << ",\"seq\":" << m.seq() << ",\"counters\":{";
  for (int i = 0; i < m.counters_size(); ++i) {
    out << (i ? "," : "") << Quote(m.counters(i).name()) << ":" << m.counters(i).value();
  }
  out << "},\"gauges\":{";
  for (int i = 0; i < m.gauges_size(); ++i) {
    out << (i ? "," : "") << Quote(m.gauges(i).name()) << ":" << Num(m.gauges(i).value());
  }
  out << "}}";
  return out.str();
}

std::string ToJson(const proto::EvaluationReport& r) {
  std::ostringstream out;
  out << "{\"type\":\"eval_report\",\"policy_version\":" << r.policy_version()
      << ",\"baseline\":" << (r.baseline() ? "true" : "false") << ",\"time_ns\":" << r.time_ns()
      << ",\"updates\":" << r.updates() << ",\"env_steps\":" << r.env_steps()
      << ",\"score\":" << Num(r.score())
      << ",\"position_success_rate\":" << Num(r.position_success_rate())
      << ",\"steady_state_mean_mm\":" << Num(r.steady_state_mean_mm())
      << ",\"steady_state_p95_mm\":" << Num(r.steady_state_p95_mm())
      << ",\"steady_state_max_mm\":" << Num(r.steady_state_max_mm())
      << ",\"tracking_mean_mm\":" << Num(r.tracking_mean_mm())
      << ",\"tracking_max_mm\":" << Num(r.tracking_max_mm())
      << ",\"mean_steps_to_reach\":" << Num(r.mean_steps_to_reach())
      << ",\"meets_paper_bars\":" << (r.meets_paper_bars() ? "true" : "false")
      << ",\"is_best\":" << (r.is_best() ? "true" : "false") << "}";
  return out.str();
}

}  // namespace softarm::cli
