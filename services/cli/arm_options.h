// --config FILE and the arm.* flags of every `softarm` command that runs the arm model
// (fk, ik, play, plot-eval, report, calibrate, bench env), loaded the way `softarm train`
// loads its configuration (services/common/command_line.h): the preset, then the file
// (which may set any key, such as the arm.conf `softarm calibrate` writes), then the flags.
//
// A policy file records the arm it was trained for, and a policy runs on that arm. So a
// command that runs a policy and is also given an arm (--config or an arm.* flag) runs
// only when the two are the same arm; otherwise it refuses (exit 2) naming the first key
// on which they differ, rather than quietly run on an arm the user did not ask for.
//
// Contract: Load() never throws; a bad file or key is printed naming the key (and file
// and line) and gives nullopt, on which the command exits 2 before doing anything.
#ifndef SOFTARM_SERVICES_CLI_ARM_OPTIONS_H_
#define SOFTARM_SERVICES_CLI_ARM_OPTIONS_H_

#include <CLI/CLI.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "libs/arm/arm_params.h"
#include "services/common/command_line.h"
#include "services/common/run_config.h"

namespace softarm::cli {

class ArmOptions {
 public:
  // Adds --config FILE and one flag per arm.* key to `app`, and per key under
  // `extra_prefixes` (calibrate --rig: "run.", "transport.").
  explicit ArmOptions(CLI::App& app, const std::vector<std::string>& extra_prefixes = {});
  ArmOptions(const ArmOptions&) = delete;
  ArmOptions& operator=(const ArmOptions&) = delete;

  // Whether --config or an arm.* flag was given, i.e. the user named an arm.
  bool Given() const;
  // The configuration (its arm is trainer.env.arm); nullopt after printing
  // "softarm <command>: configuration error: <message>" to stderr.
  std::optional<services::RunConfig> Load(std::string_view command) const;
  // For a command about to run a policy trained on `policy_arm`, with `config` from
  // Load(): nullopt when no arm was given or it is the policy's, else why not (to print
  // after "softarm <command>: " and exit 2).
  std::optional<std::string> PolicyArmConflict(const services::RunConfig& config,
                                               const arm::ArmParams& policy_arm) const;
  const services::ConfigOptions& options() const { return options_; }

 private:
  services::ConfigOptions options_;
};

// Nullopt when `a` and `b` are the same arm, else "arm.<key> = <a's> vs <b's>" for the
// first key on which they differ.
std::optional<std::string> FirstArmDifference(const arm::ArmParams& a, const arm::ArmParams& b);

}  // namespace softarm::cli

#endif  // SOFTARM_SERVICES_CLI_ARM_OPTIONS_H_
