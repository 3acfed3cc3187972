#include "services/cli/prometheus_exporter.h"

#include <prometheus/text_serializer.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>
#include <utility>

#include "services/common/metric_names.h"

namespace softarm::cli {
namespace {

using prometheus::ClientMetric;
using prometheus::MetricFamily;
using prometheus::MetricType;

// Families by name, in name order, so the exposition is stable between scrapes.
class FamilySet {
 public:
  void Add(const std::string& name, MetricType type, const std::string& help,
           std::vector<ClientMetric::Label> labels, double value) {
    if (!std::isfinite(value)) return;
    MetricFamily& family = families_[name];
    if (family.name.empty()) {
      family.name = name;
      family.type = type;
      family.help = help;
    }
    // One name, one type: a second role reporting the name with the other type is
    // dropped rather than make the whole exposition invalid.
    if (family.type != type) return;
    ClientMetric metric;
    metric.label = std::move(labels);
    if (type == MetricType::Counter) {
      metric.counter.value = value;
    } else {
      metric.gauge.value = value;
    }
    family.metric.push_back(std::move(metric));
  }

  std::vector<MetricFamily> Take() {
    std::vector<MetricFamily> out;
    out.reserve(families_.size());
    for (auto& [name, family] : families_) out.push_back(std::move(family));
    return out;
  }

 private:
  std::map<std::string, MetricFamily> families_;
};

// The metrics-topic names that carry a value after a fixed prefix, and the label it becomes.
struct LabelledName {
  std::string_view prefix;
  std::string_view family;
  std::string_view label;
};
constexpr LabelledName kLabelledNames[] = {
    {services::metric::kBatchesTakenPrefix, "batches_taken", "worker"},
    {services::metric::kRejectedPrefix, "rejected", "reason"},
};

std::vector<ClientMetric::Label> WithLabel(std::vector<ClientMetric::Label> labels,
                                           const PrometheusSeriesName& series) {
  if (series.label.empty()) return labels;
  labels.push_back({series.label, series.value});
  std::sort(
      labels.begin(), labels.end(),
      [](const ClientMetric::Label& a, const ClientMetric::Label& b) { return a.name < b.name; });
  return labels;
}

// The HELP of a family: a labelled one is named by its pattern ("batches_taken.<worker>"),
// not by whichever series came first.
std::string HelpName(const std::string& name, const PrometheusSeriesName& series) {
  if (series.label.empty()) return name;
  return name.substr(0, name.size() - series.value.size()) + "<" + series.label + ">";
}

std::string UnitHelp(const std::string& name, const std::string& unit, const std::string& role) {
  std::string help = name;
  if (!unit.empty()) help += " (" + unit + ")";
  return help + ", as reported by the " + role;
}

void AddReport(FamilySet& set, const std::string& run_id, const std::string& kind,
               const proto::EvaluationReport& r) {
  const std::string process = r.evaluator_id().empty() ? "evaluator" : r.evaluator_id();
  const std::vector<ClientMetric::Label> labels = {
      {"kind", kind}, {"process", process}, {"role", "evaluator"}, {"run", run_id}};
  const auto gauge = [&](const char* name, const char* help, double value) {
    set.Add(std::string("softarm_eval_") + name, MetricType::Gauge, help, labels, value);
  };
  gauge("policy_version", "policy version the report scores", r.policy_version());
  gauge("score", "evaluation score (lower is better)", r.score());
  gauge("position_success_rate", "fraction of position targets held", r.position_success_rate());
  gauge("steady_state_mean_mm", "steady-state error, mean over position targets (mm)",
        r.steady_state_mean_mm());
  gauge("steady_state_p95_mm", "steady-state error, 95th percentile (mm)", r.steady_state_p95_mm());
  gauge("steady_state_max_mm", "steady-state error, worst position target (mm)",
        r.steady_state_max_mm());
  gauge("tracking_mean_mm", "tracking error, mean over trajectories (mm)", r.tracking_mean_mm());
  gauge("tracking_max_mm", "tracking error, worst trajectory (mm)", r.tracking_max_mm());
  gauge("meets_paper_bars", "1 when the report meets the paper's bars",
        r.meets_paper_bars() ? 1.0 : 0.0);
}

}  // namespace

std::string PrometheusName(std::string_view name) {
  std::string out;
  out.reserve(name.size() + 1);
  for (char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9');
    out += ok ? c : '_';
  }
  if (out.empty() || (out[0] >= '0' && out[0] <= '9')) out.insert(out.begin(), '_');
  return out;
}

std::string PrometheusMetricName(std::string_view name) {
  std::string out = PrometheusName(name);
  // Prometheus spells units out in names (promtool lints abbreviations).
  const auto ends_with = [&](std::string_view suffix) { return out.ends_with(suffix); };
  if (ends_with("_per_s")) {
    out.replace(out.size() - 1, 1, "second");
  } else if (ends_with("_s")) {
    out.replace(out.size() - 1, 1, "seconds");
  }
  return out;
}

PrometheusSeriesName SplitMetricName(std::string_view name) {
  for (const LabelledName& l : kLabelledNames) {
    if (name.size() > l.prefix.size() && name.starts_with(l.prefix)) {
      return {std::string(l.family), std::string(l.label),
              std::string(name.substr(l.prefix.size()))};
    }
  }
  return {std::string(name), "", ""};
}

std::vector<MetricFamily> RunFamilies(const RunView& view, const std::string& run_id,
                                      std::chrono::steady_clock::time_point now) {
  FamilySet set;
  for (const auto& [source, p] : view.processes) {
    const std::string role = p.metrics.role().empty() ? "unknown" : p.metrics.role();
    const std::vector<ClientMetric::Label> labels = {
        {"process", source}, {"role", role}, {"run", run_id}};
    for (const proto::Counter& c : p.metrics.counters()) {
      const PrometheusSeriesName series = SplitMetricName(c.name());
      set.Add("softarm_" + PrometheusMetricName(series.family) + "_total", MetricType::Counter,
              UnitHelp(HelpName(c.name(), series), c.unit(), role), WithLabel(labels, series),
              c.value());
    }
    for (const proto::Gauge& g : p.metrics.gauges()) {
      const PrometheusSeriesName series = SplitMetricName(g.name());
      set.Add("softarm_" + PrometheusMetricName(series.family), MetricType::Gauge,
              UnitHelp(HelpName(g.name(), series), g.unit(), role), WithLabel(labels, series),
              g.value());
    }
    const double age = std::chrono::duration<double>(now - p.received).count();
    set.Add("softarm_last_seen_seconds", MetricType::Gauge,
            "seconds since the process's last metrics snapshot", labels, age);
    set.Add("softarm_up", MetricType::Gauge,
            "1 while the process's metrics are fresh (seen within 10 s)", labels,
            age <= std::chrono::duration<double>(kPrometheusStaleAfter).count() ? 1.0 : 0.0);
  }
  if (!view.reports.empty()) AddReport(set, run_id, "latest", view.reports.back());
  if (view.best) AddReport(set, run_id, "best", *view.best);
  if (view.baseline) AddReport(set, run_id, "baseline", *view.baseline);
  set.Add("softarm_eval_reports_total", MetricType::Counter,
          "evaluation reports of learned policies received by this exporter", {{"run", run_id}},
          static_cast<double>(view.reports.size()));
  return set.Take();
}

std::string RenderPrometheusText(const std::vector<MetricFamily>& families) {
  std::ostringstream out;
  prometheus::TextSerializer().Serialize(out, families);
  return out.str();
}

class PrometheusEndpoint::Collector : public prometheus::Collectable {
 public:
  Collector(const RunMonitor& monitor, std::string run_id)
      : monitor_(monitor), run_id_(std::move(run_id)) {}
  std::vector<MetricFamily> Collect() const override {
    return RunFamilies(monitor_.View(), run_id_, std::chrono::steady_clock::now());
  }

 private:
  const RunMonitor& monitor_;
  const std::string run_id_;
};

PrometheusEndpoint::PrometheusEndpoint(const std::string& bind_address, const RunMonitor& monitor,
                                       std::string run_id)
    : collector_(std::make_shared<Collector>(monitor, std::move(run_id))),
      exposer_(std::make_unique<prometheus::Exposer>(bind_address)) {
  exposer_->RegisterCollectable(collector_);
}

PrometheusEndpoint::~PrometheusEndpoint() = default;

std::vector<int> PrometheusEndpoint::Ports() const { return exposer_->GetListeningPorts(); }

}  // namespace softarm::cli
