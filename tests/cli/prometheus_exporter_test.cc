// `softarm watch --prometheus`: what a run's metrics look like in the Prometheus text
// format, and the HTTP endpoint serving them.
#include "services/cli/prometheus_exporter.h"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include "libs/transport/transport.h"
#include "libs/wire/verdict.h"
#include "services/common/metric_names.h"
#include "tests/support/shell.h"

namespace softarm::cli {
namespace {

using Clock = std::chrono::steady_clock;

ProcessView Process(const std::string& source, const std::string& role, Clock::time_point at) {
  ProcessView p;
  p.metrics.set_source(source);
  p.metrics.set_role(role);
  p.received = at;
  return p;
}

void AddCounter(ProcessView& p, const std::string& name, double value) {
  proto::Counter* c = p.metrics.add_counters();
  c->set_name(name);
  c->set_value(value);
}

void AddGauge(ProcessView& p, const std::string& name, const std::string& unit, double value) {
  proto::Gauge* g = p.metrics.add_gauges();
  g->set_name(name);
  g->set_unit(unit);
  g->set_value(value);
}

bool Has(const std::string& text, const std::string& line) {
  return text.find(line + "\n") != std::string::npos;
}

TEST(PrometheusExporterTest, EveryMetricGetsTheSoftarmPrefixAndRunRoleProcessLabels) {
  const Clock::time_point now = Clock::now();
  RunView view;
  ProcessView learner = Process("learner", "learner", now - std::chrono::seconds(1));
  AddCounter(learner, "updates", 1234);
  AddGauge(learner, "updates_per_s", "1/s", 80.5);
  view.processes["learner"] = learner;
  ProcessView worker = Process("worker-0", "worker", now - std::chrono::seconds(30));
  AddCounter(worker, "env_steps", 5e6);
  view.processes["worker-0"] = worker;

  const std::string text = RenderPrometheusText(RunFamilies(view, "r1", now));
  EXPECT_TRUE(Has(text, "# TYPE softarm_updates_total counter")) << text;
  EXPECT_TRUE(Has(text,
                  "softarm_updates_total{process=\"learner\",role=\"learner\",run=\"r1\"} "
                  "1234"))
      << text;
  EXPECT_TRUE(Has(text, "# TYPE softarm_updates_per_second gauge")) << text;
  EXPECT_TRUE(Has(text,
                  "softarm_updates_per_second{process=\"learner\",role=\"learner\",run=\"r1\"} "
                  "80.5"))
      << text;
  EXPECT_TRUE(Has(text,
                  "softarm_env_steps_total{process=\"worker-0\",role=\"worker\",run=\"r1\"}"
                  " 5000000"))
      << text;
  // Fresh learner up, the worker silent for 30 s down.
  EXPECT_TRUE(Has(text, "softarm_up{process=\"learner\",role=\"learner\",run=\"r1\"} 1")) << text;
  EXPECT_TRUE(Has(text, "softarm_up{process=\"worker-0\",role=\"worker\",run=\"r1\"} 0")) << text;
  EXPECT_TRUE(Has(text, "softarm_eval_reports_total{run=\"r1\"} 0")) << text;
  // Every sample line names a softarm_ metric.
  size_t pos = 0;
  while (pos < text.size()) {
    const size_t end = text.find('\n', pos);
    const std::string line = text.substr(pos, end - pos);
    if (!line.empty() && line[0] != '#') {
      EXPECT_EQ(line.rfind("softarm_", 0), 0u) << line;
    }
    pos = end + 1;
  }
}

TEST(PrometheusExporterTest, ReportsBecomeEvalGaugesPerKind) {
  RunView view;
  proto::EvaluationReport latest;
  latest.set_policy_version(7);
  latest.set_score(3.25);
  latest.set_evaluator_id("evaluator");
  latest.set_meets_paper_bars(true);
  view.reports.push_back(latest);
  proto::EvaluationReport best = latest;
  best.set_policy_version(5);
  view.best = best;
  const std::string text = RenderPrometheusText(RunFamilies(view, "r1", Clock::now()));
  EXPECT_TRUE(Has(text,
                  "softarm_eval_policy_version{kind=\"latest\",process=\"evaluator\","
                  "role=\"evaluator\",run=\"r1\"} 7"))
      << text;
  EXPECT_TRUE(Has(text,
                  "softarm_eval_policy_version{kind=\"best\",process=\"evaluator\","
                  "role=\"evaluator\",run=\"r1\"} 5"))
      << text;
  EXPECT_TRUE(Has(text,
                  "softarm_eval_meets_paper_bars{kind=\"latest\",process=\"evaluator\","
                  "role=\"evaluator\",run=\"r1\"} 1"))
      << text;
  EXPECT_TRUE(Has(text, "softarm_eval_reports_total{run=\"r1\"} 1")) << text;
}

TEST(PrometheusExporterTest, HostileNamesAreSanitisedAndNonFiniteValuesDropped) {
  EXPECT_EQ(PrometheusName("rejected_bad-size"), "rejected_bad_size");
  EXPECT_EQ(PrometheusName("9lives"), "_9lives");
  EXPECT_EQ(PrometheusName(""), "_");
  EXPECT_EQ(PrometheusName("a\"b\n{c}"), "a_b__c_");
  EXPECT_EQ(PrometheusMetricName("updates_per_s"), "updates_per_second");
  EXPECT_EQ(PrometheusMetricName("last_eval_s"), "last_eval_seconds");
  EXPECT_EQ(PrometheusMetricName("steady_mm"), "steady_mm");

  const Clock::time_point now = Clock::now();
  RunView view;
  ProcessView p = Process("w\"1\n", "worker", now);
  AddGauge(p, "x{y}", "", std::numeric_limits<double>::quiet_NaN());
  AddGauge(p, "ok", "", 2);
  // One name reported as a counter and a gauge: the second type is dropped.
  AddCounter(p, "both", 1);
  AddGauge(p, "both_total", "", 2);
  view.processes["w\"1\n"] = p;
  const std::string text = RenderPrometheusText(RunFamilies(view, "r1", now));
  EXPECT_EQ(text.find("softarm_x_y_{"), std::string::npos) << text;
  // Label values are escaped by the serializer, so the line stays one line.
  EXPECT_TRUE(Has(text, "softarm_ok{process=\"w\\\"1\\n\",role=\"worker\",run=\"r1\"} 2")) << text;
  EXPECT_TRUE(Has(text, "softarm_both_total{process=\"w\\\"1\\n\",role=\"worker\",run=\"r1\"} 1"))
      << text;
  EXPECT_EQ(text.find("} 2\nsoftarm_both"), std::string::npos);
}

size_t Count(const std::string& text, const std::string& part) {
  size_t n = 0;
  for (size_t at = text.find(part); at != std::string::npos; at = text.find(part, at + 1)) ++n;
  return n;
}

// A learner that took batches of two workers and dropped samples for two reasons, as the
// learner names them on the metrics topic.
RunView LearnerWithPerWorkerAndPerReasonCounters(Clock::time_point now) {
  namespace m = services::metric;
  RunView view;
  ProcessView learner = Process("learner", "learner", now);
  AddCounter(learner, m::kUpdates, 10);
  AddCounter(learner, std::string(m::kBatchesTakenPrefix) + "worker-0", 12);
  AddCounter(learner, std::string(m::kBatchesTakenPrefix) + "worker-1", 7);
  AddCounter(
      learner,
      m::kRejectedPrefix + std::string(wire::RejectReasonName(wire::RejectReason::kOversized)), 3);
  AddCounter(
      learner,
      m::kRejectedPrefix + std::string(wire::RejectReasonName(wire::RejectReason::kCallbackError)),
      0);
  view.processes["learner"] = learner;
  ProcessView worker = Process("worker-0", "worker", now);
  AddCounter(worker, m::kBatchesPublished, 12);
  view.processes["worker-0"] = worker;
  return view;
}

TEST(PrometheusExporterTest, WorkerAndRejectReasonAreLabelsOfOneFamily) {
  const Clock::time_point now = Clock::now();
  const std::string text =
      RenderPrometheusText(RunFamilies(LearnerWithPerWorkerAndPerReasonCounters(now), "r1", now));
  EXPECT_TRUE(Has(text,
                  "softarm_batches_taken_total{process=\"learner\",role=\"learner\",run=\"r1\","
                  "worker=\"worker-0\"} 12"))
      << text;
  EXPECT_TRUE(Has(text,
                  "softarm_batches_taken_total{process=\"learner\",role=\"learner\",run=\"r1\","
                  "worker=\"worker-1\"} 7"))
      << text;
  EXPECT_TRUE(Has(text,
                  "softarm_rejected_total{process=\"learner\",reason=\"oversized\","
                  "role=\"learner\",run=\"r1\"} 3"))
      << text;
  EXPECT_TRUE(Has(text,
                  "softarm_rejected_total{process=\"learner\",reason=\"callback_error\","
                  "role=\"learner\",run=\"r1\"} 0"))
      << text;
  // One family each, described by its pattern rather than by its first series.
  EXPECT_EQ(Count(text, "# TYPE softarm_batches_taken_total counter\n"), 1u) << text;
  EXPECT_EQ(Count(text, "# TYPE softarm_rejected_total counter\n"), 1u) << text;
  EXPECT_TRUE(Has(text,
                  "# HELP softarm_batches_taken_total batches_taken.<worker>, as reported by the "
                  "learner"))
      << text;
  // Neither the worker nor the reason is left in a name.
  EXPECT_EQ(text.find("softarm_batches_taken_worker"), std::string::npos) << text;
  EXPECT_EQ(text.find("softarm_rejected_oversized"), std::string::npos) << text;
  // Names without a prefix that carries a value are left as they were.
  EXPECT_TRUE(Has(text,
                  "softarm_batches_published_total{process=\"worker-0\",role=\"worker\","
                  "run=\"r1\"} 12"))
      << text;
}

TEST(PrometheusExporterTest, SplitMetricNameTakesTheValueAfterAKnownPrefix) {
  const PrometheusSeriesName taken = SplitMetricName("batches_taken.worker-3");
  EXPECT_EQ(taken.family, "batches_taken");
  EXPECT_EQ(taken.label, "worker");
  EXPECT_EQ(taken.value, "worker-3");
  const PrometheusSeriesName rejected = SplitMetricName("rejected_bad_version");
  EXPECT_EQ(rejected.family, "rejected");
  EXPECT_EQ(rejected.label, "reason");
  EXPECT_EQ(rejected.value, "bad_version");
  // A bare prefix or another name carries no label.
  EXPECT_EQ(SplitMetricName("batches_taken.").label, "");
  EXPECT_EQ(SplitMetricName("batches_taken.").family, "batches_taken.");
  EXPECT_EQ(SplitMetricName("updates_per_s").family, "updates_per_s");
  EXPECT_EQ(SplitMetricName("updates_per_s").label, "");
}

// promtool (Debian's prometheus package) lints the exposition: names, suffixes, one TYPE
// and HELP per family. Skipped where it is not installed.
TEST(PrometheusExporterTest, PromtoolAcceptsTheExposition) {
  if (softarm::testing_support::RunShell("command -v promtool").code != 0) {
    GTEST_SKIP() << "promtool is not installed";
  }
  const Clock::time_point now = Clock::now();
  RunView view = LearnerWithPerWorkerAndPerReasonCounters(now);
  AddGauge(view.processes["learner"], services::metric::kUpdatesPerS, "1/s", 80);
  proto::EvaluationReport report;
  report.set_policy_version(3);
  report.set_score(1.5);
  view.reports.push_back(report);
  view.best = report;
  const std::string text = RenderPrometheusText(RunFamilies(view, "r1", now));
  const std::string path =
      ::testing::TempDir() + "/prometheus_exposition_" + std::to_string(::getpid()) + ".txt";
  std::ofstream(path) << text;
  const softarm::testing_support::ShellResult lint =
      softarm::testing_support::RunShell("promtool check metrics < " + path);
  std::filesystem::remove(path);
  EXPECT_EQ(lint.code, 0) << lint.out << "\n" << text;
  EXPECT_EQ(lint.out, "") << text;
}

std::string HttpGet(int port, const std::string& path) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    ::close(fd);
    return "";
  }
  const std::string request = "GET " + path + " HTTP/1.0\r\nHost: localhost\r\n\r\n";
  (void)!::write(fd, request.data(), request.size());
  std::string response;
  char buf[4096];
  for (ssize_t n; (n = ::read(fd, buf, sizeof buf)) > 0;) response.append(buf, n);
  ::close(fd);
  return response;
}

TEST(PrometheusExporterTest, EndpointServesTheRunAtSlashMetrics) {
  transport::TransportSettings settings;
  settings.backend = transport::Backend::kInProcess;
  settings.run_id = "prom_test";
  auto participant = transport::CreateParticipant(settings);
  RunMonitor monitor(*participant, "");
  PrometheusEndpoint endpoint("127.0.0.1:0", monitor, "prom_test");
  ASSERT_FALSE(endpoint.Ports().empty());
  const std::string response = HttpGet(endpoint.Ports().front(), "/metrics");
  EXPECT_EQ(response.rfind("HTTP/1.", 0), 0u) << response;
  EXPECT_NE(response.find(" 200 "), std::string::npos) << response;
  EXPECT_NE(response.find("softarm_eval_reports_total{run=\"prom_test\"} 0"), std::string::npos)
      << response;
}

TEST(PrometheusExporterTest, AnAddressInUseIsAnErrorNotASilentSecondServer) {
  transport::TransportSettings settings;
  settings.backend = transport::Backend::kInProcess;
  auto participant = transport::CreateParticipant(settings);
  RunMonitor monitor(*participant, "");
  PrometheusEndpoint first("127.0.0.1:0", monitor, "a");
  const std::string taken = "127.0.0.1:" + std::to_string(first.Ports().front());
  EXPECT_ANY_THROW(PrometheusEndpoint(taken, monitor, "b"));
}

}  // namespace
}  // namespace softarm::cli
