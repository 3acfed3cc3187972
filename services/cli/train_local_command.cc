// `softarm train-local`: the single-process reference trainer (environment + DDPG in one
// process, no DDS). Deterministic for a seed; used to tune presets and by the tests.
#include <chrono>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <memory>

#include "libs/agent/trainer.h"
#include "libs/eval/ranking.h"
#include "libs/nn/gemm.h"
#include "libs/nn/network_codec.h"
#include "libs/policy/policy_file.h"
#include "libs/util/atomic_file.h"
#include "services/cli/commands.h"

namespace softarm::cli {
namespace {

struct TrainLocalOptions {
  std::string out;
  std::unique_ptr<services::ConfigOptions> config;
};

int RunTrainLocal(const TrainLocalOptions& options) {
  const std::optional<services::RunConfig> config =
      options.config->LoadOrReport("softarm train-local");
  if (!config) return kExitUsage;
  agent::TrainerSettings s = config->trainer;
  s.eval.keep_traces = false;
  if (auto e = s.Validate()) {
    std::cerr << "softarm train-local: configuration error: " << *e << "\n";
    return kExitUsage;
  }
  nn::SetBlasThreads(1);
  const auto built = std::chrono::steady_clock::now();
  agent::Trainer trainer(s);
  {
    const eval::EvalReport& b = trainer.baseline_report();
    std::cout << std::fixed << std::setprecision(3)
              << "baseline: unreachable=" << b.unreachable_count
              << " success=" << b.position_success_rate << " ss_mean=" << b.steady_state_mean_mm
              << " ss_p95=" << b.steady_state_p95_mm << " ss_max=" << b.steady_state_max_mm
              << " track_mean=" << b.tracking_mean_mm << " track_max=" << b.tracking_max_mm;
    for (const eval::SpeedResult& v : b.by_speed) {
      std::cout << " track@" << v.speed_mm_per_step << "=" << v.mean_mm << "/" << v.max_mm;
    }
    std::cout << " suite_s="
              << std::chrono::duration<double>(std::chrono::steady_clock::now() - built).count()
              << std::endl;
  }
  const auto start = std::chrono::steady_clock::now();
  trainer.Train([&](const agent::TrainerProgress& p) {
    const double t =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::cout << std::fixed << std::setprecision(2) << "t=" << t << "s env_steps=" << p.env_steps
              << " updates=" << p.updates << " train_success=" << p.episodes.success_rate()
              << " train_final_dist=" << p.episodes.mean_final_distance()
              << " eval_success=" << p.eval->position_success_rate
              << " ss_mean=" << p.eval->steady_state_mean_mm
              << " ss_p95=" << p.eval->steady_state_p95_mm
              << " ss_max=" << p.eval->steady_state_max_mm
              << " track_mean=" << p.eval->tracking_mean_mm
              << " track_max=" << p.eval->tracking_max_mm
              << " reach_steps=" << p.eval->mean_steps_to_reach << " score=" << p.eval->score
              << " bars=" << p.eval->meets_paper_bars << " goal=" << (eval::GoalTier(*p.eval) == 2);
    for (const eval::SpeedResult& v : p.eval->by_speed) {
      std::cout << " track@" << v.speed_mm_per_step << "=" << v.mean_mm << "/" << v.max_mm;
    }
    std::cout << " critic_loss=" << p.update->critic_loss << " q=" << p.update->mean_q << std::endl;
  });
  if (!options.out.empty()) {
    const proto::PolicyFile file = policy::MakePolicyFile(
        nn::MlpToProto(trainer.best_actor()), policy::ToProto(s.env), {.run_id = "train-local"});
    if (const util::Status saved = policy::SavePolicyFile(options.out, file); !saved.ok()) {
      return services::ExitWith(std::cerr, "softarm train-local", saved.error());
    }
    std::cout << "best_actor=" << options.out << " best_score=" << trainer.best_report().score
              << "\n";
  }
  return kExitOk;
}

}  // namespace

void AddTrainLocalCommand(CLI::App& root, CommandTable& table) {
  auto options = std::make_shared<TrainLocalOptions>();
  CLI::App* app = AddSubcommand(
      root, "train-local", "train in one process without DDS (the reference trainer)",
      "Trains in one process without DDS on the same configuration keys as `softarm train`\n"
      "(env.*, learner.*, rollout.*, rate.*, evaluator.*), with local.* for the budget and\n"
      "evaluation period, and prints one line per evaluation. Deterministic for the seeds\n"
      "(learner.seed, rollout.seed).");
  app->add_option("--out", options->out,
                  "write the best actor as a policy file (softarm.proto.PolicyFile)")
      ->type_name("FILE");
  options->config = std::make_unique<services::ConfigOptions>(*app);
  table.Bind(app, [options] { return RunTrainLocal(*options); });
}

}  // namespace softarm::cli
