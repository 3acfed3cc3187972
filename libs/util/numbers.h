// Whole-text number parsing for data files (CSV, logs): nullopt on any trailing garbage,
// overflow or non-finite value. Command lines and config files parse through
// libs/config, whose errors name the key.
#ifndef SOFTARM_LIBS_UTIL_NUMBERS_H_
#define SOFTARM_LIBS_UTIL_NUMBERS_H_

#include <optional>
#include <string_view>

namespace softarm::util {

std::optional<double> ParseDouble(std::string_view text);
std::optional<long long> ParseInt(std::string_view text);

}  // namespace softarm::util

#endif  // SOFTARM_LIBS_UTIL_NUMBERS_H_
