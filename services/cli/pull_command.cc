// `softarm pull --out FILE`: asks a run's evaluator for its best policy and writes it,
// with its evaluation report and environment settings, as a PolicyFile.
#include <unistd.h>

#include <iostream>

#include "libs/transport/request_reply.h"
#include "libs/util/flags.h"
#include "libs/wire/policy_file.h"
#include "services/cli/commands.h"
#include "services/common/run_config.h"
#include "services/common/service_runtime.h"

namespace softarm::cli {

int RunPullCommand(std::span<const std::string> args) {
  services::RunConfig config;
  std::string out;
  double timeout_s = 10;
  try {
    std::vector<std::string> rest;
    for (size_t i = 0; i < args.size(); ++i) {
      if ((args[i] == "--out" || args[i] == "--timeout") && i + 1 < args.size()) {
        if (args[i] == "--out") {
          out = args[++i];
        } else {
          auto t = util::ParseDouble(args[++i]);
          if (!t || *t <= 0) throw services::ConfigError("--timeout must be a positive number");
          timeout_s = *t;
        }
      } else if (args[i].starts_with("--out=")) {
        out = args[i].substr(6);
      } else {
        rest.push_back(args[i]);
      }
    }
    services::CommandLine cl = services::ParseCommandLine(rest);
    if (cl.help) {
      std::cout << "usage: softarm pull --out FILE --run.id ID [--timeout S] [--config FILE] "
                   "[--KEY VALUE]\n\n"
                   "Requests the best policy from the run's evaluator and writes it (a\n"
                   "softarm.proto.PolicyFile: actor, environment settings, evaluation report)\n"
                   "atomically to FILE. Exit 1 when no evaluator answers within the timeout\n"
                   "(default 10 s) or it has no policy yet.\n";
      return kExitOk;
    }
    if (out.empty()) throw services::ConfigError("--out FILE is required");
    if (!cl.positionals.empty())
      throw services::ConfigError("unexpected argument '" + cl.positionals[0] + "'");
    config = services::LoadRunConfig(cl.config_file, cl.overrides);
  } catch (const services::ConfigError& e) {
    std::cerr << "softarm pull: configuration error: " << e.what() << "\n";
    return kExitUsage;
  }
  auto participant = transport::CreateParticipant(services::TransportFor(config));
  transport::PolicyClient client(*participant, "pull-" + std::to_string(::getpid()));
  auto reply = client.Call(proto::PolicyRequest(),
                           std::chrono::milliseconds(static_cast<int>(timeout_s * 1000)));
  if (!reply) {
    std::cerr << "softarm pull: no evaluator of run '" << config.run_id << "' answered within "
              << timeout_s << " s\n";
    return kExitFailure;
  }
  if (!reply->found()) {
    std::cerr << "softarm pull: the evaluator has no policy yet: " << reply->error() << "\n";
    return kExitFailure;
  }
  proto::PolicyFile file;
  file.set_format_version(wire::kPolicyFileFormatVersion);
  *file.mutable_actor() = reply->policy().actor();
  file.set_policy_version(reply->policy().version());
  file.set_updates(reply->policy().updates());
  *file.mutable_environment() = reply->environment();
  *file.mutable_report() = reply->report();
  file.set_run_id(config.run_id);
  file.set_saved_time_ns(services::NowNs());
  std::string error;
  if (!wire::CheckPolicyFile(file, &error)) {
    std::cerr << "softarm pull: the evaluator's reply is not a usable policy: " << error << "\n";
    return kExitFailure;
  }
  if (!wire::SavePolicyFile(out, file, &error)) {
    std::cerr << "softarm pull: " << error << "\n";
    return kExitFailure;
  }
  const proto::EvaluationReport& r = reply->report();
  std::cout.precision(10);
  std::cout << "policy=" << out << "\nversion=" << file.policy_version() << "\nscore=" << r.score()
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

}  // namespace softarm::cli
