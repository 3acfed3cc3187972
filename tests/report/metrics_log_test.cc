#include "libs/report/metrics_log.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include "tests/support/result_testing.h"

namespace softarm::report {
namespace {

using testing_support::Keep;

namespace fs = std::filesystem;

proto::Metrics SampleMetrics() {
  proto::Metrics m;
  m.set_source("worker-1");
  m.set_role("worker");
  m.set_time_ns(1'700'000'000'123'456'789LL);
  m.set_seq(42);
  proto::Counter* c = m.add_counters();
  c->set_name("env_steps");
  c->set_value(123456);
  c = m.add_counters();
  c->set_name("episodes");
  c->set_value(7);
  proto::Gauge* g = m.add_gauges();
  g->set_name("success_rate");
  g->set_value(0.25);
  g = m.add_gauges();
  g->set_name("env_steps_per_s");
  g->set_value(1500);
  return m;
}

proto::EvaluationReport SampleReport() {
  proto::EvaluationReport r;
  r.set_policy_version(9051);
  r.set_baseline(false);
  r.set_time_ns(1'700'000'042'000'000'000LL);
  r.set_updates(8907);
  r.set_env_steps(300864);
  r.set_score(98.5);
  r.set_position_success_rate(1);
  r.set_steady_state_mean_mm(0.5);
  r.set_steady_state_p95_mm(0.75);
  r.set_steady_state_max_mm(0.8125);
  r.set_tracking_mean_mm(0.625);
  r.set_tracking_max_mm(1.5);
  r.set_mean_steps_to_reach(24.5);
  r.set_meets_paper_bars(true);
  r.set_is_best(true);
  return r;
}

// The lines `softarm train` has always written (e2e scripts and older runs rely on them).
TEST(MetricsLogTest, WriterKeepsTheLogFormat) {
  EXPECT_EQ(ToJson(SampleMetrics()),
            "{\"type\":\"metrics\",\"source\":\"worker-1\",\"role\":\"worker\","
            "\"time_ns\":1700000000123456789,\"seq\":42,\"counters\":{\"env_steps\":123456,"
            "\"episodes\":7},\"gauges\":{\"success_rate\":0.25,\"env_steps_per_s\":1500}}");
  EXPECT_EQ(ToJson(SampleReport()),
            "{\"type\":\"eval_report\",\"policy_version\":9051,\"baseline\":false,"
            "\"time_ns\":1700000042000000000,\"updates\":8907,\"env_steps\":300864,"
            "\"score\":98.5,\"position_success_rate\":1,\"steady_state_mean_mm\":0.5,"
            "\"steady_state_p95_mm\":0.75,\"steady_state_max_mm\":0.8125,"
            "\"tracking_mean_mm\":0.625,\"tracking_max_mm\":1.5,\"mean_steps_to_reach\":24.5,"
            "\"meets_paper_bars\":true,\"is_best\":true}");
}

TEST(MetricsLogTest, WriterRoundsDoublesToTenDigitsAndLogsNonFiniteAsNull) {
  proto::Metrics m;
  m.set_role("learner");
  for (double v : {1.0 / 3.0, 2.5e-7, -12.0, std::numeric_limits<double>::quiet_NaN(),
                   std::numeric_limits<double>::infinity()}) {
    m.add_gauges()->set_value(v);
  }
  m.mutable_gauges(0)->set_name("a");
  m.mutable_gauges(1)->set_name("b");
  m.mutable_gauges(2)->set_name("c");
  m.mutable_gauges(3)->set_name("d");
  m.mutable_gauges(4)->set_name("e");
  const std::string line = ToJson(m);
  EXPECT_NE(line.find("\"gauges\":{\"a\":0.3333333333,\"b\":2.5e-07,\"c\":-12,\"d\":null,"
                      "\"e\":null}"),
            std::string::npos)
      << line;
}

TEST(MetricsLogTest, MetricsLogRoundTripsEveryField) {
  const proto::Metrics m = SampleMetrics();
  std::string error;
  const util::Result<MetricsLogEntry> metrics = Keep(ParseMetricsLogLine(ToJson(m)), &error);
  ASSERT_TRUE(metrics) << error;
  const auto& back = std::get<proto::Metrics>(*metrics);
  EXPECT_EQ(back.source(), m.source());
  EXPECT_EQ(back.role(), m.role());
  EXPECT_EQ(back.time_ns(), m.time_ns());
  EXPECT_EQ(back.seq(), m.seq());
  ASSERT_EQ(back.counters_size(), 2);
  EXPECT_EQ(back.counters(0).name(), "env_steps");
  EXPECT_EQ(back.counters(0).value(), 123456u);
  EXPECT_EQ(back.counters(1).name(), "episodes");
  ASSERT_EQ(back.gauges_size(), 2);
  EXPECT_EQ(back.gauges(0).name(), "success_rate");
  EXPECT_EQ(back.gauges(0).value(), 0.25);
  EXPECT_EQ(back.gauges(1).value(), 1500);

  const proto::EvaluationReport r = SampleReport();
  const util::Result<MetricsLogEntry> report = Keep(ParseMetricsLogLine(ToJson(r)), &error);
  ASSERT_TRUE(report) << error;
  const auto& rb = std::get<proto::EvaluationReport>(*report);
  EXPECT_EQ(rb.policy_version(), r.policy_version());
  EXPECT_EQ(rb.baseline(), r.baseline());
  EXPECT_EQ(rb.time_ns(), r.time_ns());
  EXPECT_EQ(rb.updates(), r.updates());
  EXPECT_EQ(rb.env_steps(), r.env_steps());
  EXPECT_EQ(rb.score(), r.score());
  EXPECT_EQ(rb.position_success_rate(), r.position_success_rate());
  EXPECT_EQ(rb.steady_state_mean_mm(), r.steady_state_mean_mm());
  EXPECT_EQ(rb.steady_state_p95_mm(), r.steady_state_p95_mm());
  EXPECT_EQ(rb.steady_state_max_mm(), r.steady_state_max_mm());
  EXPECT_EQ(rb.tracking_mean_mm(), r.tracking_mean_mm());
  EXPECT_EQ(rb.tracking_max_mm(), r.tracking_max_mm());
  EXPECT_EQ(rb.mean_steps_to_reach(), r.mean_steps_to_reach());
  EXPECT_EQ(rb.meets_paper_bars(), r.meets_paper_bars());
  EXPECT_EQ(rb.is_best(), r.is_best());
  // And back to the same line.
  EXPECT_EQ(ToJson(rb), ToJson(r));
  EXPECT_EQ(ToJson(back), ToJson(m));
}

TEST(MetricsLogTest, NullReadsAsNanAndMissingNumbersAsNan) {
  std::string error;
  const auto entry =
      Keep(ParseMetricsLogLine("{\"type\":\"eval_report\",\"baseline\":false,\"time_ns\":5,"
                               "\"steady_state_mean_mm\":null}"),
           &error);
  ASSERT_TRUE(entry) << error;
  const auto& r = std::get<proto::EvaluationReport>(*entry);
  EXPECT_TRUE(std::isnan(r.steady_state_mean_mm()));
  EXPECT_TRUE(std::isnan(r.tracking_max_mm()));
  EXPECT_EQ(r.env_steps(), 0u);
  EXPECT_FALSE(r.meets_paper_bars());
}

TEST(MetricsLogTest, ParserRejectsWhatTheWriterNeverWrites) {
  std::string error;
  EXPECT_FALSE(Keep(ParseMetricsLogLine("{\"type\":\"metrics\",\"time_ns\":1"), &error));
  EXPECT_EQ(error, "not JSON");
  EXPECT_FALSE(Keep(ParseMetricsLogLine("[1,2]"), &error));
  EXPECT_FALSE(Keep(ParseMetricsLogLine("{\"time_ns\":1}"), &error));
  EXPECT_FALSE(Keep(ParseMetricsLogLine("{\"type\":\"metrics\",\"role\":\"worker\"}"), &error));
  EXPECT_NE(error.find("time_ns"), std::string::npos) << error;
  EXPECT_FALSE(Keep(ParseMetricsLogLine("{\"type\":\"eval_report\",\"time_ns\":1}"), &error));
  EXPECT_NE(error.find("baseline"), std::string::npos) << error;
  EXPECT_FALSE(
      Keep(ParseMetricsLogLine(
               "{\"type\":\"metrics\",\"time_ns\":1,\"counters\":{\"env_steps\":\"many\"}}"),
           &error));
  EXPECT_NE(error.find("counters.env_steps"), std::string::npos) << error;
  EXPECT_FALSE(
      Keep(ParseMetricsLogLine(
               "{\"type\":\"eval_report\",\"baseline\":false,\"time_ns\":1,\"score\":\"high\"}"),
           &error));
  EXPECT_FALSE(Keep(ParseMetricsLogLine("{\"type\":\"heartbeat\",\"time_ns\":1}"), &error));
  EXPECT_NE(error.find("unknown type"), std::string::npos) << error;
}

class MetricsLogFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("softarm_metrics_log_" +
            std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(MetricsLogFileTest, WriterAppendsLinesTheReaderReadsBackInOrder) {
  const fs::path path = dir_ / "metrics.jsonl";
  {
    MetricsLogWriter writer(path);
    ASSERT_TRUE(writer.is_open());
    writer.Append(SampleMetrics());
    writer.Append(SampleReport());
  }
  {
    MetricsLogWriter again(path);  // a resumed run appends
    again.Append(SampleMetrics());
  }
  const MetricsLog log = ReadMetricsLog(path);
  EXPECT_EQ(log.malformed_lines, 0);
  ASSERT_EQ(log.entries.size(), 3u);
  EXPECT_TRUE(std::holds_alternative<proto::Metrics>(log.entries[0]));
  EXPECT_TRUE(std::holds_alternative<proto::EvaluationReport>(log.entries[1]));
  EXPECT_TRUE(std::holds_alternative<proto::Metrics>(log.entries[2]));
}

TEST_F(MetricsLogFileTest, ReaderRejectsMalformedLineAndCountsIt) {
  const fs::path path = dir_ / "metrics.jsonl";
  std::ofstream(path) << ToJson(SampleMetrics()) << "\n"
                      << "{\"type\":\"eval_report\",\"policy_version\":3,\"baseline\":fa\n"
                      << "\n"
                      << "garbage\n"
                      << ToJson(SampleReport()) << "\n";
  const MetricsLog log = ReadMetricsLog(path);
  EXPECT_EQ(log.entries.size(), 2u);
  EXPECT_EQ(log.malformed_lines, 2);
  EXPECT_EQ(log.first_error, "line 2: not JSON");
}

TEST_F(MetricsLogFileTest, MissingLogReadsAsEmpty) {
  const MetricsLog log = ReadMetricsLog(dir_ / "none.jsonl");
  EXPECT_TRUE(log.entries.empty());
  EXPECT_EQ(log.malformed_lines, 0);
}

TEST_F(MetricsLogFileTest, WriterThatCannotOpenDropsLines) {
  MetricsLogWriter writer(dir_ / "no" / "such" / "folder" / "metrics.jsonl");
  EXPECT_FALSE(writer.is_open());
  writer.Append(SampleMetrics());  // no crash, nothing written
}

}  // namespace
}  // namespace softarm::report
