#include "libs/report/paper_figures.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "tests/report/test_support.h"
#include "tests/support/result_testing.h"

namespace softarm::report {
namespace {

using testing_support::Keep;

namespace fs = std::filesystem;

TEST(PaperFiguresTest, RunPaperTasksRunsTheTwoTargetsAndTheTwoLinesWithTraces) {
  const env::EnvSettings env;
  const eval::EvalSettings es;
  const eval::EvalReport r = RunPaperTasks(env, es, Ik(env));
  ASSERT_EQ(r.tasks.size(), 4u);
  EXPECT_EQ(r.tasks[0].name, "paper_a");
  EXPECT_FALSE(r.tasks[1].tracking);
  EXPECT_EQ(r.tasks[2].name, "paper_line_1");
  EXPECT_TRUE(r.tasks[3].tracking);
  EXPECT_EQ(r.tasks[0].trace.size(), static_cast<size_t>(es.position_steps));
  EXPECT_TRUE(r.tasks[0].success);  // the exact IK holds the paper's targets
}

using PaperFiguresFileTest = TempDirTest;

TEST_F(PaperFiguresFileTest, WritesOneFigurePerTaskOfTheFirstRun) {
  const env::EnvSettings env;
  const eval::EvalReport r = RunPaperTasks(env, eval::EvalSettings(), Ik(env));
  eval::EvalReport partial;
  partial.tasks = {r.tasks[0]};  // a second run that lacks most tasks
  PaperFigureSettings fs;
  fs.position_title = [](const env::PositionTask& t) { return "P " + t.name; };
  fs.tracking_title = [](const std::string& name) { return "T " + name; };
  std::vector<std::string> written;
  std::string error;
  ASSERT_TRUE(
      Keep(WritePaperFigures(dir_, {{"ik", &r}, {"partial", &partial}}, fs, &written), &error))
      << error;
  EXPECT_EQ(written,
            (std::vector<std::string>{"position_paper_a.svg", "position_paper_b.svg",
                                      "tracking_paper_line_1.svg", "tracking_paper_line_2.svg"}));
  for (const std::string& f : written) EXPECT_TRUE(fs::exists(dir_ / f)) << f;

  fs.tracking_tasks = {"paper_line_2"};
  written.clear();
  ASSERT_TRUE(Keep(WritePaperFigures(dir_, {{"ik", &r}}, fs, &written), &error));
  EXPECT_EQ(written.back(), "tracking_paper_line_2.svg");
  EXPECT_EQ(written.size(), 3u);
}

TEST_F(PaperFiguresFileTest, UnwritableFolderFailsWithAMessage) {
  const env::EnvSettings env;
  std::string error;
  EXPECT_FALSE(Keep(WriteEndOfRunFigures(env, Ik(env), dir_ / "missing" / "plots"), &error));
  EXPECT_FALSE(error.empty());
  ASSERT_TRUE(Keep(WriteEndOfRunFigures(env, Ik(env), dir_), &error)) << error;
  EXPECT_TRUE(fs::exists(dir_ / "tracking_paper_line_2.svg"));
}

}  // namespace
}  // namespace softarm::report
