// `softarm pull --out FILE`: asks a run's evaluator for its best policy and writes it,
// with its evaluation report and environment settings, as a PolicyFile.
#include <unistd.h>

#include <chrono>
#include <iostream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "libs/policy/policy_file.h"
#include "libs/transport/request_reply.h"
#include "services/cli/commands.h"
#include "services/common/process_identity.h"
#include "services/common/run_config.h"
#include "services/common/service_runtime.h"

namespace softarm::cli {

namespace {

// How long `pull` listens after the first answer for a second evaluator (three resends).
constexpr std::chrono::milliseconds kLinger(1500);

struct PullOptions {
  std::string out;
  double timeout_s = 10;
  std::unique_ptr<services::ConfigOptions> config;
};

int RunPull(const PullOptions& options) {
  const std::optional<services::RunConfig> loaded = options.config->LoadOrReport("softarm pull");
  if (!loaded) return kExitUsage;
  const services::RunConfig& config = *loaded;
  const std::string& out = options.out;
  const double timeout_s = options.timeout_s;
  auto participant = transport::CreateParticipant(config.Transport("operator"));
  transport::PolicyClient client(*participant, "pull-" + std::to_string(::getpid()));
  const std::vector<proto::PolicyReply> replies =
      client.CallAll(proto::PolicyRequest(),
                     std::chrono::milliseconds(static_cast<int>(timeout_s * 1000)), kLinger);
  if (replies.empty()) {
    std::cerr << "softarm pull: no evaluator of run '" << config.run_id << "' answered within "
              << timeout_s << " s\n";
    return kExitFailure;
  }
  // One run has one evaluator: answers from two mean a stray or foreign one, and which
  // policy is the run's cannot be told.
  std::map<std::string, std::string> evaluators;  // incarnation -> description
  for (const proto::PolicyReply& r : replies) {
    evaluators.emplace(r.sender().incarnation(), services::Describe(r.sender()));
  }
  if (evaluators.size() > 1) {
    std::cerr << "softarm pull: " << evaluators.size() << " evaluators answered for run '"
              << config.run_id << "'; refusing to choose:\n";
    for (const auto& [incarnation, who] : evaluators) std::cerr << "  " << who << "\n";
    return kExitFailure;
  }
  const proto::PolicyReply* reply = &replies.front();
  if (!reply->found()) {
    std::cerr << "softarm pull: the evaluator has no policy yet: " << reply->error() << "\n";
    return kExitFailure;
  }
  const proto::PolicyFile file =
      policy::MakePolicyFile(reply->policy().actor(), reply->environment(),
                             {.policy_version = reply->policy().version(),
                              .updates = reply->policy().updates(),
                              .report = reply->report(),
                              .run_id = config.run_id,
                              .saved_time_ns = services::NowNs()});
  if (const auto checked = policy::CheckPolicyFile(file); !checked.ok()) {
    std::cerr << "softarm pull: the evaluator's reply is not a usable policy: "
              << checked.error().message() << "\n";
    return kExitFailure;
  }
  if (const util::Status saved = policy::SavePolicyFile(out, file); !saved.ok()) {
    return services::ExitWith(std::cerr, "softarm pull", saved.error());
  }
  const proto::EvaluationReport& r = reply->report();
  std::cout.precision(10);
  std::cout << "policy=" << out << "\nevaluator=" << services::Describe(reply->sender())
            << "\nversion=" << file.policy_version() << "\nscore=" << r.score()
            << "\nposition_success=" << r.position_success_rate()
            << "\nsteady_state_mean_mm=" << r.steady_state_mean_mm()
            << "\ntracking_mean_mm=" << r.tracking_mean_mm()
            << "\ntracking_max_mm=" << r.tracking_max_mm() << "\n";
  for (const proto::TaskResult& t : r.tasks()) {
    if (t.task_name().rfind("paper", 0) != 0) continue;
    if (t.kind() == proto::TASK_KIND_TRACKING) {
      std::cout << "task_" << t.task_name() << "_tracking_mean_mm=" << t.mean_tracking_error_mm()
                << "\ntask_" << t.task_name() << "_tracking_max_mm=" << t.max_tracking_error_mm()
                << "\n";
    } else {
      std::cout << "task_" << t.task_name() << "_steady_state_mm=" << t.steady_state_error_mm()
                << "\ntask_" << t.task_name() << "_steps_to_reach=" << t.steps_to_reach() << "\n";
    }
  }
  return kExitOk;
}

}  // namespace

void AddPullCommand(CLI::App& root, CommandTable& table) {
  auto options = std::make_shared<PullOptions>();
  CLI::App* app = AddSubcommand(
      root, "pull", "fetch the best policy of a run from its evaluator",
      "Requests the best policy from the run's evaluator and writes it (a\n"
      "softarm.proto.PolicyFile: actor, environment settings, evaluation report) atomically\n"
      "to FILE and names the evaluator that answered. Exit 1 when no evaluator answers\n"
      "within the timeout, it has no policy yet, or more than one evaluator answers.");
  app->add_option("--out", options->out, "policy file to write")->required()->type_name("FILE");
  app->add_option("--timeout", options->timeout_s, "seconds to wait for the evaluator")
      ->capture_default_str()
      ->check(CLI::Range(1e-3, 3600.0));
  options->config = std::make_unique<services::ConfigOptions>(*app);
  table.Bind(app, [options] { return RunPull(*options); });
}

}  // namespace softarm::cli
