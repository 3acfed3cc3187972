// `softarm config`: the effective configuration, as a run would see it: the preset's
// values, then --config FILE, then flags; printed as the `key = value` lines a run
// writes to its config.txt (and loadable again with --config).
#include <iostream>
#include <memory>

#include "services/cli/commands.h"

namespace softarm::cli {

void AddConfigCommand(CLI::App& root, CommandTable& table) {
  CLI::App* app = AddSubcommand(
      root, "config", "print the effective configuration (every key, with defaults)",
      "Prints every configuration key as 'key = value' after the preset, --config FILE and\n"
      "the flags are applied, exactly as `softarm train` writes it to RUN/config.txt.\n"
      "Exit 2 with the key named when a value is wrong.");
  auto options = std::make_shared<services::ConfigOptions>(*app);
  table.Bind(app, [options] {
    const std::optional<services::RunConfig> config = options->LoadOrReport("softarm config");
    if (!config) return kExitUsage;
    std::cout << services::DumpRunConfig(*config);
    return kExitOk;
  });
}

}  // namespace softarm::cli
