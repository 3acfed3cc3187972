#include "libs/config/keys.h"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace softarm::config {
namespace {

std::string_view Trim(std::string_view s) {
  const size_t b = s.find_first_not_of(" \t\r\n");
  if (b == std::string_view::npos) return {};
  const size_t e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

std::string Quoted(std::string_view text) { return "'" + std::string(text) + "'"; }

}  // namespace

long long ParseInteger(std::string_view text, long long min, long long max) {
  const std::string_view t = Trim(text);
  long long value = 0;
  const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), value);
  if (t.empty() || end != t.data() + t.size() || ec == std::errc::invalid_argument) {
    throw std::invalid_argument("not an integer: " + Quoted(text));
  }
  if (ec == std::errc::result_out_of_range || value < min || value > max) {
    throw std::invalid_argument("integer out of range [" + std::to_string(min) + ", " +
                                std::to_string(max) + "]: " + Quoted(text));
  }
  return value;
}

unsigned long long ParseUnsigned(std::string_view text, unsigned long long max) {
  const std::string_view t = Trim(text);
  unsigned long long value = 0;
  const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), value);
  if (t.empty() || end != t.data() + t.size() || ec == std::errc::invalid_argument) {
    throw std::invalid_argument("not a non-negative integer: " + Quoted(text));
  }
  if (ec == std::errc::result_out_of_range || value > max) {
    throw std::invalid_argument("integer out of range [0, " + std::to_string(max) +
                                "]: " + Quoted(text));
  }
  return value;
}

double ParseFinite(std::string_view text, double max_magnitude) {
  const std::string t(Trim(text));
  if (t.empty()) throw std::invalid_argument("not a number: " + Quoted(text));
  char* end = nullptr;
  errno = 0;
  const double value = std::strtod(t.c_str(), &end);
  if (end != t.c_str() + t.size()) throw std::invalid_argument("not a number: " + Quoted(text));
  if (!std::isfinite(value) || errno == ERANGE || std::fabs(value) > max_magnitude) {
    throw std::invalid_argument("not a finite number in range: " + Quoted(text));
  }
  return value;
}

bool ParseBool(std::string_view text) {
  const std::string_view t = Trim(text);
  if (t == "true" || t == "1" || t == "yes" || t == "on") return true;
  if (t == "false" || t == "0" || t == "no" || t == "off") return false;
  throw std::invalid_argument("not a boolean (true/false): " + Quoted(text));
}

std::vector<std::string> SplitList(std::string_view text) {
  std::vector<std::string> out;
  size_t pos = 0;
  while (pos <= text.size()) {
    const size_t comma = std::min(text.find(',', pos), text.size());
    const std::string_view item = Trim(text.substr(pos, comma - pos));
    if (!item.empty()) out.emplace_back(item);
    pos = comma + 1;
  }
  return out;
}

std::string FormatDouble(double value) {
  // %.17g round-trips but prints 0.1 as 0.10000000000000001; take the shortest that does.
  char buf[32];
  for (int precision = 6; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, value);
    if (std::strtod(buf, nullptr) == value) break;
  }
  return buf;
}

std::string FormatFloat(float value) {
  char buf[32];
  for (int precision = 6; precision <= 9; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, static_cast<double>(value));
    if (std::strtof(buf, nullptr) == value) break;
  }
  return buf;
}

std::string ValueCodec<std::vector<std::string>>::Format(const std::vector<std::string>& value) {
  std::string s;
  for (const std::string& item : value) {
    if (!s.empty()) s.push_back(',');
    s.append(item);
  }
  return s;
}

std::vector<int> ValueCodec<std::vector<int>>::Parse(std::string_view text) {
  std::vector<int> out;
  for (const std::string& item : SplitList(text)) {
    out.push_back(static_cast<int>(
        ParseInteger(item, std::numeric_limits<int>::min(), std::numeric_limits<int>::max())));
  }
  return out;
}

std::string ValueCodec<std::vector<int>>::Format(const std::vector<int>& value) {
  std::string s;
  for (int w : value) {
    if (!s.empty()) s.push_back(',');
    s.append(std::to_string(w));
  }
  return s;
}

Check<std::vector<int>> Widths(int lo, int hi) {
  return [lo, hi](const std::vector<int>& widths) -> std::optional<std::string> {
    if (widths.empty()) return "needs at least one width";
    for (int w : widths) {
      if (w < lo || w > hi) {
        return "width " + std::to_string(w) + " out of [" + std::to_string(lo) + ", " +
               std::to_string(hi) + "]";
      }
    }
    return std::nullopt;
  };
}

Check<std::string> Length(std::size_t lo, std::size_t hi) {
  return [lo, hi](const std::string& text) -> std::optional<std::string> {
    if (text.size() >= lo && text.size() <= hi) return std::nullopt;
    return "must be " + std::to_string(lo) + ".." + std::to_string(hi) + " characters, got " +
           std::to_string(text.size());
  };
}

Check<std::string> Identifier(std::size_t max_length) {
  return [max_length,
          length = Length(1, max_length)](const std::string& id) -> std::optional<std::string> {
    if (auto problem = length(id)) return problem;
    for (char c : id) {
      const bool ok =
          (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
      if (!ok) return "only letters, digits and '_' are allowed, got '" + id + "'";
    }
    return std::nullopt;
  };
}

}  // namespace softarm::config
