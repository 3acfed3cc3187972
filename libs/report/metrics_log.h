// The metrics log (RUN_DIR/metrics.jsonl): one JSON object per line, appended by `softarm
// train` for every metrics snapshot and evaluation report it receives, read back by
// `softarm report`. This is the only code that writes or parses the format.
//
// Format. {"type":"metrics","source":S,"role":S,"time_ns":I,"seq":U,"counters":{NAME:U,...},
// "gauges":{NAME:D,...}} and {"type":"eval_report","policy_version":U,"baseline":B,
// "time_ns":I,"updates":U,"env_steps":U,"score":D,"position_success_rate":D,
// "steady_state_mean_mm":D,"steady_state_p95_mm":D,"steady_state_max_mm":D,
// "tracking_mean_mm":D,"tracking_max_mm":D,"mean_steps_to_reach":D,"meets_paper_bars":B,
// "is_best":B}, keys in that order, no spaces. Doubles print as %.10g (10 significant
// digits) and non-finite ones as null; I and U are exact integers.
//
// Contract: ToJson is pure (nlohmann-json escapes the strings; the numbers keep the
// format above); the reader parses with nlohmann-json. MetricsLogWriter appends and
// flushes one line per call, so a reader (or a crash) sees whole lines only; it blocks
// on the write. The reader never throws: a line that is not JSON, lacks "type" or
// "time_ns" (or "baseline", for a report), has a field of the wrong type or names an
// unknown type is skipped and counted. Fields left out read as NaN (doubles), 0 or false.
#ifndef SOFTARM_LIBS_REPORT_METRICS_LOG_H_
#define SOFTARM_LIBS_REPORT_METRICS_LOG_H_

#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "libs/util/result.h"
#include "proto/evaluation.pb.h"
#include "proto/metrics.pb.h"

namespace softarm::report {

// One line of the log. Only the fields listed above travel: a Metrics' counter and gauge
// units, a report's tasks, evaluator id and seed are not logged.
using MetricsLogEntry = std::variant<proto::Metrics, proto::EvaluationReport>;

// One line, without the newline (also what `softarm watch --json` prints).
std::string ToJson(const proto::Metrics& m);
std::string ToJson(const proto::EvaluationReport& r);

// Parses one line; a BadInput saying why when it is skipped (see above).
util::Result<MetricsLogEntry> ParseMetricsLogLine(std::string_view line);

// Appends to a log, creating it when missing. A writer that could not open its file
// drops every line (the run goes on without a log) and says so through is_open().
class MetricsLogWriter {
 public:
  explicit MetricsLogWriter(const std::filesystem::path& path);
  ~MetricsLogWriter();
  MetricsLogWriter(const MetricsLogWriter&) = delete;
  MetricsLogWriter& operator=(const MetricsLogWriter&) = delete;

  bool is_open() const { return file_ != nullptr; }
  void Append(const proto::Metrics& m) { AppendLine(ToJson(m)); }
  void Append(const proto::EvaluationReport& r) { AppendLine(ToJson(r)); }
  // A line already rendered by ToJson (lets callers render outside their own lock).
  void AppendLine(std::string_view line);

 private:
  std::FILE* file_ = nullptr;
};

struct MetricsLog {
  std::vector<MetricsLogEntry> entries;  // file order
  int malformed_lines = 0;               // skipped; blank lines are not counted
  std::string first_error;               // "line N: why", empty when none was skipped
};

// Reads a whole log. A missing or unreadable file reads as an empty log (a run that
// logged nothing); the caller decides whether that matters.
MetricsLog ReadMetricsLog(const std::filesystem::path& path);

}  // namespace softarm::report

#endif  // SOFTARM_LIBS_REPORT_METRICS_LOG_H_
