// Minimal command-line flag parsing shared by the `softarm` CLI and the services.
//
// Contract: Parse() accepts `--name value`, `--name=value`, boolean `--name` (for flags
// declared boolean), `--` to end flags, and collects everything else as positionals.
// Unknown flags and missing values are errors (FlagError names the flag). Nothing here
// exits or prints; callers decide (exit code 2 for usage errors by convention).
#ifndef SOFTARM_LIBS_UTIL_FLAGS_H_
#define SOFTARM_LIBS_UTIL_FLAGS_H_

#include <map>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace softarm::util {

class FlagError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct FlagSpec {
  std::string name;          // without the leading "--"
  std::string value_name;    // shown in help, e.g. "FILE"; empty for boolean flags
  std::string help;          // one line
  std::string default_text;  // shown in help; empty for none
};

class Flags {
 public:
  // Declares a flag that takes a value.
  Flags& Add(std::string name, std::string value_name, std::string help,
             std::string default_text = "");
  // Declares a boolean flag (present = true).
  Flags& AddBool(std::string name, std::string help);

  // Parses `args` (without the program/subcommand name). Throws FlagError.
  void Parse(std::span<const std::string> args);

  bool Has(std::string_view name) const;
  std::optional<std::string> Get(std::string_view name) const;
  std::string GetOr(std::string_view name, std::string fallback) const;
  // Typed getters: throw FlagError naming the flag when the value does not parse.
  double GetDouble(std::string_view name, double fallback) const;
  long long GetInt(std::string_view name, long long fallback) const;
  bool GetBool(std::string_view name) const { return Has(name); }

  const std::vector<std::string>& positionals() const { return positionals_; }
  // All values given on the command line, in order, as (name, value) pairs; booleans
  // carry "true". Lets callers apply flags over a config file.
  const std::vector<std::pair<std::string, std::string>>& given() const { return given_; }

  // Help text listing every declared flag, one per line.
  std::string Help() const;

 private:
  const FlagSpec* Find(std::string_view name) const;

  std::vector<FlagSpec> specs_;
  std::map<std::string, std::string, std::less<>> values_;
  std::vector<std::pair<std::string, std::string>> given_;
  std::vector<std::string> positionals_;
};

// Parses a whole string as a finite double or an integer; nullopt on any trailing
// garbage, overflow or non-finite value.
std::optional<double> ParseDouble(std::string_view text);
std::optional<long long> ParseInt(std::string_view text);

}  // namespace softarm::util

#endif  // SOFTARM_LIBS_UTIL_FLAGS_H_
