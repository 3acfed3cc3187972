#include "services/cli/cli_app.h"

#include <exception>
#include <iostream>

namespace softarm::cli {
namespace {

void CollectCommandPaths(const CLI::App& app, const std::string& prefix,
                         std::vector<std::string>* out) {
  for (const CLI::App* sub : app.get_subcommands({})) {
    const std::string path = prefix.empty() ? sub->get_name() : prefix + " " + sub->get_name();
    out->push_back(path);
    CollectCommandPaths(*sub, path, out);
  }
}

}  // namespace

CLI::App* AddSubcommand(CLI::App& parent, const std::string& name, const std::string& summary,
                        const std::string& description) {
  CLI::App* sub = parent.add_subcommand(name, summary);
  sub->set_help_flag("-h,--help", "show this help and exit");
  if (!description.empty()) sub->footer(description);
  sub->allow_extras();  // refused by services::Parse(), which names the nearest flag
  return sub;
}

CliApp::CliApp()
    : app_(
          "softarm: distributed DDPG training of a two-segment hydraulic soft arm.\n"
          "`softarm <command> --help` describes each command.",
          "softarm") {
  services::ApplyConvention(app_, "softarm");
  app_.require_subcommand(1);
  AddTrainCommand(app_, table_);
  AddWatchCommand(app_, table_);
  AddPullCommand(app_, table_);
  AddConfigCommand(app_, table_);
  AddArmCommands(app_, table_);
  AddTrainLocalCommand(app_, table_);
  AddPlayCommand(app_, table_);
  AddDriveCommand(app_, table_);
  AddRigCommands(app_, table_);
  AddPlotEvalCommand(app_, table_);
  AddReportCommand(app_, table_);
  AddCalibrateCommand(app_, table_);
  AddExportCommand(app_, table_);
  AddSecurityCommands(app_, table_);
  CLI::App* bench = AddSubcommand(app_, "bench", "benchmarks: softarm bench --help");
  bench->require_subcommand(1);
  AddBenchEnvCommand(*bench, table_);
  AddBenchUpdateCommand(*bench, table_);
  AddBenchPeakCommand(*bench, table_);
  AddBenchTransportCommand(*bench, table_);
}

std::vector<std::string> CliApp::CommandPaths() const {
  std::vector<std::string> paths;
  CollectCommandPaths(app_, "", &paths);
  return paths;
}

int CliApp::Run(int argc, char** argv) {
  const std::vector<std::string> args(argv + 1, argv + argc);
  table_.set_args(args);
  // An unknown command word is named as such (CLI11 would only say one is required).
  const CLI::App* parent = &app_;
  for (const std::string& word : args) {
    if (word.starts_with("-")) break;
    const CLI::App* sub = nullptr;
    for (const CLI::App* s : parent->get_subcommands({})) {
      if (s->get_name() == word) sub = s;
    }
    if (sub == nullptr) {
      std::cerr << parent->get_name() << ": unknown command '" << word << "'; commands:";
      for (const CLI::App* s : parent->get_subcommands({})) std::cerr << " " << s->get_name();
      std::cerr << " (see --help)\n";
      return kExitUsage;
    }
    if (sub->get_subcommands({}).empty()) break;
    parent = sub;
  }
  if (std::optional<int> code = services::Parse(app_, argc, argv)) return *code;
  CLI::App* leaf = services::SelectedLeaf(app_);
  const Action* action = table_.Find(leaf);
  if (action == nullptr) {
    std::cerr << "softarm: no action for '" << leaf->get_name() << "'\n";
    return kExitUsage;
  }
  try {
    return (*action)();
  } catch (const services::ConfigError& e) {
    // Found after parsing (e.g. a DDS Security file named by the config is missing).
    std::cerr << "softarm " << leaf->get_name() << ": configuration error: " << e.what() << "\n";
    return kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "softarm " << leaf->get_name() << ": error: " << e.what() << "\n";
    return kExitFailure;
  }
}

}  // namespace softarm::cli
