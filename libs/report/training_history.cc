#include "libs/report/training_history.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "libs/eval/evaluation.h"

namespace softarm::report {
namespace {

double CounterValue(const proto::Metrics& m, const std::string& name) {
  for (const proto::Counter& c : m.counters()) {
    if (c.name() == name) return static_cast<double>(c.value());
  }
  return 0;
}

// A number the log left out (or logged as null) reads as `fallback`.
double Or(double v, double fallback) { return std::isnan(v) ? fallback : v; }

plot::Series CurveSeries(const NamedHistory& run, double CurvePoint::*x, double CurvePoint::*y) {
  plot::Series s{run.name, {}, {}, "", false, 1.5};
  for (const CurvePoint& p : run.history->curve) {
    s.x.push_back(p.*x);
    s.y.push_back(p.*y);
  }
  return s;
}

}  // namespace

TrainingHistory HistoryFromLog(const MetricsLog& log) {
  TrainingHistory h;
  // Times go through double, as they always have: the seconds are differences of
  // ~1.7e18 ns values, and the same rounding keeps the tables and curves the same.
  double t0 = std::numeric_limits<double>::quiet_NaN(), last = 0;
  std::map<std::string, double> worker_steps;
  for (const MetricsLogEntry& entry : log.entries) {
    if (const auto* m = std::get_if<proto::Metrics>(&entry)) {
      const double t = static_cast<double>(m->time_ns());
      if (std::isnan(t0)) t0 = t;
      last = std::max(last, t);
      if (m->role() == "learner") {
        h.updates = std::max(h.updates, CounterValue(*m, "updates"));
      } else if (m->role() == "worker") {
        double& steps = worker_steps[m->source()];
        steps = std::max(steps, CounterValue(*m, "env_steps"));
      }
      continue;
    }
    const auto& r = std::get<proto::EvaluationReport>(entry);
    const double t = static_cast<double>(r.time_ns());
    if (std::isnan(t0)) t0 = t;
    last = std::max(last, t);
    if (r.baseline()) continue;
    CurvePoint p;
    p.seconds = (t - t0) * 1e-9;
    p.env_steps = static_cast<double>(r.env_steps());
    p.updates = static_cast<double>(r.updates());
    p.position_success = Or(r.position_success_rate(), 0);
    p.steady_mean_mm = r.steady_state_mean_mm();
    p.tracking_mean_mm = r.tracking_mean_mm();
    p.paper_bars = r.meets_paper_bars();
    // An unknown maximum never meets the goal.
    p.precision_goal =
        eval::MeetsPrecisionGoal(p.position_success, Or(r.steady_state_p95_mm(), 1e9),
                                 Or(r.steady_state_max_mm(), 1e9), Or(r.tracking_max_mm(), 1e9));
    h.curve.push_back(p);
  }
  if (!std::isnan(t0)) h.wall_s = (last - t0) * 1e-9;
  for (const auto& [source, steps] : worker_steps) h.env_steps += steps;
  return h;
}

double FirstTime(const TrainingHistory& history, bool CurvePoint::*flag) {
  for (const CurvePoint& p : history.curve) {
    if (p.*flag) return p.seconds;
  }
  return std::nan("");
}

plot::Figure TrainingCurvesFigure(const std::vector<NamedHistory>& runs) {
  plot::Figure fig;
  fig.title = "Training: evaluation of the published policies (held-out suite)";
  plot::Panel success{
      "Position success vs wall time", "seconds since start", "position success rate", {}};
  plot::Panel ss_time{"Steady-state error vs wall time", "seconds since start", "mm", {}, true};
  plot::Panel ss_steps{
      "Steady-state error vs transitions", "transitions inserted by the learner", "mm", {}, true};
  plot::Panel track_steps{
      "Tracking error vs transitions", "transitions inserted by the learner", "mm", {}, true};
  for (const NamedHistory& r : runs) {
    success.series.push_back(CurveSeries(r, &CurvePoint::seconds, &CurvePoint::position_success));
    ss_time.series.push_back(CurveSeries(r, &CurvePoint::seconds, &CurvePoint::steady_mean_mm));
    ss_steps.series.push_back(CurveSeries(r, &CurvePoint::env_steps, &CurvePoint::steady_mean_mm));
    track_steps.series.push_back(
        CurveSeries(r, &CurvePoint::env_steps, &CurvePoint::tracking_mean_mm));
  }
  success.y_min = 0;
  success.y_max = 1;
  // Log axes: the goals sit in the last millimetre, which a linear 0-20 mm axis flattens.
  for (plot::Panel* p : {&ss_time, &ss_steps, &track_steps}) {
    p->y_log = true;
    p->y_max = 100;
  }
  fig.panels = {success, ss_time, ss_steps, track_steps};
  return fig;
}

plot::Figure TrainProgressFigure(const std::vector<proto::EvaluationReport>& reports,
                                 std::int64_t start_ns) {
  plot::Figure fig;
  fig.title = "Training: evaluation of each published policy";
  plot::Series score_t{"score", {}, {}, "", false, 1.5};
  plot::Series ss_t{"steady-state mean (mm)", {}, {}, "", false, 1.5};
  plot::Series tr_t{"tracking mean (mm)", {}, {}, "", false, 1.5};
  plot::Series ss_s = ss_t, tr_s = tr_t, score_s = score_t;
  for (const proto::EvaluationReport& r : reports) {
    const double t = (r.time_ns() - start_ns) * 1e-9;
    const double s = static_cast<double>(r.env_steps());
    score_t.x.push_back(t);
    score_t.y.push_back(r.score());
    ss_t.x.push_back(t);
    ss_t.y.push_back(r.steady_state_mean_mm());
    tr_t.x.push_back(t);
    tr_t.y.push_back(r.tracking_mean_mm());
    score_s.x.push_back(s);
    score_s.y.push_back(r.score());
    ss_s.x.push_back(s);
    ss_s.y.push_back(r.steady_state_mean_mm());
    tr_s.x.push_back(s);
    tr_s.y.push_back(r.tracking_mean_mm());
  }
  plot::Panel p1{"Score vs wall time", "seconds since start", "score", {score_t}};
  plot::Panel p2{"Errors vs wall time", "seconds since start", "mm", {ss_t, tr_t}, true};
  p2.y_log = true;
  p2.y_max = 100;
  plot::Panel p3{"Errors vs transitions inserted",
                 "transitions inserted by the learner",
                 "mm",
                 {ss_s, tr_s},
                 true};
  p3.y_log = true;
  p3.y_max = 100;
  fig.panels = {p1, p2, p3};
  return fig;
}

}  // namespace softarm::report
