// Every figure the tools write (train's plots, plot-eval's and report's figures) keeps
// all of its text inside the canvas: each <text> element, measured with the chart
// writer's width table, lies inside the viewBox.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "libs/report/comparison.h"
#include "libs/report/paper_figures.h"
#include "libs/report/policy_evaluation.h"
#include "libs/report/training_history.h"
#include "tests/plot/svg_text_bounds.h"
#include "tests/report/test_support.h"
#include "tests/support/result_testing.h"

namespace softarm::report {
namespace {

using testing_support::Keep;

namespace fs = std::filesystem;

// Checks every .svg in `dir`; returns how many there were. With SOFTARM_KEEP_FIGURES
// set to a folder, the figures are copied there to look at.
int ExpectAllTextInside(const fs::path& dir) {
  if (const char* keep = std::getenv("SOFTARM_KEEP_FIGURES")) {
    const fs::path to = fs::path(keep) / dir.filename();
    fs::create_directories(to);
    fs::copy(dir, to, fs::copy_options::overwrite_existing | fs::copy_options::recursive);
  }
  int n = 0;
  for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
    if (e.path().extension() != ".svg") continue;
    ++n;
    EXPECT_EQ(plot::testing::TextOutsideViewBox(ReadAll(e.path())), "") << e.path().filename();
  }
  return n;
}

proto::EvaluationReport Report(double t_s, double steps, double score, double ss, double tr) {
  proto::EvaluationReport r;
  r.set_time_ns(static_cast<std::int64_t>(t_s * 1e9));
  r.set_env_steps(static_cast<std::uint64_t>(steps));
  r.set_score(score);
  r.set_steady_state_mean_mm(ss);
  r.set_tracking_mean_mm(tr);
  return r;
}

using FigureBoundsTest = TempDirTest;

// softarm train: plots/training.svg and the best policy's position_*/tracking_* figures.
TEST_F(FigureBoundsTest, TrainFigures) {
  const std::vector<proto::EvaluationReport> reports = {
      Report(10, 5e4, -50, 25, 30), Report(60, 4e5, 20, 8, 12), Report(300, 2.5e6, 60, 2, 3)};
  std::string error;
  ASSERT_TRUE(Keep(
      plot::WriteSvg((dir_ / "training.svg").string(), TrainProgressFigure(reports, 0)), &error))
      << error;
  const env::EnvSettings env;
  ASSERT_TRUE(Keep(WriteEndOfRunFigures(env, Ik(env), dir_), &error)) << error;
  EXPECT_EQ(ExpectAllTextInside(dir_), 5);
}

// softarm plot-eval: the policy next to the IK baseline.
TEST_F(FigureBoundsTest, PlotEvalFigures) {
  EvaluatedPolicy policy;
  policy.file_name = "best_policy.pb";
  policy.run_id = "run_20261215_134500";
  policy.policy_version = 12345;
  policy.policy = Ik(policy.env);
  PolicyEvaluationSettings settings;
  settings.command = "softarm plot-eval --policy best_policy.pb --out-dir x";
  settings.eval = SmallSuite();
  PolicyEvaluationOutput out;
  std::string error;
  ASSERT_TRUE(Keep(WritePolicyEvaluation(policy, settings, dir_, &out), &error)) << error;
  EXPECT_EQ(ExpectAllTextInside(dir_), static_cast<int>(out.figures.size()));
  EXPECT_GE(out.figures.size(), 4u);
}

// softarm report: trace figures of every run, training curves and the speed sweep, with
// run names as long as run ids get.
TEST_F(FigureBoundsTest, ReportFigures) {
  const env::EnvSettings env;
  auto run = [&](const std::string& name) {
    ComparedRun r;
    r.name = name;
    r.env = env;
    r.policy = Ik(env);
    MetricsLog log;
    proto::Metrics start;
    start.set_time_ns(1'000'000'000);
    log.entries = {start, Report(4, 1e5, 10, 3, 4)};
    r.history = HistoryFromLog(log);
    return r;
  };
  ComparisonSettings settings;
  settings.command = "softarm report";
  settings.eval = SmallSuite();
  settings.speeds = {0.5, 1.0};
  settings.robustness = false;
  ComparisonOutput out;
  std::string error;
  ASSERT_TRUE(
      Keep(WriteComparison({run("run_20261215_134500_ddpg"), run("run_20261216_090000_td3")},
                           settings, dir_, &out),
           &error))
      << error;
  EXPECT_EQ(ExpectAllTextInside(dir_), static_cast<int>(out.figures.size()));
}

}  // namespace
}  // namespace softarm::report
