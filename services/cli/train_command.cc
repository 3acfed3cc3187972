// `softarm train`: a whole training run on this host (services/train/train_app.h). This
// file parses the command line and hands the run to the app.
#include <unistd.h>

#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <utility>

#include "services/cli/commands.h"
#include "services/common/run_config.h"
#include "services/common/service_runtime.h"
#include "services/train/train_app.h"

namespace softarm::cli {
namespace {

struct TrainOptions {
  std::unique_ptr<services::ConfigOptions> config;
  bool quiet = false;
  bool no_plots = false;
  // --security DIR: security.enabled = true, security.dir = DIR.
  std::string security_dir;
};

int RunTrain(const TrainOptions& options) {
  std::optional<services::RunConfig> config = options.config->LoadOrReport("softarm train");
  if (!config) return kExitUsage;
  const train::TrainFlags flags{options.config->Sets("run.id"),
                                options.config->Sets("transport.loopback_only"),
                                options.security_dir};
  if (std::optional<std::string> problem = train::PrepareTrainConfig(*config, flags)) {
    std::cerr << "softarm train: configuration error: " << *problem << "\n";
    return kExitUsage;
  }
  train::TrainAppOptions app_options;
  app_options.quiet = options.quiet;
  app_options.plots = !options.no_plots;
  app_options.tty = ::isatty(STDOUT_FILENO);
  auto participant = transport::CreateParticipant(config->Transport("operator"));
  train::TrainApp app(std::move(*config), app_options, *participant);
  services::InstallStopSignals();
  services::StopOnSignal stop_on_signal([&app] { app.Stop(); });
  return app.Run();
}

}  // namespace

void AddTrainCommand(CLI::App& root, CommandTable& table) {
  auto options = std::make_shared<TrainOptions>();
  CLI::App* app = AddSubcommand(
      root, "train", "run a training on this host: learner, workers, evaluator (the main job)",
      "Runs a training on this host: the learner, train.workers workers and the evaluator\n"
      "as child processes over loopback DDS. Shows a progress line, restarts crashed\n"
      "children, stops when the evaluator reports the paper's bars\n"
      "(train.stop_at_paper_bars), the precision goal (train.stop_at_precision_goal, on by\n"
      "default in the default preset: >= 99 % of the reachable position tasks held,\n"
      "steady-state p95 <= 1 mm and max <= 2 mm, tracking <= 2 mm up to 2 mm/step) or at\n"
      "train.budget_env_steps /\n"
      "train.budget_seconds, then prints where the best policy, checkpoints, metrics and\n"
      "plots are. Without --run.id a new run id is made; give an existing one to resume it.\n"
      "Without transport.loopback_only set, it is true (one host).\n\n"
      "Exit codes (result= in the summary): 0 goal or budget reached, 1 the run failed (a\n"
      "process kept crashing or had a bad configuration, a checkpoint or the best policy\n"
      "could not be written), 2 bad configuration, 130 stopped by Ctrl-C/SIGTERM.");
  app->add_flag("--quiet", options->quiet, "no progress line, only the summary");
  app->add_flag("--no-plots", options->no_plots, "do not draw the figures at the end");
  app->add_option("--security", options->security_dir,
                  "DDS Security: every process with its role's identity from DIR (made by "
                  "softarm security init); = --security.enabled true --security.dir DIR");
  options->config = std::make_unique<services::ConfigOptions>(*app);
  table.Bind(app, [options] { return RunTrain(*options); });
}

}  // namespace softarm::cli
