// Runs the real `softarm train` (learner, workers, evaluator over loopback DDS) under a
// pseudo-terminal of a given size, as a user's terminal would show it, and checks that
// the progress line is redrawn in place: no line or "\r"-segment is wider than the
// terminal (so nothing wraps), and the redraws add no lines. A resize (TIOCSWINSZ on the
// master, which sends SIGWINCH) must take effect at the next redraw. Without a terminal
// the output stays plain lines.
#include <gtest/gtest.h>
#include <poll.h>
#include <pty.h>
#include <signal.h>
#include <sys/ioctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;

struct PtyRun {
  bool started = false;
  std::string skip_reason;
  std::string output;                     // everything the terminal received
  size_t resized_at = std::string::npos;  // offset in output when the resize was sent
  int status = -1;
};

// Runs `softarm train` for `budget_s` on a terminal `columns` wide; once `resize_after`
// progress redraws were seen, the terminal is made `resize_to` columns wide (0: never).
PtyRun RunTrainOnPty(int columns, int budget_s, int resize_after = 0, int resize_to = 0) {
  PtyRun run;
  const std::string root = "/tmp/tty_test_" + std::to_string(::getpid());
  const std::string id = "tty_" + std::to_string(::getpid()) + "_" + std::to_string(columns);
  winsize ws{};
  ws.ws_col = static_cast<unsigned short>(columns);
  ws.ws_row = 24;
  int master = -1;
  const pid_t pid = ::forkpty(&master, nullptr, nullptr, &ws);
  if (pid < 0) {
    run.skip_reason = std::string("cannot open a pseudo-terminal: ") + std::strerror(errno);
    return run;
  }
  if (pid == 0) {
    ::unsetenv("COLUMNS");  // the width must come from the terminal
    const std::string budget = std::to_string(budget_s);
    ::execl(SOFTARM_BIN, SOFTARM_BIN, "train", "--train.budget_seconds", budget.c_str(),
            "--train.stop_at_paper_bars", "false", "--no-plots", "--run.root", root.c_str(),
            "--run.id", id.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  run.started = true;
  const auto deadline = Clock::now() + std::chrono::seconds(budget_s + 40);
  char buf[4096];
  while (Clock::now() < deadline) {
    pollfd p{master, POLLIN, 0};
    if (::poll(&p, 1, 200) < 0 && errno != EINTR) break;
    if (p.revents & (POLLIN | POLLHUP | POLLERR)) {
      const ssize_t n = ::read(master, buf, sizeof(buf));
      if (n <= 0) break;  // EIO: the child and all its descendants closed the terminal
      run.output.append(buf, static_cast<size_t>(n));
    }
    if (resize_to > 0 && run.resized_at == std::string::npos &&
        std::count(run.output.begin(), run.output.end(), '\r') > resize_after + 2) {
      winsize smaller = ws;
      smaller.ws_col = static_cast<unsigned short>(resize_to);
      ::ioctl(master, TIOCSWINSZ, &smaller);
      run.resized_at = run.output.size();
    }
  }
  if (::waitpid(pid, &run.status, WNOHANG) == 0) {
    ::kill(pid, SIGTERM);
    ::waitpid(pid, &run.status, 0);
  }
  ::close(master);
  std::error_code ec;
  std::filesystem::remove_all(root, ec);
  return run;
}

// The text without CSI escape sequences ("\033[K" clears the rest of the line): what
// takes up columns.
std::string Visible(const std::string& s) {
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '\033' && i + 1 < s.size() && s[i + 1] == '[') {
      i += 2;
      while (i < s.size() && !(s[i] >= 0x40 && s[i] <= 0x7e)) ++i;
      continue;
    }
    out += s[i];
  }
  return out;
}

struct Segment {
  std::string text;
  size_t end;  // offset in the raw output just past it
};

// Every "\r"- or "\n"-delimited piece of the output.
std::vector<Segment> Segments(const std::string& raw, size_t from = 0,
                              size_t to = std::string::npos) {
  std::vector<Segment> out;
  std::string current;
  to = std::min(to, raw.size());
  for (size_t i = from; i < to; ++i) {
    if (raw[i] == '\r' || raw[i] == '\n') {
      out.push_back({Visible(current), i});
      current.clear();
    } else {
      current += raw[i];
    }
  }
  if (!current.empty()) out.push_back({Visible(current), to});
  return out;
}

size_t Widest(const std::vector<Segment>& segments) {
  size_t w = 0;
  for (const Segment& s : segments) w = std::max(w, s.text.size());
  return w;
}

// The progress phase: from the first redraw to the outcome line.
struct Phase {
  size_t begin = std::string::npos, end = std::string::npos;
};

Phase ProgressPhase(const std::string& raw) {
  Phase p;
  const size_t header = raw.find("softarm train: run ");
  if (header == std::string::npos) return p;
  p.begin = raw.find("\r[", header);
  p.end = raw.find("softarm train: time budget reached");
  return p;
}

void ExpectFitsAndRedrawsInPlace(const PtyRun& run, int columns, const char* what) {
  ASSERT_TRUE(WIFEXITED(run.status)) << what << ": " << run.output;
  // 0 with a best policy, 1 when none was published within the short budget; never 2.
  EXPECT_LE(WEXITSTATUS(run.status), 1) << what << ": " << run.output;
  const Phase phase = ProgressPhase(run.output);
  ASSERT_NE(phase.begin, std::string::npos) << what << ": no progress line:\n" << run.output;
  ASSERT_NE(phase.end, std::string::npos) << what << ": no outcome line:\n" << run.output;
  const std::vector<Segment> all = Segments(run.output);
  const std::vector<Segment> progress = Segments(run.output, phase.begin, phase.end);
  const auto newlines = std::count(run.output.begin() + static_cast<long>(phase.begin),
                                   run.output.begin() + static_cast<long>(phase.end), '\n');
  const auto redraws = std::count_if(progress.begin(), progress.end(),
                                     [](const Segment& s) { return s.text.rfind("[", 0) == 0; });
  const size_t lines = static_cast<size_t>(std::count(run.output.begin(), run.output.end(), '\n'));
  std::cout << what << ": widest segment " << Widest(all) << " (progress " << Widest(progress)
            << "), " << redraws << " redraws, " << newlines << " newlines during progress, "
            << lines << " lines in all\n";
  for (const Segment& s : all) {
    EXPECT_LE(s.text.size(), static_cast<size_t>(columns)) << what << ": \"" << s.text << "\"";
  }
  // Redrawn about every 250 ms for the whole budget, all on one line: the newline that
  // ends it (and a restart message, should one happen) are all the phase may add, where
  // one line per redraw would be some 30.
  EXPECT_GE(redraws, 10) << what << ":\n" << run.output;
  EXPECT_LE(newlines, 3) << what << ":\n" << run.output;
}

TEST(TrainPtyTest, ProgressFitsAn80ColumnTerminal) {
  const PtyRun run = RunTrainOnPty(80, 8);
  if (!run.started) GTEST_SKIP() << run.skip_reason;
  ExpectFitsAndRedrawsInPlace(run, 80, "80 columns");
}

TEST(TrainPtyTest, ProgressFitsA160ColumnTerminalAndFollowsAResize) {
  const PtyRun run = RunTrainOnPty(160, 8, /*resize_after=*/8, /*resize_to=*/60);
  if (!run.started) GTEST_SKIP() << run.skip_reason;
  ASSERT_NE(run.resized_at, std::string::npos) << run.output;
  ExpectFitsAndRedrawsInPlace(run, 160, "160 columns");
  // After the resize: the redraw in flight may still be at the old width, every later
  // one fits the new width.
  const Phase phase = ProgressPhase(run.output);
  std::vector<Segment> after = Segments(run.output, run.resized_at, phase.end);
  ASSERT_GE(after.size(), 3u) << run.output;
  after.erase(after.begin(), after.begin() + 2);
  std::cout << "after the resize to 60 columns: widest segment " << Widest(after) << " over "
            << after.size() << " segments\n";
  for (const Segment& s : after) EXPECT_LE(s.text.size(), 60u) << "\"" << s.text << "\"";
}

// Not a terminal (a pipe, as under a log collector): the full line every 10 s, plain
// text without "\r" or escape sequences, as before.
TEST(TrainPtyTest, WithoutATerminalPlainLinesAsBefore) {
  const std::string root = "/tmp/tty_test_pipe_" + std::to_string(::getpid());
  const std::string cmd = std::string(SOFTARM_BIN) +
                          " train --train.budget_seconds 3 --train.stop_at_paper_bars false "
                          "--no-plots --run.root " +
                          root + " --run.id tty_pipe 2>&1";
  FILE* pipe = ::popen(cmd.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string out;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof(buf), pipe)) > 0) out.append(buf, n);
  ::pclose(pipe);
  std::error_code ec;
  std::filesystem::remove_all(root, ec);
  EXPECT_EQ(out.find('\r'), std::string::npos) << out;
  EXPECT_EQ(out.find('\033'), std::string::npos) << out;
  // One line at the start (the next would be due after 10 s), with every field.
  const size_t line = out.find("\n[ ");
  ASSERT_NE(line, std::string::npos) << out;
  EXPECT_NE(out.find(" | workers ", line), std::string::npos) << out;
  EXPECT_EQ(out.find("\n[", line + 1), std::string::npos) << out;
}

}  // namespace
