#include "libs/report/training_history.h"

#include <gtest/gtest.h>

#include <cmath>

namespace softarm::report {
namespace {

constexpr std::int64_t kT0 = 1'700'000'000'000'000'000LL;

std::int64_t At(double seconds) { return kT0 + static_cast<std::int64_t>(seconds * 1e9); }

proto::Metrics Counters(const std::string& source, const std::string& role, double seconds,
                        const std::string& counter, std::uint64_t value) {
  proto::Metrics m;
  m.set_source(source);
  m.set_role(role);
  m.set_time_ns(At(seconds));
  proto::Counter* c = m.add_counters();
  c->set_name(counter);
  c->set_value(value);
  return m;
}

proto::EvaluationReport Report(double seconds, double success, double steady_max,
                               double tracking_max, bool bars, bool baseline = false) {
  proto::EvaluationReport r;
  r.set_baseline(baseline);
  r.set_time_ns(At(seconds));
  r.set_env_steps(1000);
  r.set_updates(10);
  r.set_position_success_rate(success);
  r.set_steady_state_mean_mm(steady_max / 2);
  r.set_steady_state_max_mm(steady_max);
  r.set_tracking_mean_mm(tracking_max / 2);
  r.set_tracking_max_mm(tracking_max);
  r.set_meets_paper_bars(bars);
  return r;
}

TEST(TrainingHistoryTest, EmptyLogGivesEmptyHistory) {
  const TrainingHistory h = HistoryFromLog({});
  EXPECT_TRUE(h.curve.empty());
  EXPECT_EQ(h.wall_s, 0);
  EXPECT_EQ(h.env_steps, 0);
  EXPECT_TRUE(std::isnan(FirstTime(h, &CurvePoint::paper_bars)));
}

TEST(TrainingHistoryTest, SumsEachWorkersLatestStepsAndKeepsTheLearnersMostUpdates) {
  MetricsLog log;
  log.entries = {Counters("worker-0", "worker", 0, "env_steps", 1000),
                 Counters("worker-1", "worker", 1, "env_steps", 500),
                 Counters("worker-0", "worker", 9, "env_steps", 1234),
                 Counters("worker-1", "worker", 9, "env_steps", 1234),
                 Counters("learner", "learner", 5, "updates", 777),
                 Counters("learner", "learner", 10, "updates", 700),
                 Counters("evaluator", "evaluator", 12, "env_steps", 99999)};
  const TrainingHistory h = HistoryFromLog(log);
  EXPECT_EQ(h.env_steps, 2468);
  EXPECT_EQ(h.updates, 777);
  EXPECT_DOUBLE_EQ(h.wall_s, 12);  // every entry counts for the wall time
}

TEST(TrainingHistoryTest, CurveLeavesTheBaselineOutAndFindsTheFirstGoal) {
  MetricsLog log;
  log.entries = {Counters("worker-0", "worker", 0, "env_steps", 1),
                 Report(1, 1.0, 0.0, 0.0, true, /*baseline=*/true), Report(2, 0.5, 9, 9, false),
                 Report(4, 1.0, 2.5, 4, true), Report(6, 1.0, 0.8, 1.5, true)};
  const TrainingHistory h = HistoryFromLog(log);
  ASSERT_EQ(h.curve.size(), 3u);
  EXPECT_DOUBLE_EQ(h.curve[0].seconds, 2);
  EXPECT_EQ(h.curve[0].position_success, 0.5);
  EXPECT_EQ(h.curve[1].steady_mean_mm, 1.25);
  EXPECT_DOUBLE_EQ(FirstTime(h, &CurvePoint::paper_bars), 4);
  EXPECT_DOUBLE_EQ(FirstTime(h, &CurvePoint::precision_goal), 6);
}

TEST(TrainingHistoryTest, UnknownMaximaNeverMeetThePrecisionGoal) {
  proto::EvaluationReport r = Report(1, 1.0, 0.5, 0.5, true);
  r.set_steady_state_max_mm(std::nan(""));  // logged as null
  r.set_position_success_rate(std::nan(""));
  MetricsLog log;
  log.entries = {r};
  const TrainingHistory h = HistoryFromLog(log);
  ASSERT_EQ(h.curve.size(), 1u);
  EXPECT_FALSE(h.curve[0].precision_goal);
  EXPECT_EQ(h.curve[0].position_success, 0);
}

TEST(TrainingHistoryTest, FiguresHaveOneSeriesPerRun) {
  MetricsLog log;
  log.entries = {Report(2, 0.5, 9, 9, false), Report(4, 1.0, 2.5, 4, true)};
  const TrainingHistory h = HistoryFromLog(log);
  const plot::Figure fig = TrainingCurvesFigure({{"a", &h}, {"b", &h}});
  ASSERT_EQ(fig.panels.size(), 4u);
  ASSERT_EQ(fig.panels[0].series.size(), 2u);
  EXPECT_EQ(fig.panels[0].series[1].name, "b");
  EXPECT_EQ(fig.panels[0].series[0].x.size(), 2u);

  const plot::Figure train =
      TrainProgressFigure({std::get<proto::EvaluationReport>(log.entries[0])}, At(0));
  ASSERT_EQ(train.panels.size(), 3u);
  EXPECT_DOUBLE_EQ(train.panels[0].series[0].x[0], 2);
}

}  // namespace
}  // namespace softarm::report
