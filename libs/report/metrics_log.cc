#include "libs/report/metrics_log.h"

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>

namespace softarm::report {
namespace {

// Keys keep the order they are written in: the log reads as it always has, and the
// e2e scripts match fixed key sequences in `softarm watch --json`.
using Json = nlohmann::ordered_json;

// The log has always carried doubles as std::ostream at precision 10 (%.10g) printed
// them. nlohmann prints the shortest text that reads back as the same double, so
// rounding to 10 digits first gives the same digits; integral values go in as integers
// so that 3 stays "3" rather than "3.0".
Json Number(double v) {
  if (!std::isfinite(v)) return nullptr;
  char text[32];
  std::snprintf(text, sizeof(text), "%.10g", v);
  const double rounded = std::strtod(text, nullptr);
  // (Below 1e10 the text is exactly the old one; from 1e10 to 1e15 %.10g wrote an
  // exponent, this writes the same number in full.)
  if (rounded == std::trunc(rounded) && std::abs(rounded) < 1e15) {
    return static_cast<std::int64_t>(rounded);
  }
  return rounded;
}

std::string Dump(const Json& j) {
  // Names come from the processes of the run; a stray invalid UTF-8 byte must not lose
  // the line.
  return j.dump(-1, ' ', false, Json::error_handler_t::replace);
}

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
  Json counters = Json::object();
  for (const proto::Counter& c : m.counters()) counters[c.name()] = c.value();
  Json gauges = Json::object();
  for (const proto::Gauge& g : m.gauges()) gauges[g.name()] = Number(g.value());
  Json j;
  j["type"] = "metrics";
  j["source"] = m.source();
  j["role"] = m.role();
  j["time_ns"] = m.time_ns();
  j["seq"] = m.seq();
  j["counters"] = std::move(counters);
  j["gauges"] = std::move(gauges);
  return Dump(j);
}

std::string ToJson(const proto::EvaluationReport& r) {
  Json j;
  j["type"] = "eval_report";
  j["policy_version"] = r.policy_version();
  j["baseline"] = r.baseline();
  j["time_ns"] = r.time_ns();
  j["updates"] = r.updates();
  j["env_steps"] = r.env_steps();
  j["score"] = Number(r.score());
  j["position_success_rate"] = Number(r.position_success_rate());
  j["steady_state_mean_mm"] = Number(r.steady_state_mean_mm());
  j["steady_state_p95_mm"] = Number(r.steady_state_p95_mm());
  j["steady_state_max_mm"] = Number(r.steady_state_max_mm());
  j["tracking_mean_mm"] = Number(r.tracking_mean_mm());
  j["tracking_max_mm"] = Number(r.tracking_max_mm());
  j["mean_steps_to_reach"] = Number(r.mean_steps_to_reach());
  j["meets_paper_bars"] = r.meets_paper_bars();
  j["is_best"] = r.is_best();
  return Dump(j);
}

std::optional<MetricsLogEntry> ParseMetricsLogLine(std::string_view line, std::string* error) {
  const Json j = Json::parse(line, nullptr, /*allow_exceptions=*/false);
  auto fail = [&](const std::string& why) -> std::optional<MetricsLogEntry> {
    if (error != nullptr) *error = why;
    return std::nullopt;
  };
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
  return entry;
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
    std::string error;
    std::optional<MetricsLogEntry> entry = ParseMetricsLogLine(line, &error);
    if (!entry) {
      if (log.malformed_lines++ == 0) log.first_error = "line " + std::to_string(number) + ": " + error;
      continue;
    }
    log.entries.push_back(std::move(*entry));
  }
  return log;
}

}  // namespace softarm::report
