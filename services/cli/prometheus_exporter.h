// `softarm watch --prometheus ADDR`: a run's metrics in the Prometheus text format at
// http://ADDR/metrics, read from the run's metrics and evaluation-report topics.
//
// Every counter and gauge a process reports becomes softarm_<name> (units spelled out:
// updates_per_s is softarm_updates_per_second; counters with the conventional _total suffix),
// labelled run, role and process (the sender's source name); per process softarm_up (1 while its
// metrics are fresh) and softarm_last_seen_seconds; per kind of evaluation report (latest, best,
// baseline) softarm_eval_* gauges labelled kind, and softarm_eval_reports_total. What a name
// on the metrics topic carries after a fixed prefix is a label, not part of the Prometheus
// name, so one family holds every worker's or reason's series: batches_taken.<worker> is
// softarm_batches_taken_total{worker="<worker>"}, rejected_<reason> is
// softarm_rejected_total{reason="<reason>"}. Labels are in name order. Names are sanitised
// to [a-zA-Z0-9_]; values are the ones last reported (counter resets after a process
// restart show as resets, as Prometheus expects).
//
// Contract: RunFamilies() is a pure function of the view. PrometheusEndpoint starts an
// HTTP server (civetweb, from prometheus-cpp) on construction and throws
// std::runtime_error when it cannot bind; each scrape takes one copy of the monitor's
// view under its mutex, so scrapes never block the subscriber threads for long.
#ifndef SOFTARM_SERVICES_CLI_PROMETHEUS_EXPORTER_H_
#define SOFTARM_SERVICES_CLI_PROMETHEUS_EXPORTER_H_

#include <prometheus/collectable.h>
#include <prometheus/exposer.h>
#include <prometheus/metric_family.h>

#include <chrono>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "services/train/run_monitor.h"

namespace softarm::cli {

// The run monitor is train's (services/train/run_monitor.h); watch and this endpoint read it.
using train::ProcessView;
using train::RunMonitor;
using train::RunView;

// Metrics older than this mark a process down (softarm_up 0).
inline constexpr std::chrono::seconds kPrometheusStaleAfter{10};

// [a-zA-Z0-9_] only, not starting with a digit: what Prometheus accepts in a name.
std::string PrometheusName(std::string_view name);

// A softarm metric's name as Prometheus spells it: PrometheusName() with the units spelled
// out (updates_per_s -> updates_per_second, uptime_s -> uptime_seconds).
std::string PrometheusMetricName(std::string_view name);

// A metrics-topic name split into the Prometheus family it belongs to and, for a name that
// carries a worker or a reject reason after its prefix (services/common/metric_names.h),
// that value as a label: "batches_taken.worker-0" is {"batches_taken", "worker",
// "worker-0"}; any other name is {name, "", ""}.
struct PrometheusSeriesName {
  std::string family;
  std::string label;  // empty when the name carries no label
  std::string value;
};
PrometheusSeriesName SplitMetricName(std::string_view name);

std::vector<prometheus::MetricFamily> RunFamilies(const RunView& view, const std::string& run_id,
                                                  std::chrono::steady_clock::time_point now);

// The families in the text exposition format (what /metrics serves).
std::string RenderPrometheusText(const std::vector<prometheus::MetricFamily>& families);

class PrometheusEndpoint {
 public:
  // `bind_address` is host:port, e.g. 127.0.0.1:9464. `monitor` must outlive this.
  PrometheusEndpoint(const std::string& bind_address, const RunMonitor& monitor,
                     std::string run_id);
  ~PrometheusEndpoint();
  PrometheusEndpoint(const PrometheusEndpoint&) = delete;
  PrometheusEndpoint& operator=(const PrometheusEndpoint&) = delete;

  // The ports the server listens on (useful with port 0).
  std::vector<int> Ports() const;

 private:
  class Collector;
  std::shared_ptr<Collector> collector_;
  std::unique_ptr<prometheus::Exposer> exposer_;
};

}  // namespace softarm::cli

#endif  // SOFTARM_SERVICES_CLI_PROMETHEUS_EXPORTER_H_
