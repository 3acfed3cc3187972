#include "services/cli/arm_options.h"

#include <vector>

namespace softarm::cli {

namespace {

std::vector<std::string> Prefixes(const std::vector<std::string>& extra) {
  std::vector<std::string> prefixes = {"arm.", "actuation."};
  prefixes.insert(prefixes.end(), extra.begin(), extra.end());
  return prefixes;
}

}  // namespace

ArmOptions::ArmOptions(CLI::App& app, const std::vector<std::string>& extra_prefixes)
    : options_(app, Prefixes(extra_prefixes)) {}

bool ArmOptions::Given() const {
  if (!options_.config_file().empty()) return true;
  // Only the arm's own flags name an arm (not --run.id of calibrate --rig).
  for (const config::Assignment& a : options_.Given()) {
    if (a.key.starts_with("arm.") || a.key.starts_with("actuation.")) return true;
  }
  return false;
}

std::optional<services::RunConfig> ArmOptions::Load(std::string_view command) const {
  return options_.LoadOrReport("softarm " + std::string(command));
}

std::optional<std::string> ArmOptions::PolicyArmConflict(const services::RunConfig& config,
                                                         const arm::ArmParams& policy_arm) const {
  if (!Given()) return std::nullopt;
  const std::optional<std::string> difference =
      FirstArmDifference(config.trainer.env.arm, policy_arm);
  if (!difference) return std::nullopt;
  std::string given = options_.config_file().empty() ? "" : "--config " + options_.config_file();
  if (!options_.Given().empty()) {
    given += given.empty() ? "the arm.* flags" : " and the arm.* flags";
  }
  return "the arm given by " + given + " is not the one the policy was trained on (" + *difference +
         " in the policy); a policy runs on its own arm: leave out --config and the arm.* "
         "flags, or run it on another arm with `softarm calibrate --evaluate --plant FILE "
         "--policy FILE`";
}

std::optional<std::string> FirstArmDifference(const arm::ArmParams& a, const arm::ArmParams& b) {
  if (a == b) return std::nullopt;
  const config::Keys<arm::ArmParams> keys = arm::ArmParamsKeys();  // keys() refers into it
  for (const config::Key<arm::ArmParams>& key : keys.keys()) {
    const std::string va = key.get(a);
    const std::string vb = key.get(b);
    if (va != vb) return "arm." + key.name + " = " + va + " vs " + vb;
  }
  // Differ below the keys' printed precision.
  return std::string("an arm.* value differs beyond the printed precision");
}

}  // namespace softarm::cli
