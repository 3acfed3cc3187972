// The progress line's formatting: fitted to any width, most important fields kept.
#include "services/train/progress_line.h"

#include <gtest/gtest.h>

#include <optional>
#include <string>
#include <vector>

namespace softarm::train {
namespace {

ProgressFields Busy() {
  ProgressFields f;
  f.elapsed_s = 125;
  f.budget_seconds = 300;
  f.env_steps = 1.234e6;
  f.env_steps_per_s = 12345;
  f.workers_live = 2;
  f.workers = 2;
  f.updates = 45600;
  f.updates_per_s = 350;
  f.train_success = 0.42;
  f.best = BestEvalFields{12, 0.5, 3.214, 4.1, 9.8};
  return f;
}

TEST(ProgressLineTest, FullLineHasEveryField) {
  const std::string line = FullProgressLine(Busy());
  EXPECT_EQ(line,
            "[  125s] 41% of 5m00s, ~2m55s left | env 1.23M steps (12.3k/s) | updates 45.6k "
            "(350/s) | train success 0.42 | best eval v12: success 0.50, steady 3.21 mm, track "
            "4.10/9.80 mm | workers 2/2");
  // What made the redraw wrap in a 160-column terminal.
  EXPECT_GT(line.size(), 160u);
}

TEST(ProgressLineTest, NeverLongerThanTheWidth) {
  ProgressFields no_best = Busy();
  no_best.best.reset();
  no_best.train_success.reset();
  for (const ProgressFields& f : {Busy(), no_best, ProgressFields{}}) {
    for (int w = 1; w <= 240; ++w) {
      const std::string line = FitProgressLine(f, w);
      EXPECT_LE(line.size(), static_cast<size_t>(w)) << line;
      EXPECT_EQ(line.find('\n'), std::string::npos);
      EXPECT_EQ(line.rfind("[", 0), 0u) << "the elapsed time comes first: " << line;
    }
  }
  EXPECT_EQ(FitProgressLine(Busy(), 0), "[");
  EXPECT_EQ(FitProgressLine(Busy(), 1000), FullProgressLine(Busy()));
}

TEST(ProgressLineTest, KeepsTheImportantFieldsFirst) {
  // Short forms first, then the least important fields go.
  EXPECT_EQ(FitProgressLine(Busy(), 159),
            "[  125s] 41% of 5m00s, ~2m55s left | env 1.23M (12.3k/s) | updates 45.6k | train "
            "0.42 | best eval v12: success 0.50, steady 3.21 mm, track 4.10/9.80 mm | w 2/2");
  EXPECT_EQ(FitProgressLine(Busy(), 100),
            "[  125s] 41%, ~2m55s left | env 1.23M (12.3k/s) | best v12: success 0.50, steady "
            "3.21 mm | w 2/2");
  EXPECT_EQ(FitProgressLine(Busy(), 79),
            "[  125s] 41%, ~2m55s left | env 1.23M | best v12: success 0.50, steady 3.21 mm");
  EXPECT_EQ(FitProgressLine(Busy(), 34), "[  125s] 41%, ~2m55s left");
  EXPECT_EQ(FitProgressLine(Busy(), 20), "[  125s] 41% ~2m55s");
  EXPECT_EQ(FitProgressLine(Busy(), 12), "[  125s] 41%");
  EXPECT_EQ(FitProgressLine(Busy(), 9), "[  125s]");
  EXPECT_EQ(FitProgressLine(Busy(), 5), "[  12");
}

TEST(ProgressLineTest, BudgetShareIsTheLargerOfTimeAndSteps) {
  ProgressFields f;
  EXPECT_FALSE(BudgetShare(f));
  EXPECT_FALSE(SecondsLeft(f));
  f.elapsed_s = 30;
  f.budget_seconds = 100;
  EXPECT_DOUBLE_EQ(*BudgetShare(f), 0.3);
  EXPECT_DOUBLE_EQ(*SecondsLeft(f), 70);
  f.budget_env_steps = 1000;
  f.env_steps = 500;
  f.env_steps_per_s = 10;  // 50 s to go at this rate, later than the 70 s? no: 50 < 70
  EXPECT_DOUBLE_EQ(*BudgetShare(f), 0.5);
  EXPECT_DOUBLE_EQ(*SecondsLeft(f), 50);
  EXPECT_NE(FullProgressLine(f).find("50% of 1.0k steps, ~50s left"), std::string::npos)
      << FullProgressLine(f);
  // Steps only, no rate reported yet: the mean rate so far.
  f.budget_seconds = 0;
  f.env_steps_per_s = 0;
  EXPECT_DOUBLE_EQ(*SecondsLeft(f), 30);
  // Nothing done yet: the share is known, the time left is not.
  f.env_steps = 0;
  EXPECT_DOUBLE_EQ(*BudgetShare(f), 0);
  EXPECT_FALSE(SecondsLeft(f));
  EXPECT_NE(FullProgressLine(f).find("] 0% of 1.0k steps |"), std::string::npos)
      << FullProgressLine(f);
  // Past the budget: capped.
  f.env_steps = 5000;
  EXPECT_DOUBLE_EQ(*BudgetShare(f), 1);
  EXPECT_DOUBLE_EQ(*SecondsLeft(f), 0);
}

TEST(ProgressLineTest, NoBudgetNoShare) {
  ProgressFields f = Busy();
  f.budget_seconds = 0;
  EXPECT_EQ(FullProgressLine(f).rfind("[  125s] | env", 0), 0u) << FullProgressLine(f);
}

TEST(ProgressLineTest, Formats) {
  EXPECT_EQ(FormatDuration(0), "0s");
  EXPECT_EQ(FormatDuration(59.4), "59s");
  EXPECT_EQ(FormatDuration(125), "2m05s");
  EXPECT_EQ(FormatDuration(3725), "1h02m");
  EXPECT_EQ(FormatDuration(-5), "0s");
  EXPECT_EQ(FormatCount(950), "950");
  EXPECT_EQ(FormatCount(12345), "12.3k");
  EXPECT_EQ(FormatCount(1.234e6), "1.23M");
}

TEST(ProgressLineTest, WrapsMessagesAtSpaces) {
  EXPECT_EQ(WrapForTerminal("short message", 80), "short message");
  EXPECT_EQ(WrapForTerminal("softarm train: run x (preset default) in /tmp/a/b", 30),
            "softarm train: run x (preset\n  default) in /tmp/a/b");
  // A word longer than the line stays whole.
  EXPECT_EQ(WrapForTerminal("a /a/very/long/path/that/does/not/fit b", 10),
            "a\n  /a/very/long/path/that/does/not/fit\n  b");
}

TEST(ProgressLineTest, WorkersHeldBackByTheLearnerSaySo) {
  ProgressFields f = Busy();
  f.waiting_fraction = 0.8;
  EXPECT_NE(FullProgressLine(f).find("env 1.23M steps (12.3k/s, waiting for the learner)"),
            std::string::npos);
  f.waiting_fraction = 0.2;
  EXPECT_EQ(FullProgressLine(f).find("waiting"), std::string::npos);
}

TEST(ProgressLineTest, AnOldTrainingSuccessShowsItsAge) {
  ProgressFields f = Busy();
  f.train_success_age_s = 40;
  EXPECT_NE(FullProgressLine(f).find("train success 0.42 (40s ago)"), std::string::npos);
  f.train_success_age_s = 3;
  EXPECT_NE(FullProgressLine(f).find("train success 0.42 |"), std::string::npos);
}

TEST(EtaSmootherTest, CountsDownSteadilyThroughANoisyRate) {
  EtaSmoother eta;
  // A true 300 s left at t=0, estimates swinging +-20 % around it (the alternating
  // 0/s lines of a 2-core run gave 4 to 15 minutes).
  std::optional<double> shown = eta.Update(300, 0);
  ASSERT_TRUE(shown);
  double last = *shown;
  for (int t = 10; t <= 200; t += 10) {
    const double truth = 300 - t;
    const double noisy = truth * (t % 20 == 0 ? 1.2 : 0.8);
    shown = eta.Update(noisy, t);
    ASSERT_TRUE(shown);
    EXPECT_LE(*shown, last) << "t=" << t;  // never up
    EXPECT_NEAR(*shown, truth, 0.25 * truth + 5) << "t=" << t;
    last = *shown;
  }
}

TEST(EtaSmootherTest, FollowsARateThatReallyChanged) {
  EtaSmoother eta;
  ASSERT_TRUE(eta.Update(100, 0));
  // The rate halves: the estimate doubles and stays there.
  std::optional<double> shown;
  for (int t = 1; t <= 12; ++t) shown = eta.Update(2 * (100 - t), t);
  ASSERT_TRUE(shown);
  EXPECT_NEAR(*shown, 2 * (100 - 12), 2);
  // No estimate: the last figure stays.
  EXPECT_EQ(eta.Update(std::nullopt, 13), shown);
}

TEST(FitFieldsTest, DropsTheLeastImportantFirstAndKeepsSeparators) {
  std::vector<LineField> f = {{0, {"[id]"}, ""}, {2, {"alpha long", "alpha"}, " "},
                              {1, {"beta long", "beta"}, " | "}};
  EXPECT_EQ(FitFields(f, 100), "[id] alpha long | beta long");
  EXPECT_EQ(FitFields(f, 22), "[id] alpha | beta long");
  EXPECT_EQ(FitFields(f, 14), "[id] | beta");
  EXPECT_EQ(FitFields(f, 3), "[id");
}

}  // namespace
}  // namespace softarm::train
