#include "services/train/progress_line.h"

#include <signal.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

namespace softarm::train {
namespace {

// Raised by SIGWINCH; a lock-free atomic is async-signal-safe.
std::atomic<bool> g_resized{true};
static_assert(std::atomic<bool>::is_always_lock_free);

void OnWinch(int) { g_resized.store(true); }

std::string Printf(const char* format, auto... args) {
  char buf[256];
  std::snprintf(buf, sizeof(buf), format, args...);
  return buf;
}

using Field = LineField;

std::vector<Field> Fields(const ProgressFields& f) {
  std::vector<Field> fields;
  // Display order; importance decides what goes first when the line is too long.
  fields.push_back({0, {Printf("[%5.0fs]", f.elapsed_s)}});
  if (const std::optional<double> share = BudgetShare(f)) {
    const std::string pct = Printf("%.0f%%", std::floor(*share * 100));
    const bool by_time = f.budget_seconds > 0 &&
                         (f.budget_env_steps <= 0 ||
                          f.elapsed_s / f.budget_seconds >= f.env_steps / f.budget_env_steps);
    const std::string of =
        by_time ? FormatDuration(f.budget_seconds) : FormatCount(f.budget_env_steps) + " steps";
    const std::optional<double> left = f.seconds_left ? f.seconds_left : SecondsLeft(f);
    Field budget{1, {}, " "};
    if (left) {
      const std::string eta = "~" + FormatDuration(*left);
      budget.variants = {pct + " of " + of + ", " + eta + " left", pct + ", " + eta + " left",
                         pct + " " + eta, pct};
    } else {
      budget.variants = {pct + " of " + of, pct};
    }
    fields.push_back(std::move(budget));
  }
  if (f.waiting_fraction > 0.5) {
    // Held back by the learner's rate limiter: say so rather than show a rate unexplained.
    fields.push_back({3,
                      {"env " + FormatCount(f.env_steps) + " steps (" +
                           FormatCount(f.env_steps_per_s) + "/s, waiting for the learner)",
                       "env " + FormatCount(f.env_steps) + " (" + FormatCount(f.env_steps_per_s) +
                           "/s, waiting)",
                       "env " + FormatCount(f.env_steps)}});
  } else {
    fields.push_back(
        {3,
         {"env " + FormatCount(f.env_steps) + " steps (" + FormatCount(f.env_steps_per_s) + "/s)",
          "env " + FormatCount(f.env_steps) + " (" + FormatCount(f.env_steps_per_s) + "/s)",
          "env " + FormatCount(f.env_steps)}});
  }
  fields.push_back({5,
                    {"updates " + FormatCount(f.updates) + Printf(" (%.0f/s)", f.updates_per_s),
                     "updates " + FormatCount(f.updates), "upd " + FormatCount(f.updates)}});
  if (f.train_success) {
    // An old figure says how old it is (long episodes, or workers standing still).
    const std::string age = f.train_success_age_s >= 15
                                ? " (" + FormatDuration(f.train_success_age_s) + " ago)"
                                : std::string();
    fields.push_back({6,
                      {Printf("train success %.2f", *f.train_success) + age,
                       Printf("train %.2f", *f.train_success)}});
  } else {
    fields.push_back({6, {"train success -", "train -"}});
  }
  if (f.best) {
    const BestEvalFields& b = *f.best;
    const auto v = static_cast<unsigned long long>(b.version);
    fields.push_back(
        {2,
         {Printf("best eval v%llu: success %.2f, steady %.2f mm, track %.2f/%.2f mm", v,
                 b.position_success, b.steady_state_mean_mm, b.tracking_mean_mm, b.tracking_max_mm),
          Printf("best v%llu: success %.2f, steady %.2f mm", v, b.position_success,
                 b.steady_state_mean_mm),
          Printf("best v%llu: %.2f, %.1f mm", v, b.position_success, b.steady_state_mean_mm)}});
  } else {
    fields.push_back({2, {"best eval: none yet", "no eval yet"}});
  }
  fields.push_back({4,
                    {Printf("workers %d/%d", f.workers_live, f.workers),
                     Printf("w %d/%d", f.workers_live, f.workers)}});
  return fields;
}

}  // namespace

std::optional<double> BudgetShare(const ProgressFields& f) {
  std::optional<double> share;
  auto add = [&](double s) {
    if (!std::isfinite(s)) return;
    s = std::clamp(s, 0.0, 1.0);
    share = share ? std::max(*share, s) : s;
  };
  if (f.budget_seconds > 0) add(f.elapsed_s / f.budget_seconds);
  if (f.budget_env_steps > 0) add(f.env_steps / f.budget_env_steps);
  return share;
}

std::optional<double> SecondsLeft(const ProgressFields& f) {
  std::optional<double> left;
  auto add = [&](double s) {
    if (!std::isfinite(s)) return;
    s = std::max(s, 0.0);
    left = left ? std::min(*left, s) : s;
  };
  if (f.budget_seconds > 0) add(f.budget_seconds - f.elapsed_s);
  if (f.budget_env_steps > 0) {
    double rate = f.env_steps_per_s;
    if (!(rate > 0) && f.elapsed_s > 0) rate = f.env_steps / f.elapsed_s;
    if (f.env_steps >= f.budget_env_steps) {
      add(0);
    } else if (rate > 0) {
      add((f.budget_env_steps - f.env_steps) / rate);
    }
  }
  return left;
}

std::optional<double> EtaSmoother::Update(std::optional<double> estimate, double elapsed_s) {
  if (!estimate || !std::isfinite(*estimate)) return shown_;
  const double dt = std::max(0.0, elapsed_s - shown_at_);
  if (!shown_) {
    shown_ = std::max(*estimate, 0.0);
    shown_at_ = elapsed_s;
    return shown_;
  }
  const double predicted = std::max(0.0, *shown_ - dt);
  const bool off = std::abs(*estimate - predicted) > std::max(5.0, 0.25 * predicted);
  if (!off) {
    off_since_.reset();
  } else if (!off_since_) {
    off_since_ = elapsed_s;
  }
  if (off_since_ && elapsed_s - *off_since_ >= kSteadyChangeS) {
    // The estimate stayed far off: the rate really changed.
    shown_ = std::max(*estimate, 0.0);
    off_since_.reset();
  } else {
    // Counting down, pulled a fifth of the way to the estimate per 10 s: a higher
    // estimate slows the countdown, but the figure never goes up.
    const double pull = std::min(1.0, 0.02 * dt);
    shown_ = std::min(*shown_, std::max(0.0, predicted + pull * (*estimate - predicted)));
  }
  shown_at_ = elapsed_s;
  return shown_;
}

std::string FormatDuration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) seconds = 0;
  const auto s = static_cast<long long>(std::llround(std::min(seconds, 1e9)));
  if (s < 60) return Printf("%llds", s);
  if (s < 3600) return Printf("%lldm%02llds", s / 60, s % 60);
  return Printf("%lldh%02lldm", s / 3600, s / 60 % 60);
}

std::string FormatCount(double v) {
  if (!std::isfinite(v)) v = 0;
  if (v >= 1e6) return Printf("%.2fM", v / 1e6);
  if (v >= 1e3) return Printf("%.1fk", v / 1e3);
  return Printf("%.0f", v);
}

std::string FullProgressLine(const ProgressFields& f) { return JoinFields(Fields(f)); }

std::string JoinFields(const std::vector<LineField>& fields) {
  std::string line;
  bool first = true;
  for (const LineField& f : fields) {
    if (f.dropped) continue;
    if (!first) line += f.separator;
    line += f.variants[f.current];
    first = false;
  }
  return line;
}

std::string FitFields(std::vector<LineField> fields, int columns) {
  const size_t width = static_cast<size_t>(std::max(columns, 1));
  std::vector<LineField*> order;
  for (LineField& field : fields) order.push_back(&field);
  std::stable_sort(order.begin(), order.end(), [](const LineField* a, const LineField* b) {
    return a->importance > b->importance;
  });
  std::string line = JoinFields(fields);
  // First every field, least important first, takes its short form (the second variant)
  // until the line fits; then, again least important first, each is shortened to its
  // shortest form and dropped when that is still too long. Importance 0 stays.
  for (LineField* field : order) {
    if (line.size() <= width) break;
    if (field->variants.size() > 1) {
      field->current = 1;
      line = JoinFields(fields);
    }
  }
  for (LineField* field : order) {
    if (line.size() <= width) break;
    while (line.size() > width && field->current + 1 < field->variants.size()) {
      ++field->current;
      line = JoinFields(fields);
    }
    if (line.size() > width && field->importance > 0) {
      field->dropped = true;
      line = JoinFields(fields);
    }
  }
  if (line.size() > width) line.resize(width);
  return line;
}

std::string FitProgressLine(const ProgressFields& f, int columns) {
  return FitFields(Fields(f), columns);
}

std::string WrapForTerminal(const std::string& text, int columns) {
  const size_t width = static_cast<size_t>(std::max(columns, 8));
  std::string out, line;
  size_t indent = 0;  // continuation lines are indented by two
  size_t start = 0;
  while (start <= text.size()) {
    size_t end = text.find(' ', start);
    if (end == std::string::npos) end = text.size();
    const std::string word = text.substr(start, end - start);
    if (!line.empty() && indent + line.size() + 1 + word.size() > width) {
      out += std::string(indent, ' ') + line + "\n";
      indent = 2;
      line = word;
    } else {
      line += (line.empty() ? "" : " ") + word;
    }
    start = end + 1;
  }
  return out + std::string(indent, ' ') + line;
}

TerminalColumns::TerminalColumns(int fd) : fd_(fd) {
  static const bool installed = [] {
    struct sigaction sa {};
    sa.sa_handler = OnWinch;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESTART;
    return sigaction(SIGWINCH, &sa, nullptr) == 0;
  }();
  (void)installed;
}

int TerminalColumns::Columns() {
  if (g_resized.exchange(false) || columns_ <= 0) columns_ = Read();
  return columns_;
}

int TerminalColumns::Read() const {
  winsize ws{};
  if (::ioctl(fd_, TIOCGWINSZ, &ws) == 0 && ws.ws_col > 0) return ws.ws_col;
  if (const char* env = std::getenv("COLUMNS")) {
    const int c = std::atoi(env);
    if (c > 0) return c;
  }
  return 80;
}

}  // namespace softarm::train
