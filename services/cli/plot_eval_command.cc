// `softarm plot-eval`: evaluates a policy file with the evaluation suite next to the IK
// baseline and writes the paper's figures (Fig. 2 position, Fig. 3 tracking) as SVG plus
// a markdown summary; --robustness adds a table over arms that differ from the training
// model (what docs/reproduction.md quotes). The study is libs/report/policy_evaluation.h.
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "libs/agent/policy_file.h"
#include "libs/agent/trainer.h"
#include "libs/report/policy_evaluation.h"
#include "libs/report/tables.h"
#include "libs/util/flags.h"
#include "services/cli/command_text.h"
#include "services/cli/commands.h"

namespace softarm::cli {
namespace {

constexpr const char* kHelp =
    "usage: softarm plot-eval --policy FILE --out-dir DIR [--robustness]\n\n"
    "Evaluates a policy file with the evaluation suite (the paper's two targets, the\n"
    "held-out set, the paper's two lines, a circle and a helix) next to the IK baseline and\n"
    "writes into DIR (created if missing):\n"
    "  position_<task>.svg   tip x, y, z vs target over time for the paper's targets (Fig. 2)\n"
    "  tracking_<name>.svg   the same plus error over time for each trajectory (Fig. 3)\n"
    "  summary.md            held-out and tracking table for the policy and the baseline\n"
    "  robustness.md         with --robustness: the same policy on arms whose chamber\n"
    "                        radius, connector or length bounds differ by +-5% and +-10%,\n"
    "                        open loop and closed loop, next to the IK baseline\n\n"
    "Exit codes: 0 ok, 1 unreadable policy file or unwritable output, 2 usage error.\n\n"
    "flags:\n";

}  // namespace

int RunPlotEvalCommand(std::span<const std::string> args) {
  util::Flags flags;
  flags.Add("policy", "FILE", "policy file (softarm.proto.PolicyFile) to evaluate")
      .Add("out-dir", "DIR", "folder for the figures and tables")
      .AddBool("robustness", "also evaluate on mismatched arms (robustness.md)")
      .AddBool("help", "show this help");
  try {
    flags.Parse(args);
  } catch (const util::FlagError& e) {
    std::cerr << "softarm plot-eval: " << e.what() << "\n";
    return kExitUsage;
  }
  if (flags.GetBool("help")) {
    std::cout << kHelp << flags.Help();
    return kExitOk;
  }
  if (!flags.positionals().empty()) {
    std::cerr << "softarm plot-eval: unexpected argument '" << flags.positionals()[0]
              << "' (see --help)\n";
    return kExitUsage;
  }
  const std::optional<std::string> policy_path = flags.Get("policy");
  const std::optional<std::string> out_dir = flags.Get("out-dir");
  if (!policy_path || !out_dir) {
    std::cerr << "softarm plot-eval: " << (policy_path ? "--out-dir DIR" : "--policy FILE")
              << " is required (see --help)\n";
    return kExitUsage;
  }
  std::string error;
  const std::optional<agent::LoadedPolicy> loaded = agent::LoadPolicyFile(*policy_path, &error);
  if (!loaded) {
    std::cerr << "softarm plot-eval: --policy: " << error << "\n";
    return kExitFailure;
  }
  const std::filesystem::path dir(*out_dir);
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir)) {
    std::cerr << "softarm plot-eval: --out-dir: cannot create folder " << dir.string() << ": "
              << (ec ? ec.message() : "not a folder") << "\n";
    return kExitFailure;
  }
  report::EvaluatedPolicy evaluated;
  evaluated.file_name = policy_path->substr(policy_path->rfind('/') + 1);
  evaluated.run_id = loaded->file.run_id();
  evaluated.policy_version = loaded->file.policy_version();
  evaluated.updates = loaded->file.updates();
  evaluated.env = loaded->env;
  evaluated.policy = agent::PolicyController(loaded->actor);
  report::PolicyEvaluationSettings settings;
  settings.command = CommandLine("plot-eval", args);
  settings.robustness = flags.GetBool("robustness");
  settings.progress = [](const std::string& line) {
    std::cerr << "softarm plot-eval: " << line << "\n";
  };
  report::PolicyEvaluationOutput output;
  if (!report::WritePolicyEvaluation(evaluated, settings, dir, &output, &error)) {
    std::cerr << "softarm plot-eval: " << error << "\n";
    return kExitFailure;
  }
  const std::vector<std::string>& figures = output.figures;
  const report::HeldOutSummary& ps = output.policy;
  std::cout << "wrote " << figures.size() << " figures and summary.md"
            << (flags.GetBool("robustness") ? " and robustness.md" : "") << " to " << dir.string()
            << "\n";
  std::cout << "policy: held_out_success=" << report::Fixed(ps.success_rate, 3)
            << " steady_state_mean_mm=" << report::Fixed(ps.steady_mean_mm, 3)
            << " tracking_mean_mm=" << report::Fixed(ps.tracking_mean_mm, 3)
            << " score=" << report::Fixed(output.score, 3) << "\n";
  return kExitOk;
}

}  // namespace softarm::cli
