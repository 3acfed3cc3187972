// One command-line convention for every softarm binary and `softarm` command, on CLI11:
// -h/--help everywhere, --version, --config FILE and --KEY VALUE (or --KEY=VALUE) for
// every configuration key, stray positionals and unknown flags refused (with the
// nearest flag that exists), and three exit codes.
//
// Contract: Parse() never exits; it returns the exit code to end with (0 after --help or
// --version, 2 after a usage error, the message already printed) or nullopt to go on.
// ConfigOptions::Load() only reads the --config file and fails with a BadInput naming the
// key; callers print it and exit 2 (its exit_code()) before anything is written or joins
// DDS. ExitWith() is how an entry turns any util::Error into its exit code.
#ifndef SOFTARM_SERVICES_COMMON_COMMAND_LINE_H_
#define SOFTARM_SERVICES_COMMON_COMMAND_LINE_H_

#include <CLI/CLI.hpp>
#include <deque>
#include <optional>
#include <ostream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "libs/util/result.h"
#include "services/common/run_config.h"

namespace softarm::services {

inline constexpr int kExitOk = 0;         // did what was asked
inline constexpr int kExitFailure = 1;    // ran, and failed (the message says why)
inline constexpr int kExitUsage = 2;      // bad flags or configuration; nothing was done
inline constexpr int kExitStopped = 130;  // stopped by SIGINT/SIGTERM before it finished

// The one place an entry turns an Error into its exit: prints "<who>: <message>" on
// `err` and returns error.exit_code() (2 bad input or not found, 3 busy, 1 otherwise).
int ExitWith(std::ostream& err, std::string_view who, const util::Error& error);

// "<program> <project version> (git <commit>)", from project(VERSION) and the checkout.
std::string VersionLine(std::string_view program);

// An app with the convention's defaults: help flag, --version, no stray positionals.
void ApplyConvention(CLI::App& app, std::string_view program);

// Adds --config FILE and one option per run-config key (group "Configuration") to
// `app`; after parsing, Load() builds the layered configuration. With `prefixes`, only
// the keys under them become flags (`fk` takes arm.*); the file may still set any key.
class ConfigOptions {
 public:
  explicit ConfigOptions(CLI::App& app, const std::vector<std::string>& prefixes = {});
  ConfigOptions(const ConfigOptions&) = delete;
  ConfigOptions& operator=(const ConfigOptions&) = delete;

  // Preset, then the --config file, then the flags given; a BadInput naming the key (or
  // the file) when a layer is wrong.
  util::Result<RunConfig> Load() const;
  // Load(), or nullopt after printing "<who>: configuration error: <message>" to stderr
  // (the caller then exits kExitUsage).
  std::optional<RunConfig> LoadOrReport(std::string_view who) const;
  // The keys given as flags, as assignments ("--key").
  std::vector<config::Assignment> Given() const;
  bool WasGiven(std::string_view key) const;
  // Given as a flag or set in the --config file (as read by the last Load()).
  bool Sets(std::string_view key) const;
  const std::string& config_file() const { return config_file_; }

 private:
  std::string config_file_;
  // The file's assignments as Load() read them, so Sets() need not read it again.
  mutable std::vector<config::Assignment> file_values_;
  // (key, value, option); a deque keeps the value addresses CLI11 writes to stable.
  struct Slot {
    std::string key;
    std::string value;
    CLI::Option* option = nullptr;
  };
  std::deque<Slot> slots_;
};

// Parses `args` (without the program name) into `app`. Unknown flags are reported with
// the nearest registered flag. Returns nullopt to go on, else the exit code.
std::optional<int> Parse(CLI::App& app, std::vector<std::string> args);
std::optional<int> Parse(CLI::App& app, int argc, char** argv);

// The leaf subcommand that was selected (or `app` itself when none).
CLI::App* SelectedLeaf(CLI::App& app);

}  // namespace softarm::services

#endif  // SOFTARM_SERVICES_COMMON_COMMAND_LINE_H_
