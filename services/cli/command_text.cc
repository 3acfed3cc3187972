#include "services/cli/command_text.h"

namespace softarm::cli {

std::string ShellQuote(const std::string& arg) {
  const bool safe = !arg.empty() && arg.find_first_not_of(
                                        "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                                        "0123456789_./=:,+-@%") == std::string::npos;
  if (safe) return arg;
  std::string out = "'";
  for (char c : arg) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string CommandLine(const std::string& command, std::span<const std::string> args) {
  std::string out = "softarm " + command;
  for (const std::string& a : args) {
    // Two appends, not " " + x: GCC 12 reports a false -Wrestrict on the latter.
    out += ' ';
    out += ShellQuote(a);
  }
  return out;
}

}  // namespace softarm::cli
