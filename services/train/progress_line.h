// The progress line of `softarm train`: what a run has done so far, fitted to the width
// of the terminal it is redrawn on (with "\r"), so that a redraw never wraps and every
// refresh stays on one line.
//
// Contract: FitProgressLine() and FullProgressLine() are pure; the fitted line is plain
// ASCII and never longer than the width it is given (so columns == bytes). Fields are
// shortened, then dropped, least important first (ProgressFields lists them most
// important first); only when the elapsed time alone does not fit is it cut. The full
// line (every field at its longest) is what a log or a pipe gets every 10 s.
// TerminalColumns reads the width of a terminal with TIOCGWINSZ and re-reads it after a
// SIGWINCH; its handler only sets an async-signal-safe flag. Nothing here blocks.
#ifndef SOFTARM_SERVICES_TRAIN_PROGRESS_LINE_H_
#define SOFTARM_SERVICES_TRAIN_PROGRESS_LINE_H_

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace softarm::train {

// The best policy's evaluation, as the progress line shows it.
struct BestEvalFields {
  std::uint64_t version = 0;
  double position_success = 0;
  double steady_state_mean_mm = 0;
  double tracking_mean_mm = 0;
  double tracking_max_mm = 0;
};

// What the line shows, most important first.
struct ProgressFields {
  double elapsed_s = 0;
  // Budgets of the run; <= 0: not set. The line shows the larger share used and the time
  // left until the first budget ends the run.
  double budget_seconds = 0;
  double budget_env_steps = 0;
  std::optional<BestEvalFields> best;
  double env_steps = 0;
  double env_steps_per_s = 0;
  int workers_live = 0;
  int workers = 0;
  double updates = 0;
  double updates_per_s = 0;
  // Mean training success rate over the reporting workers; none while no worker reports.
  std::optional<double> train_success;
  // Age of the episodes behind train_success, s; shown when it is old (a worker whose
  // episodes are long, or that stands still).
  double train_success_age_s = 0;
  // Mean share of time the workers spent waiting for the learner (its rate limiter);
  // above one half the line says so rather than showing a low rate unexplained.
  double waiting_fraction = 0;
  // Time left as the line shows it (EtaSmoother's); nullopt: SecondsLeft(*this).
  std::optional<double> seconds_left;
};

// Smooths the time-left figure so that it counts down steadily: between two updates it
// falls by the time that passed, pulled towards the new estimate (a fifth of the gap per
// 10 s) but never up; only when the estimate stays more than a quarter (and 5 s) away
// for kSteadyChangeS (the rate really changed) does it jump to it. State only, no clock:
// `elapsed_s` is the caller's.
class EtaSmoother {
 public:
  static constexpr double kSteadyChangeS = 10;
  std::optional<double> Update(std::optional<double> estimate, double elapsed_s);

 private:
  std::optional<double> shown_;
  double shown_at_ = 0;
  std::optional<double> off_since_;
};

// One field of a line fitted to a width (the progress line, `softarm watch`'s rows): its
// variants, longest first, and the text that joins it to the field before.
struct LineField {
  int importance = 0;  // 0 = most important, never dropped
  std::vector<std::string> variants;
  std::string separator = " | ";
  size_t current = 0;
  bool dropped = false;
};

// The fields joined at their current variants (skipping dropped ones).
std::string JoinFields(const std::vector<LineField>& fields);

// The fields fitted to `columns` characters (at least 1): shortened, then dropped, least
// important first; only when the importance-0 fields alone do not fit is the line cut.
std::string FitFields(std::vector<LineField> fields, int columns);

// The share of the budget used, 0..1 (the larger of the time and the env-step share),
// or nullopt when no budget is set.
std::optional<double> BudgetShare(const ProgressFields& f);

// Seconds until the first budget ends the run: the time budget's remainder, and the
// env-step budget's remainder at the current rate (the mean rate so far when there is
// none yet). nullopt when no budget is set or the step rate is still unknown.
std::optional<double> SecondsLeft(const ProgressFields& f);

// "45s", "2m05s", "1h02m".
std::string FormatDuration(double seconds);

// 950, 12.3k, 1.23M.
std::string FormatCount(double v);

// Every field at its longest, for logs and pipes.
std::string FullProgressLine(const ProgressFields& f);

// The line fitted to `columns` characters (at least 1; fewer is treated as 1).
std::string FitProgressLine(const ProgressFields& f, int columns);

// Word-wraps a one-off message (not the progress line) at spaces to `columns`, with a
// two-space indent on continuation lines, so that it does not wrap mid-word on a
// terminal. A word longer than a line stays whole. No trailing newline is added.
std::string WrapForTerminal(const std::string& text, int columns);

// The width of the terminal on `fd`. The first instance installs a SIGWINCH handler
// (keeping SA_RESTART so that no other call is interrupted for it) that only raises a
// flag; Columns() re-reads the size when the flag is up. Falls back to $COLUMNS, then 80,
// when the terminal does not report a size.
class TerminalColumns {
 public:
  explicit TerminalColumns(int fd);
  // Cheap: an ioctl only after a SIGWINCH (or on the first call).
  int Columns();

 private:
  int Read() const;

  int fd_;
  int columns_ = 0;
};

}  // namespace softarm::train

#endif  // SOFTARM_SERVICES_TRAIN_PROGRESS_LINE_H_
