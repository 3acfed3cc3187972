#include "services/train/watch_table.h"

#include <algorithm>
#include <cstdio>
#include <vector>

#include "services/common/metric_names.h"
#include "services/train/progress_line.h"

namespace softarm::train {
namespace {

namespace m = services::metric;

std::string Printf(const char* format, auto... args) {
  char buf[256];
  std::snprintf(buf, sizeof(buf), format, args...);
  return buf;
}

// Width of the fixed columns: source, role, age.
constexpr int kSourceWidth = 12;
constexpr int kRoleWidth = 9;

std::vector<LineField> WorkerFields(const ProcessView& p,
                                    std::chrono::steady_clock::time_point now) {
  std::vector<LineField> f;
  const double rate = p.SmoothedRate(m::kEnvSteps, m::kEnvStepsPerS);
  const std::string steps = FormatCount(p.Counter(m::kEnvSteps));
  const bool waiting = p.Gauge(m::kWaitingFraction) > 0.5;
  f.push_back({1,
               {"env " + steps + " (" + FormatCount(rate) + "/s" + (waiting ? ", waiting)" : ")"),
                steps + (waiting ? " waiting" : " (" + FormatCount(rate) + "/s)"), steps},
               " "});
  f.push_back({2,
               {Printf("policy v%.0f", p.Gauge(m::kPolicyVersion)),
                Printf("v%.0f", p.Gauge(m::kPolicyVersion))},
               " "});
  const double success = p.Gauge(m::kSuccessRate, -1);
  if (success >= 0) {
    const double age =
        p.Gauge(m::kEpisodeStatsAgeS) + std::chrono::duration<double>(now - p.received).count();
    const std::string ago = age >= 15 ? " (" + FormatDuration(age) + " ago)" : "";
    f.push_back({3, {Printf("success %.2f", success) + ago, Printf("succ %.2f", success)}, " "});
    f.push_back({4,
                 {Printf("final %.1f mm", p.Gauge(m::kMeanFinalDistanceMm)),
                  Printf("%.1fmm", p.Gauge(m::kMeanFinalDistanceMm))},
                 " "});
  } else {
    f.push_back({3, {"no episode ended yet", "no episodes"}, " "});
  }
  f.push_back({5, {Printf("waiting %.0f%%", 100 * p.Gauge(m::kWaitingFraction))}, " "});
  f.push_back({6, {Printf("retries %.0f", p.Counter(m::kPublishRetries))}, " "});
  return f;
}

std::vector<LineField> LearnerFields(const ProcessView& p) {
  std::vector<LineField> f;
  const std::string updates = FormatCount(p.Counter(m::kUpdates));
  const double updates_per_s = p.SmoothedRate(m::kUpdates, m::kUpdatesPerS);
  f.push_back({1,
               {"updates " + updates + " (" + FormatCount(updates_per_s) + "/s)", "upd " + updates},
               " "});
  const std::string inserts = FormatCount(p.SmoothedRate(m::kInserted, m::kInsertsPerS));
  f.push_back({2, {"inserts " + inserts + "/s", "ins " + inserts + "/s"}, " "});
  f.push_back({3, {"replay " + FormatCount(p.Gauge(m::kReplaySize))}, " "});
  f.push_back({4,
               {Printf("workers %.0f", p.Gauge(m::kLiveWorkers)),
                Printf("w%.0f", p.Gauge(m::kLiveWorkers))},
               " "});
  f.push_back({5,
               {Printf("spi %.1f/%.0f", p.Gauge(m::kSamplesPerInsert),
                       p.Gauge(m::kSamplesPerInsertTarget))},
               " "});
  f.push_back({6, {Printf("lag %.1f", p.Gauge(m::kPolicyLag))}, " "});
  f.push_back({7, {Printf("q %.2f", p.Gauge(m::kMeanQ))}, " "});
  f.push_back({8,
               {Printf("critic_loss %.3f", p.Gauge(m::kCriticLoss)),
                Printf("loss %.3f", p.Gauge(m::kCriticLoss))},
               " "});
  return f;
}

std::vector<LineField> EvaluatorFields(const ProcessView& p) {
  std::vector<LineField> f;
  f.push_back({1,
               {Printf("best v%.0f score %.2f", p.Gauge(m::kBestVersion), p.Gauge(m::kBestScore)),
                Printf("best v%.0f", p.Gauge(m::kBestVersion))},
               " "});
  f.push_back({2,
               {Printf("evaluated %.0f", p.Counter(m::kEvaluated)),
                Printf("eval %.0f", p.Counter(m::kEvaluated))},
               " "});
  f.push_back({3, {Printf("last eval %.2f s", p.Gauge(m::kLastEvalS))}, " "});
  return f;
}

std::vector<LineField> RigFields(const ProcessView& p) {
  static constexpr const char* kStatus[] = {"?", "ACTIVE", "HOLDING", "ESTOPPED", "FAULT"};
  const int status = static_cast<int>(p.Gauge(m::kRigStatus));
  const char* name = status >= 1 && status <= 4 ? kStatus[status] : kStatus[0];
  std::vector<LineField> f;
  f.push_back({1, {name}, " "});
  f.push_back({2, {"steps " + FormatCount(p.Counter(m::kRigSteps))}, " "});
  f.push_back({3,
               {Printf("jitter p99 %.2f ms", p.Gauge(m::kRigJitterP99Ms)),
                Printf("p99 %.1fms", p.Gauge(m::kRigJitterP99Ms))},
               " "});
  f.push_back({4, {Printf("faults %.0f", p.Counter(m::kRigDriverFaults))}, " "});
  f.push_back({5, {Printf("watchdog %.0f", p.Counter(m::kRigWatchdogTrips))}, " "});
  f.push_back({6, {Printf("estops %.0f", p.Counter(m::kRigEstops))}, " "});
  f.push_back({7, {Printf("clamped %.0f", p.Counter(m::kRigClamped))}, " "});
  f.push_back({8, {Printf("stale %.0f", p.Counter(m::kRigStaleMeasurements))}, " "});
  f.push_back({9, {Printf("refused %.0f", p.Counter(m::kRigRefusedCommands))}, " "});
  return f;
}

std::vector<LineField> OtherFields(const ProcessView& p) {
  return {{1,
           {Printf("%d counters, %d gauges", p.metrics.counters_size(), p.metrics.gauges_size())},
           " "}};
}

std::string ReportLine(const char* label, const proto::EvaluationReport& r, int columns) {
  std::vector<LineField> f;
  f.push_back(
      {0, {Printf("%-8s v%llu", label, static_cast<unsigned long long>(r.policy_version()))}, ""});
  f.push_back({1,
               {Printf("success %.2f", r.position_success_rate()),
                Printf("%.2f", r.position_success_rate())},
               " "});
  f.push_back({2,
               {Printf("steady %.2f/%.2f mm", r.steady_state_mean_mm(), r.steady_state_max_mm()),
                Printf("ss %.2f/%.2f", r.steady_state_mean_mm(), r.steady_state_max_mm())},
               " "});
  f.push_back({3,
               {Printf("track %.2f/%.2f mm", r.tracking_mean_mm(), r.tracking_max_mm()),
                Printf("tr %.2f/%.2f", r.tracking_mean_mm(), r.tracking_max_mm())},
               " "});
  f.push_back({4, {Printf("score %.2f", r.score())}, " "});
  f.push_back({5, {std::string("bars ") + (r.meets_paper_bars() ? "yes" : "no")}, " "});
  return FitFields(std::move(f), columns) + "\n";
}

}  // namespace

std::string FormatWatchTable(const RunView& view, int columns,
                             std::chrono::steady_clock::time_point now) {
  columns = std::max(columns, 40);
  std::string out = FitFields({{0,
                                {Printf("%-*s %-*s %6s  %s", kSourceWidth, "SOURCE", kRoleWidth,
                                        "ROLE", "AGE_S", "KEY FIGURES")}}},
                              columns) +
                    "\n";
  for (const auto& [source, p] : view.processes) {
    const double age = std::chrono::duration<double>(now - p.received).count();
    std::vector<LineField> fields;
    fields.push_back({0,
                      {Printf("%-*.*s %-*.*s %6.1f ", kSourceWidth, kSourceWidth, source.c_str(),
                              kRoleWidth, kRoleWidth, p.metrics.role().c_str(), age)},
                      ""});
    std::vector<LineField> figures;
    const std::string& role = p.metrics.role();
    if (role == m::kRoleLearner) {
      figures = LearnerFields(p);
    } else if (role == m::kRoleWorker) {
      figures = WorkerFields(p, now);
    } else if (role == m::kRoleEvaluator) {
      figures = EvaluatorFields(p);
    } else if (role == m::kRoleRig) {
      figures = RigFields(p);
    } else {
      figures = OtherFields(p);
    }
    fields.insert(fields.end(), figures.begin(), figures.end());
    out += FitFields(std::move(fields), columns) + "\n";
  }
  out += "\n";
  if (!view.reports.empty()) out += ReportLine("latest", view.reports.back(), columns);
  if (view.best) out += ReportLine("best", *view.best, columns);
  if (view.baseline) out += ReportLine("baseline", *view.baseline, columns);
  if (view.reports.empty() && !view.best) out += "no evaluation reports yet\n";
  return out;
}

}  // namespace softarm::train
