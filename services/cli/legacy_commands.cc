// TRANSITIONAL: play, plot-eval and report still parse their own arguments; they move
// onto the convention once their analysis has moved into libs/report.
#include <span>
#include <string>

#include "services/cli/commands.h"

namespace softarm::cli {

int RunPlayCommand(std::span<const std::string> args);
int RunPlotEvalCommand(std::span<const std::string> args);
int RunReportCommand(std::span<const std::string> args);

namespace {

void AddLegacy(CLI::App& root, CommandTable& table, const std::string& name,
               const std::string& summary, int (*run)(std::span<const std::string>)) {
  CLI::App* app = root.add_subcommand(name, summary);
  app->set_help_flag();
  app->prefix_command();
  table.Bind(app, [app, run] {
    const std::vector<std::string> args = app->remaining();
    return run(args);
  });
}

}  // namespace

void AddPlayCommand(CLI::App& root, CommandTable& table) {
  AddLegacy(root, table, "play", "run a policy on the arm model: chamber-length schedule as CSV",
            RunPlayCommand);
}
void AddPlotEvalCommand(CLI::App& root, CommandTable& table) {
  AddLegacy(root, table, "plot-eval",
            "evaluate a policy file: paper figures (SVG) and summary tables", RunPlotEvalCommand);
}
void AddReportCommand(CLI::App& root, CommandTable& table) {
  AddLegacy(root, table, "report",
            "compare finished runs: the reproduction tables and figures (docs/)",
            RunReportCommand);
}

}  // namespace softarm::cli
