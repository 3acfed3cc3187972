// A run's metrics log (report::ReadMetricsLog) as columns, and evaluation reports as
// dicts (libs/python/bindings.h). softarm/__init__.py makes DataFrames of the columns.
#include <pybind11/stl.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <string>
#include <variant>
#include <vector>

#include "libs/python/bindings.h"
#include "libs/report/metrics_log.h"

namespace softarm::python {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

template <typename T>
py::array_t<T> ToArray(const std::vector<T>& v) {
  py::array_t<T> out(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), out.mutable_data());
  return out;
}

py::array_t<bool> ToBoolArray(const std::vector<char>& v) {
  py::array_t<bool> out(static_cast<py::ssize_t>(v.size()));
  for (std::size_t i = 0; i < v.size(); ++i) out.mutable_data()[i] = v[i] != 0;
  return out;
}

// Columns of the metrics snapshots: time_ns, seq, source, role, then one float64 column
// per counter and gauge name (NaN where a snapshot lacks it; a gauge named like a counter
// gets a "gauge." prefix).
py::dict MetricsColumns(const std::vector<const proto::Metrics*>& rows) {
  std::vector<std::int64_t> time_ns;
  std::vector<std::uint64_t> seq;
  py::list source, role;
  std::map<std::string, std::vector<double>> values;
  std::vector<std::string> order;
  const std::size_t n = rows.size();
  auto column = [&](const std::string& name) -> std::vector<double>& {
    auto it = values.find(name);
    if (it == values.end()) {
      order.push_back(name);
      it = values.emplace(name, std::vector<double>(n, kNaN)).first;
    }
    return it->second;
  };
  std::map<std::string, bool> counter_names;
  for (const proto::Metrics* m : rows) {
    for (const proto::Counter& c : m->counters()) counter_names[c.name()] = true;
  }
  for (std::size_t i = 0; i < n; ++i) {
    const proto::Metrics& m = *rows[i];
    time_ns.push_back(m.time_ns());
    seq.push_back(m.seq());
    source.append(m.source());
    role.append(m.role());
    for (const proto::Counter& c : m.counters())
      column(c.name())[i] = static_cast<double>(c.value());
    for (const proto::Gauge& g : m.gauges()) {
      column(counter_names.count(g.name()) ? "gauge." + g.name() : g.name())[i] = g.value();
    }
  }
  py::dict out;
  out["time_ns"] = ToArray(time_ns);
  out["seq"] = ToArray(seq);
  out["source"] = py::array(source);
  out["role"] = py::array(role);
  for (const std::string& name : order) out[py::str(name)] = ToArray(values[name]);
  return out;
}

// Columns of the evaluation reports, the fields the log keeps (metrics_log.h), in order.
py::dict ReportColumns(const std::vector<const proto::EvaluationReport*>& rows) {
  std::vector<std::uint64_t> policy_version, updates, env_steps;
  std::vector<std::int64_t> time_ns;
  std::vector<char> baseline, meets_paper_bars, is_best;
  std::vector<double> score, success, ss_mean, ss_p95, ss_max, tr_mean, tr_max, steps;
  for (const proto::EvaluationReport* r : rows) {
    policy_version.push_back(r->policy_version());
    baseline.push_back(r->baseline());
    time_ns.push_back(r->time_ns());
    updates.push_back(r->updates());
    env_steps.push_back(r->env_steps());
    score.push_back(r->score());
    success.push_back(r->position_success_rate());
    ss_mean.push_back(r->steady_state_mean_mm());
    ss_p95.push_back(r->steady_state_p95_mm());
    ss_max.push_back(r->steady_state_max_mm());
    tr_mean.push_back(r->tracking_mean_mm());
    tr_max.push_back(r->tracking_max_mm());
    steps.push_back(r->mean_steps_to_reach());
    meets_paper_bars.push_back(r->meets_paper_bars());
    is_best.push_back(r->is_best());
  }
  py::dict out;
  out["policy_version"] = ToArray(policy_version);
  out["baseline"] = ToBoolArray(baseline);
  out["time_ns"] = ToArray(time_ns);
  out["updates"] = ToArray(updates);
  out["env_steps"] = ToArray(env_steps);
  out["score"] = ToArray(score);
  out["position_success_rate"] = ToArray(success);
  out["steady_state_mean_mm"] = ToArray(ss_mean);
  out["steady_state_p95_mm"] = ToArray(ss_p95);
  out["steady_state_max_mm"] = ToArray(ss_max);
  out["tracking_mean_mm"] = ToArray(tr_mean);
  out["tracking_max_mm"] = ToArray(tr_max);
  out["mean_steps_to_reach"] = ToArray(steps);
  out["meets_paper_bars"] = ToBoolArray(meets_paper_bars);
  out["is_best"] = ToBoolArray(is_best);
  return out;
}

py::dict ReadLog(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw FileMissing(path + ": no such file");
  if (!std::filesystem::is_regular_file(path, ec)) throw FileError(path + ": not a regular file");
  report::MetricsLog log;
  {
    py::gil_scoped_release release;
    log = report::ReadMetricsLog(path);
  }
  std::vector<const proto::Metrics*> metrics;
  std::vector<const proto::EvaluationReport*> reports;
  for (const report::MetricsLogEntry& e : log.entries) {
    if (const auto* m = std::get_if<proto::Metrics>(&e)) metrics.push_back(m);
    if (const auto* r = std::get_if<proto::EvaluationReport>(&e)) reports.push_back(r);
  }
  py::dict out;
  out["metrics"] = MetricsColumns(metrics);
  out["reports"] = ReportColumns(reports);
  out["malformed_lines"] = log.malformed_lines;
  out["first_error"] = log.first_error;
  return out;
}

}  // namespace

py::dict ReportToDict(const proto::EvaluationReport& r) {
  py::dict out;
  out["policy_version"] = r.policy_version();
  out["baseline"] = r.baseline();
  out["updates"] = r.updates();
  out["env_steps"] = r.env_steps();
  out["time_ns"] = r.time_ns();
  out["score"] = r.score();
  out["success_rate"] = r.success_rate();
  out["position_success_rate"] = r.position_success_rate();
  out["steady_state_mean_mm"] = r.steady_state_mean_mm();
  out["steady_state_p95_mm"] = r.steady_state_p95_mm();
  out["steady_state_max_mm"] = r.steady_state_max_mm();
  out["tracking_mean_mm"] = r.tracking_mean_mm();
  out["tracking_max_mm"] = r.tracking_max_mm();
  out["mean_steps_to_reach"] = r.mean_steps_to_reach();
  out["meets_paper_bars"] = r.meets_paper_bars();
  out["unreachable_count"] = r.unreachable_count();
  py::dict speeds;
  std::vector<double> speed, mean, max;
  std::vector<std::uint32_t> count, unreachable;
  for (const proto::TrackingSpeed& s : r.tracking_by_speed()) {
    speed.push_back(s.speed_mm_per_step());
    count.push_back(s.count());
    unreachable.push_back(s.unreachable());
    mean.push_back(s.mean_mm());
    max.push_back(s.max_mm());
  }
  speeds["speed_mm_per_step"] = ToArray(speed);
  speeds["count"] = ToArray(count);
  speeds["unreachable"] = ToArray(unreachable);
  speeds["mean_mm"] = ToArray(mean);
  speeds["max_mm"] = ToArray(max);
  out["tracking_by_speed"] = speeds;
  py::list name, kind;
  std::vector<char> ok, unreach;
  std::vector<int> reach;
  std::vector<double> ss, tmean, tmax, sp;
  for (const proto::TaskResult& t : r.tasks()) {
    name.append(t.task_name());
    kind.append(proto::TaskKind_Name(t.kind()));
    ok.push_back(t.success());
    unreach.push_back(t.unreachable());
    reach.push_back(t.steps_to_reach());
    ss.push_back(t.steady_state_error_mm());
    tmean.push_back(t.mean_tracking_error_mm());
    tmax.push_back(t.max_tracking_error_mm());
    sp.push_back(t.speed_mm_per_step());
  }
  py::dict tasks;
  tasks["name"] = py::array(name);
  tasks["kind"] = py::array(kind);
  tasks["success"] = ToBoolArray(ok);
  tasks["unreachable"] = ToBoolArray(unreach);
  tasks["steps_to_reach"] = ToArray(reach);
  tasks["steady_state_error_mm"] = ToArray(ss);
  tasks["mean_tracking_error_mm"] = ToArray(tmean);
  tasks["max_tracking_error_mm"] = ToArray(tmax);
  tasks["speed_mm_per_step"] = ToArray(sp);
  out["tasks"] = tasks;
  return out;
}

void BindRuns(py::module_& m) { m.def("_read_metrics_log", &ReadLog, py::arg("path")); }

}  // namespace softarm::python
