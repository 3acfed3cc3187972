// JSON lines logs: every record is one parseable JSON object, whatever the message holds.
#include "services/common/json_log_formatter.h"

#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>

#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

namespace softarm::services {
namespace {

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

TEST(JsonLogFormatterTest, WritesOneValidObjectPerLineWithEveryField) {
  std::ostringstream out;
  auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(out);
  spdlog::logger logger("worker-1", sink);
  logger.set_formatter(std::make_unique<JsonLogFormatter>());
  logger.info("plain");
  logger.warn("quote \" backslash \\ newline\n tab\t ctrl \x01 bad utf8 \xff end");
  logger.flush();

  const std::vector<std::string> lines = Lines(out.str());
  ASSERT_EQ(lines.size(), 2u) << out.str();
  const nlohmann::json first = nlohmann::json::parse(lines[0]);
  EXPECT_EQ(first["level"], "info");
  EXPECT_EQ(first["process"], "worker-1");
  EXPECT_EQ(first["message"], "plain");
  EXPECT_GT(first["pid"].get<int>(), 0);
  const std::string time = first["time"];
  ASSERT_EQ(time.size(), 24u) << time;  // 2026-12-15T15:40:00.123Z
  EXPECT_EQ(time[10], 'T');
  EXPECT_EQ(time.back(), 'Z');

  const nlohmann::json second = nlohmann::json::parse(lines[1]);
  EXPECT_EQ(second["level"], "warning");
  const std::string message = second["message"];
  EXPECT_NE(message.find("quote \" backslash \\ newline\n tab\t ctrl \x01"), std::string::npos);
  EXPECT_NE(message.find("\xEF\xBF\xBD end"), std::string::npos);  // U+FFFD
}

}  // namespace
}  // namespace softarm::services
