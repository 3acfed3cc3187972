// softarm watch's table: rows fitted to the terminal, rates that do not jump, and a
// worker held back by the learner or with old episode figures shown as such.
#include "services/train/watch_table.h"

#include <gtest/gtest.h>

#include <sstream>
#include <string>

#include "services/common/metric_names.h"

namespace softarm::train {
namespace {

namespace m = services::metric;
using Clock = std::chrono::steady_clock;

void AddCounter(proto::Metrics& metrics, const std::string& name, double v) {
  proto::Counter* c = metrics.add_counters();
  c->set_name(name);
  c->set_value(static_cast<std::uint64_t>(v));
}

void AddGauge(proto::Metrics& metrics, const std::string& name, double v) {
  proto::Gauge* g = metrics.add_gauges();
  g->set_name(name);
  g->set_value(v);
}

ProcessView Worker(Clock::time_point now, double waiting, double stats_age) {
  ProcessView p;
  p.metrics.set_role(m::kRoleWorker);
  p.metrics.set_source("worker-0");
  AddCounter(p.metrics, m::kEnvSteps, 1234567);
  AddGauge(p.metrics, m::kEnvStepsPerS, 0);  // this window stood still
  AddGauge(p.metrics, m::kPolicyVersion, 42);
  AddGauge(p.metrics, m::kSuccessRate, 0.93);
  AddGauge(p.metrics, m::kMeanFinalDistanceMm, 1.25);
  AddGauge(p.metrics, m::kEpisodeStatsAgeS, stats_age);
  AddGauge(p.metrics, m::kWaitingFraction, waiting);
  p.received = now;
  // 20 s of history at 1000 steps/s on average.
  p.history.push_back({now - std::chrono::seconds(20), {{m::kEnvSteps, 1214567}}});
  p.history.push_back({now, {{m::kEnvSteps, 1234567}}});
  return p;
}

ProcessView Learner(Clock::time_point now) {
  ProcessView p;
  p.metrics.set_role(m::kRoleLearner);
  p.metrics.set_source("learner");
  AddCounter(p.metrics, m::kUpdates, 45600);
  AddCounter(p.metrics, m::kInserted, 1.2e6);
  for (const char* g : {m::kUpdatesPerS, m::kInsertsPerS, m::kReplaySize, m::kSamplesPerInsert,
                        m::kSamplesPerInsertTarget, m::kMeanQ, m::kCriticLoss, m::kPolicyLag,
                        m::kLiveWorkers}) {
    AddGauge(p.metrics, g, 123.456);
  }
  p.received = now;
  return p;
}

RunView View(Clock::time_point now, double waiting, double stats_age) {
  RunView v;
  v.processes["worker-0"] = Worker(now, waiting, stats_age);
  v.processes["learner"] = Learner(now);
  proto::EvaluationReport r;
  r.set_policy_version(41);
  r.set_position_success_rate(1);
  r.set_steady_state_mean_mm(0.05);
  r.set_steady_state_max_mm(0.2);
  r.set_tracking_mean_mm(0.3);
  r.set_tracking_max_mm(0.9);
  v.reports.push_back(r);
  v.best = r;
  return v;
}

TEST(WatchTableTest, NoRowIsWiderThanTheTerminal) {
  const auto now = Clock::now();
  for (int columns : {40, 60, 79, 80, 120, 200}) {
    std::istringstream lines(FormatWatchTable(View(now, 0.9, 40), columns, now));
    std::string line;
    int rows = 0;
    while (std::getline(lines, line)) {
      EXPECT_LE(line.size(), static_cast<size_t>(columns)) << line;
      ++rows;
    }
    EXPECT_GE(rows, 5);
  }
}

TEST(WatchTableTest, AWorkerWaitingForTheLearnerSaysSoWithItsSmoothedRate) {
  const auto now = Clock::now();
  const std::string wide = FormatWatchTable(View(now, 0.9, 40), 200, now);
  // 20000 steps over 20 s, although the last window's gauge said 0/s.
  EXPECT_NE(wide.find("env 1.23M (1.0k/s, waiting)"), std::string::npos) << wide;
  EXPECT_NE(wide.find("success 0.93 (40s ago)"), std::string::npos) << wide;
  const std::string busy = FormatWatchTable(View(now, 0.1, 2), 200, now);
  EXPECT_EQ(busy.find("waiting)"), std::string::npos) << busy;
  EXPECT_NE(busy.find("success 0.93 final"), std::string::npos) << busy;
}

TEST(WatchTableTest, AWorkerWithoutEpisodesShowsNoSuccessRatherThanZero) {
  const auto now = Clock::now();
  RunView v = View(now, 0, 0);
  ProcessView& w = v.processes["worker-0"];
  w.metrics.clear_gauges();
  const std::string table = FormatWatchTable(v, 200, now);
  EXPECT_NE(table.find("no episode ended yet"), std::string::npos) << table;
  EXPECT_EQ(table.find("success 0.00"), std::string::npos) << table;
}

}  // namespace
}  // namespace softarm::train
