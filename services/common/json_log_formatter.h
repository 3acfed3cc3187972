// JSON lines logs for journald/ELK users (log.format = json): every record is one JSON
// object on one line, {"time":"2026-12-15T15:40:00.123Z","level":"info",
// "process":"learner","pid":1234,"message":"..."}.
//
// Contract: the output is always one valid JSON object per line, whatever the message
// holds: quotes, control characters and line breaks are escaped, invalid UTF-8 bytes
// become U+FFFD. Time is UTC with milliseconds (RFC 3339). Never throws.
#ifndef SOFTARM_SERVICES_COMMON_JSON_LOG_FORMATTER_H_
#define SOFTARM_SERVICES_COMMON_JSON_LOG_FORMATTER_H_

#include <spdlog/formatter.h>

#include <memory>

namespace softarm::services {

class JsonLogFormatter final : public spdlog::formatter {
 public:
  void format(const spdlog::details::log_msg& msg, spdlog::memory_buf_t& dest) override;
  std::unique_ptr<spdlog::formatter> clone() const override;
};

}  // namespace softarm::services

#endif  // SOFTARM_SERVICES_COMMON_JSON_LOG_FORMATTER_H_
