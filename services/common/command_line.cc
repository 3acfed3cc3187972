#include "services/common/command_line.h"

#include <algorithm>
#include <iostream>

#include "libs/util/version.h"

namespace softarm::services {
namespace {

// Every long flag the selected command chain accepts, for "did you mean".
void CollectFlags(const CLI::App& app, std::vector<std::string>* out) {
  for (const CLI::Option* option : app.get_options()) {
    for (const std::string& name : option->get_lnames()) out->push_back(name);
  }
}

}  // namespace

std::string VersionLine(std::string_view program) {
  return std::string(program) + " " + std::string(util::Version()) + " (git " +
         std::string(util::GitCommit()) + ")";
}

void ApplyConvention(CLI::App& app, std::string_view program) {
  app.set_help_flag("-h,--help", "show this help and exit");
  app.set_version_flag("--version", VersionLine(program));
  // Extras are collected and refused by Parse(), which names the nearest flag.
  app.allow_extras();
}

ConfigOptions::ConfigOptions(CLI::App& app, const std::vector<std::string>& prefixes) {
  const std::string group = "Configuration (`softarm config` prints the effective values)";
  app.add_option("--config", config_file_, "file of 'key = value' lines; flags override it")
      ->type_name("FILE")
      ->group(group);
  for (const config::Key<RunConfig>& key : RunConfigKeys().keys()) {
    const bool wanted =
        prefixes.empty() || std::any_of(prefixes.begin(), prefixes.end(),
                                        [&](const auto& p) { return key.name.starts_with(p); });
    if (!wanted) continue;
    Slot& slot = slots_.emplace_back();
    slot.key = key.name;
    slot.option =
        app.add_option("--" + key.name, slot.value, key.help + config::PresetValues(key, Presets()))
            ->type_name(key.type)
            ->multi_option_policy(CLI::MultiOptionPolicy::TakeLast)
            ->group(group);
  }
}

std::vector<config::Assignment> ConfigOptions::Given() const {
  std::vector<config::Assignment> given;
  for (const Slot& slot : slots_) {
    if (slot.option->count() > 0) given.push_back({slot.key, slot.value, "--" + slot.key});
  }
  return given;
}

bool ConfigOptions::WasGiven(std::string_view key) const {
  for (const Slot& slot : slots_) {
    if (slot.key == key) return slot.option->count() > 0;
  }
  return false;
}

bool ConfigOptions::Sets(std::string_view key) const {
  if (WasGiven(key)) return true;
  for (const config::Assignment& a : file_values_) {
    if (a.key == key) return true;
  }
  return false;
}

util::Result<RunConfig> ConfigOptions::Load() const {
  // The config library reports by ConfigError; this is where it becomes a value.
  try {
    file_values_ = config_file_.empty() ? std::vector<config::Assignment>()
                                        : config::ReadConfigFile(config_file_);
    return LoadRunConfigFrom(file_values_, Given());
  } catch (const ConfigError& e) {
    return util::BadInput(e.what());
  }
}

std::optional<RunConfig> ConfigOptions::LoadOrReport(std::string_view who) const {
  util::Result<RunConfig> loaded = Load();
  if (!loaded.ok()) {
    std::cerr << who << ": configuration error: " << loaded.error().message() << "\n";
    return std::nullopt;
  }
  return std::move(loaded).value();
}

int ExitWith(std::ostream& err, std::string_view who, const util::Error& error) {
  err << who << ": " << error.message() << "\n";
  return error.exit_code();
}

CLI::App* SelectedLeaf(CLI::App& app) {
  CLI::App* leaf = &app;
  for (;;) {
    std::vector<CLI::App*> selected = leaf->get_subcommands();
    if (selected.empty()) return leaf;
    leaf = selected.front();
  }
}

std::optional<int> Parse(CLI::App& app, std::vector<std::string> args) {
  std::reverse(args.begin(), args.end());  // CLI11 takes a vector back to front
  try {
    app.parse(args);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) {
      app.exit(e);  // --help or --version: printed to stdout
      return kExitOk;
    }
    std::cerr << app.get_name() << ": " << e.what() << " (see --help)\n";
    return kExitUsage;
  }
  // Extras: the first unknown flag or stray positional of the chain is the error.
  std::vector<std::string> flags;
  for (CLI::App* a = &app;;) {
    CollectFlags(*a, &flags);
    std::vector<CLI::App*> selected = a->get_subcommands();
    if (selected.empty()) break;
    a = selected.front();
  }
  // A prefix command passes everything after its flags on, as its arguments.
  if (SelectedLeaf(app)->get_prefix_command()) return std::nullopt;
  const std::vector<std::string> extras = app.remaining(true);
  if (extras.empty()) return std::nullopt;
  const std::string& first = extras.front();
  CLI::App* leaf = SelectedLeaf(app);
  std::string where = leaf->get_name();
  for (CLI::App* p = leaf->get_parent(); p != nullptr; p = p->get_parent()) {
    where = p->get_name() + " " + where;
  }
  if (first.starts_with("-")) {
    const std::string name = first.substr(first.find_first_not_of('-'));
    std::string message = where + ": unknown flag '" + first + "'";
    const std::string nearest = config::NearestName(name.substr(0, name.find('=')), flags);
    if (!nearest.empty()) message += " (did you mean --" + nearest + "?)";
    std::cerr << message << "; see --help\n";
  } else {
    std::cerr << where << ": unexpected argument '" << first << "'; see --help\n";
  }
  return kExitUsage;
}

std::optional<int> Parse(CLI::App& app, int argc, char** argv) {
  return Parse(app, std::vector<std::string>(argv + 1, argv + argc));
}

}  // namespace softarm::services
