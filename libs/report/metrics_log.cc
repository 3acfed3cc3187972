#include "libs/report/metrics_log.h"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <utility>

namespace softarm::report {
namespace {

// Parsed objects keep their keys in file order (a Metrics' counters and gauges).
using Json = nlohmann::ordered_json;

// The writer builds its line itself: nlohmann prints doubles with Grisu2, whose text is
// not always the shortest (20.40148823 comes out as 20.401488229999998), and the log
// has always carried std::ostream's %.10g, which readers of older runs and the e2e
// scripts see. Strings and keys go through nlohmann, so escaping is the library's.
class LineWriter {
 public:
  LineWriter() { text_ += '{'; }

  LineWriter& String(std::string_view key, const std::string& value) {
    return Raw(key, Json(value).dump(-1, ' ', false, Json::error_handler_t::replace));
  }
  LineWriter& Integer(std::string_view key, std::int64_t value) {
    return Raw(key, std::to_string(value));
  }
  LineWriter& Unsigned(std::string_view key, std::uint64_t value) {
    return Raw(key, std::to_string(value));
  }
  LineWriter& Bool(std::string_view key, bool value) { return Raw(key, value ? "true" : "false"); }
  LineWriter& Double(std::string_view key, double value) { return Raw(key, Number(value)); }
  // A nested object from a finished writer.
  LineWriter& Object(std::string_view key, LineWriter&& inner) { return Raw(key, inner.Finish()); }

  // Closes the object; the writer is spent.
  std::string Finish() {
    text_ += '}';
    return std::move(text_);
  }

  static std::string Number(double v) {
    if (!std::isfinite(v)) return "null";
    char text[32];
    std::snprintf(text, sizeof(text), "%.10g", v);
    return text;
  }

 private:
  LineWriter& Raw(std::string_view key, const std::string& value) {
    if (text_.size() > 1) text_ += ',';
    // Not `"," + x`-style temporaries: GCC 12 reports a false -Wrestrict on those.
    text_ += Json(std::string(key)).dump(-1, ' ', false, Json::error_handler_t::replace);
    text_ += ':';
    text_ += value;
    return *this;
  }

  std::string text_;
};

// Typed field access that records the first problem instead of throwing.
class Fields {
 public:
  explicit Fields(const Json& object) : object_(object) {}

  const std::string& error() const { return error_; }

  const Json* Find(const char* key) const {
    const auto it = object_.find(key);
    return it == object_.end() ? nullptr : &*it;
  }

  // Absent: NaN; null (how the writer logs a non-finite value): NaN.
  double Double(const char* key) {
    const Json* v = Find(key);
    if (v == nullptr || v->is_null()) return std::numeric_limits<double>::quiet_NaN();
    if (!v->is_number()) return Fail(key, "not a number"), 0.0;
    return v->get<double>();
  }

  std::uint64_t Unsigned(const char* key) {
    const Json* v = Find(key);
    if (v == nullptr) return 0;
    if (v->is_number_unsigned()) return v->get<std::uint64_t>();
    return Fail(key, "not a non-negative integer"), 0;
  }

  std::optional<std::int64_t> Signed(const char* key, bool required) {
    const Json* v = Find(key);
    if (v == nullptr) {
      if (required) Fail(key, "missing");
      return std::nullopt;
    }
    if (v->is_number_unsigned()) {
      const auto u = v->get<std::uint64_t>();
      if (u > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
        return Fail(key, "out of range"), std::nullopt;
      }
      return static_cast<std::int64_t>(u);
    }
    if (v->is_number_integer()) return v->get<std::int64_t>();
    return Fail(key, "not an integer"), std::nullopt;
  }

  std::optional<bool> Bool(const char* key, bool required) {
    const Json* v = Find(key);
    if (v == nullptr) {
      if (required) Fail(key, "missing");
      return std::nullopt;
    }
    if (v->is_boolean()) return v->get<bool>();
    return Fail(key, "not true or false"), std::nullopt;
  }

  std::string String(const char* key) {
    const Json* v = Find(key);
    if (v == nullptr) return "";
    if (v->is_string()) return v->get<std::string>();
    return Fail(key, "not a string"), "";
  }

  // NAME:value pairs of a nested object; absent reads as none.
  const Json* Object(const char* key) {
    const Json* v = Find(key);
    if (v == nullptr) return nullptr;
    if (v->is_object()) return v;
    return Fail(key, "not an object"), nullptr;
  }

  void Fail(const std::string& key, const std::string& why) {
    if (error_.empty()) error_ = "\"" + key + "\": " + why;
  }

 private:
  const Json& object_;
  std::string error_;
};

std::optional<MetricsLogEntry> ParseMetrics(Fields& f) {
  proto::Metrics m;
  m.set_source(f.String("source"));
  m.set_role(f.String("role"));
  if (const std::optional<std::int64_t> t = f.Signed("time_ns", true)) m.set_time_ns(*t);
  m.set_seq(f.Unsigned("seq"));
  if (const Json* counters = f.Object("counters")) {
    for (const auto& [name, value] : counters->items()) {
      if (!value.is_number_unsigned()) {
        f.Fail("counters." + name, "not a non-negative integer");
        break;
      }
      proto::Counter* c = m.add_counters();
      c->set_name(name);
      c->set_value(value.get<std::uint64_t>());
    }
  }
  if (const Json* gauges = f.Object("gauges")) {
    for (const auto& [name, value] : gauges->items()) {
      if (!value.is_number() && !value.is_null()) {
        f.Fail("gauges." + name, "not a number");
        break;
      }
      proto::Gauge* g = m.add_gauges();
      g->set_name(name);
      g->set_value(value.is_null() ? std::numeric_limits<double>::quiet_NaN()
                                   : value.get<double>());
    }
  }
  if (!f.error().empty()) return std::nullopt;
  return m;
}

std::optional<MetricsLogEntry> ParseReport(Fields& f) {
  proto::EvaluationReport r;
  r.set_policy_version(f.Unsigned("policy_version"));
  // Required: a report that does not say whose it is cannot be placed in a curve.
  if (const std::optional<bool> b = f.Bool("baseline", true)) r.set_baseline(*b);
  if (const std::optional<std::int64_t> t = f.Signed("time_ns", true)) r.set_time_ns(*t);
  r.set_updates(f.Unsigned("updates"));
  r.set_env_steps(f.Unsigned("env_steps"));
  r.set_score(f.Double("score"));
  r.set_position_success_rate(f.Double("position_success_rate"));
  r.set_steady_state_mean_mm(f.Double("steady_state_mean_mm"));
  r.set_steady_state_p95_mm(f.Double("steady_state_p95_mm"));
  r.set_steady_state_max_mm(f.Double("steady_state_max_mm"));
  r.set_tracking_mean_mm(f.Double("tracking_mean_mm"));
  r.set_tracking_max_mm(f.Double("tracking_max_mm"));
  r.set_mean_steps_to_reach(f.Double("mean_steps_to_reach"));
  r.set_meets_paper_bars(f.Bool("meets_paper_bars", false).value_or(false));
  r.set_is_best(f.Bool("is_best", false).value_or(false));
  if (!f.error().empty()) return std::nullopt;
  return r;
}

}  // namespace

std::string ToJson(const proto::Metrics& m) {
  LineWriter counters;
  for (const proto::Counter& c : m.counters()) counters.Unsigned(c.name(), c.value());
  LineWriter gauges;
  for (const proto::Gauge& g : m.gauges()) gauges.Double(g.name(), g.value());
  return LineWriter()
      .String("type", "metrics")
      .String("source", m.source())
      .String("role", m.role())
      .Integer("time_ns", m.time_ns())
      .Unsigned("seq", m.seq())
      .Object("counters", std::move(counters))
      .Object("gauges", std::move(gauges))
      .Finish();
}

std::string ToJson(const proto::EvaluationReport& r) {
  return LineWriter()
      .String("type", "eval_report")
      .Unsigned("policy_version", r.policy_version())
      .Bool("baseline", r.baseline())
      .Integer("time_ns", r.time_ns())
      .Unsigned("updates", r.updates())
      .Unsigned("env_steps", r.env_steps())
      .Double("score", r.score())
      .Double("position_success_rate", r.position_success_rate())
      .Double("steady_state_mean_mm", r.steady_state_mean_mm())
      .Double("steady_state_p95_mm", r.steady_state_p95_mm())
      .Double("steady_state_max_mm", r.steady_state_max_mm())
      .Double("tracking_mean_mm", r.tracking_mean_mm())
      .Double("tracking_max_mm", r.tracking_max_mm())
      .Double("mean_steps_to_reach", r.mean_steps_to_reach())
      .Bool("meets_paper_bars", r.meets_paper_bars())
      .Bool("is_best", r.is_best())
      .Finish();
}

util::Result<MetricsLogEntry> ParseMetricsLogLine(std::string_view line) {
  const Json j = Json::parse(line, nullptr, /*allow_exceptions=*/false);
  auto fail = [](const std::string& why) { return util::BadInput(why); };
  if (j.is_discarded()) return fail("not JSON");
  if (!j.is_object()) return fail("not a JSON object");
  Fields fields(j);
  const Json* type = fields.Find("type");
  if (type == nullptr || !type->is_string()) return fail("no \"type\"");
  std::optional<MetricsLogEntry> entry;
  if (*type == "metrics") {
    entry = ParseMetrics(fields);
  } else if (*type == "eval_report") {
    entry = ParseReport(fields);
  } else {
    return fail("unknown type \"" + type->get<std::string>() + "\"");
  }
  if (!entry) return fail(fields.error());
  return std::move(*entry);
}

MetricsLogWriter::MetricsLogWriter(const std::filesystem::path& path)
    : file_(std::fopen(path.c_str(), "a")) {}

MetricsLogWriter::~MetricsLogWriter() {
  if (file_ != nullptr) std::fclose(file_);
}

void MetricsLogWriter::AppendLine(std::string_view line) {
  if (file_ == nullptr) return;
  // One fwrite of the whole line, then a flush: readers see whole lines.
  std::string text(line);
  text += '\n';
  std::fwrite(text.data(), 1, text.size(), file_);
  std::fflush(file_);
}

MetricsLog ReadMetricsLog(const std::filesystem::path& path) {
  MetricsLog log;
  std::ifstream in(path);
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    util::Result<MetricsLogEntry> entry = ParseMetricsLogLine(line);
    if (!entry.ok()) {
      if (log.malformed_lines++ == 0) {
        log.first_error = "line " + std::to_string(number) + ": " + entry.error().message();
      }
      continue;
    }
    log.entries.push_back(std::move(entry).value());
  }
  return log;
}

}  // namespace softarm::report
