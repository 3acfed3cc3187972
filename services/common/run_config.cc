#include "services/common/run_config.h"

#include <cstdio>
#include <cstdlib>
#include <random>

#include "libs/actuation/actuation_params.h"
#include "libs/agent/rate_limiter.h"
#include "libs/agent/rollout.h"
#include "libs/arm/arm_params.h"
#include "libs/env/env_settings.h"
#include "libs/eval/evaluation.h"
#include "libs/rl/learner_settings.h"
#include "services/common/incarnation.h"

namespace softarm::services {
namespace {

constexpr const char* kLogLevels[] = {"trace", "debug", "info", "warn", "error", "critical", "off"};

std::optional<std::string> CheckLogLevel(const std::string& level) {
  for (const char* l : kLogLevels) {
    if (level == l) return std::nullopt;
  }
  return "must be one of trace, debug, info, warn, error, critical, off; got '" + level + "'";
}

config::Keys<RunConfig> BuildKeys() {
  config::Keys<RunConfig> keys;
  keys.AddCustom(
          "preset", "starting point: default (tuned for 2 cores) or paper (the paper's DDPG)",
          "NAME", [](RunConfig& c, std::string_view v) { c.preset = std::string(v); },
          [](const RunConfig& c) { return c.preset; })
      .Add("run.id", &RunConfig::run_id, "run id: DDS topic prefix and folder name",
           config::Identifier(64))
      .Add("run.root", &RunConfig::run_root, "folder holding the runs' files",
           config::Length(1, 4096))
      .Add("run.allow_network_root", &RunConfig::allow_network_root,
           "accept a run.root on a network or FUSE filesystem (only if no other host "
           "writes to it)")
      .Add("log.level", &RunConfig::log_level,
           "log level: trace, debug, info, warn, error, critical, off (default from "
           "SPDLOG_LEVEL)",
           CheckLogLevel)
      .Add("log.format", &RunConfig::log_format,
           "log records as text lines (text) or one JSON object per line (json: time, "
           "level, process, pid, message)",
           [](const std::string& f) -> std::optional<std::string> {
             if (f == "text" || f == "json") return std::nullopt;
             return "must be text or json; got '" + f + "'";
           })
      .Add("metrics.period_s", &RunConfig::metrics_period_s, "seconds between metrics snapshots",
           config::InRange(0.01, 3600.0))
      .Include("transport.", &RunConfig::transport, transport::TransportSettingsKeys())
      .Include("security.", &RunConfig::security, security::SecuritySettingsKeys())
      .Include(
          "arm.", [](RunConfig& c) -> arm::ArmParams& { return c.trainer.env.arm; },
          arm::ArmParamsKeys())
      .Include(
          "actuation.",
          [](RunConfig& c) -> actuation::ActuationParams& { return c.trainer.env.actuation; },
          actuation::ActuationParamsKeys())
      .Include(
          "env.", [](RunConfig& c) -> env::EnvSettings& { return c.trainer.env; },
          env::EnvSettingsKeys())
      .Include(
          "learner.", [](RunConfig& c) -> rl::LearnerSettings& { return c.trainer.learner; },
          rl::LearnerSettingsKeys())
      .Include("learner.", &RunConfig::learner_service, LearnerServiceKeys())
      .Include(
          "rate.",
          [](RunConfig& c) -> agent::RateLimiterSettings& { return c.trainer.rate_limiter; },
          agent::RateLimiterSettingsKeys())
      .Include(
          "rollout.", [](RunConfig& c) -> agent::RolloutSettings& { return c.trainer.rollout; },
          agent::RolloutSettingsKeys())
      .Include("worker.", &RunConfig::worker, WorkerServiceKeys())
      .Include("evaluator.", &RunConfig::evaluator, EvaluatorServiceKeys())
      .Include(
          "evaluator.", [](RunConfig& c) -> eval::EvalSettings& { return c.trainer.eval; },
          eval::EvalSettingsKeys())
      .Include("train.", &RunConfig::train, TrainServiceKeys())
      .Include("local.", &RunConfig::trainer, agent::TrainerLocalKeys())
      .Include("rig.", &RunConfig::rig, rig::RigSettingsKeys())
      .AddCheck([](const RunConfig& c) -> std::optional<std::string> {
        if (!c.transport.discovery_servers.empty() &&
            c.train.worker_dds == transport::BackendName(transport::Backend::kCycloneDds)) {
          return "transport.discovery_server: a mixed run (train.worker_dds cyclonedds) cannot "
                 "use a discovery server: Cyclone DDS does not speak the Fast DDS Discovery "
                 "Server protocol; use fastdds everywhere, or multicast or peers";
        }
        if (c.worker.max_transitions_in_flight != 0 &&
            c.worker.max_transitions_in_flight < c.worker.batch_transitions) {
          return "worker.max_transitions_in_flight (" +
                 std::to_string(c.worker.max_transitions_in_flight) +
                 ") must be 0 or at least worker.batch_transitions (" +
                 std::to_string(c.worker.batch_transitions) + ")";
        }
        if (c.security.enabled && c.transport.backend == transport::Backend::kInProcess) {
          return "security.enabled: transport.dds inprocess has no DDS Security";
        }
        // The rig's bounds and safe command against the arm (rig.command_*, rig.safe_*).
        if (auto e = rig::ResolveEnvelope(c.rig, c.trainer.env.arm); !e.ok()) {
          return e.error().message();
        }
        return std::nullopt;
      });
  return keys;
}

}  // namespace

config::Keys<LearnerServiceSettings> LearnerServiceKeys() {
  using S = LearnerServiceSettings;
  config::Keys<S> keys;
  keys.Add("publish_every_updates", &S::publish_every_updates,
           "broadcast the actor every N updates", config::InRange(1, 1'000'000))
      .Add("checkpoint_every_updates", &S::checkpoint_every_updates, "checkpoint every N updates",
           config::AtLeast<std::int64_t>(1))
      .Add("checkpoint_every_s", &S::checkpoint_every_s, "checkpoint at least every T seconds",
           config::Positive<double>())
      .Add("checkpoints_kept", &S::checkpoints_kept, "checkpoints kept on disk",
           config::InRange(1, 1000))
      .Add("max_updates", &S::max_updates, "stop after N updates (0: never)",
           config::AtLeast<std::int64_t>(0))
      .Add("ownership_probe_s", &S::ownership_probe_s,
           "a fresh learner listens this long for a live learner of the run before it starts "
           "(an earlier one makes it step down, exit 3)",
           config::InRange(0.0, 60.0));
  return keys;
}

config::Keys<WorkerServiceSettings> WorkerServiceKeys() {
  using S = WorkerServiceSettings;
  config::Keys<S> keys;
  keys.Add("id", &S::id, "worker name on the wire and in metrics", config::Length(1, 64))
      .Add("index", &S::index, "worker index (seeds differ per index)",
           config::InRange(0, 1'000'000))
      .Add("wait_for_weights", &S::wait_for_weights,
           "wait for the learner's first weights before acting")
      .Add("batch_transitions", &S::batch_transitions,
           "most transitions per published batch (bigger steps are split)",
           config::InRange(1, 65536))
      .Add("max_transitions_in_flight", &S::max_transitions_in_flight,
           "credit window: transitions published, not yet taken by the learner (0: off)",
           config::InRange(0, 100'000'000))
      .Add("credit_timeout_s", &S::credit_timeout_s,
           "publish anyway after waiting this long for credit", config::InRange(1e-3, 3600.0))
      .Add("max_env_steps", &S::max_env_steps, "stop after N env steps (0: never)",
           config::AtLeast<std::int64_t>(0));
  return keys;
}

config::Keys<EvaluatorServiceSettings> EvaluatorServiceKeys() {
  using S = EvaluatorServiceSettings;
  config::Keys<S> keys;
  keys.Add("every_kth", &S::every_kth, "evaluate every k-th weights version",
           config::InRange(1, 1'000'000))
      .Add("baseline", &S::baseline, "score the IK baseline once")
      .Add("max_duty", &S::max_duty,
           "most of the wall time spent scoring, [0.01, 1]: after an evaluation of t s the "
           "evaluator rests t (1 / max_duty - 1) s (1: back to back)",
           [](double d) -> std::optional<std::string> {
             // The floor bounds the rest at 99 evaluations: a tiny value would stop
             // the evaluator for good, with nobody told.
             if (d >= 0.01 && d <= 1.0) return std::nullopt;
             char got[32];
             std::snprintf(got, sizeof(got), "%g", d);
             return std::string("must be in [0.01, 1], got ") + got;
           });
  return keys;
}

config::Keys<TrainServiceSettings> TrainServiceKeys() {
  using S = TrainServiceSettings;
  config::Keys<S> keys;
  keys.Add("workers", &S::workers, "rollout workers launched by softarm train",
           config::InRange(1, 64))
      .Add("budget_env_steps", &S::budget_env_steps,
           "stop after N env steps over all workers (0: no limit)",
           config::AtLeast<std::int64_t>(0))
      .Add("budget_seconds", &S::budget_seconds, "stop after T seconds (0: no limit)",
           config::InRange(0.0, 1e7))
      .Add("stop_at_paper_bars", &S::stop_at_paper_bars,
           "stop once an evaluation meets the paper's bars")
      .Add("stop_at_precision_goal", &S::stop_at_precision_goal,
           "go on past the paper's bars until the best policy meets the precision goal "
           "(>= 99 % held, steady-state p95 <= 1 mm, max <= 2 mm, tracking <= 2 mm)")
      .Add("max_restarts", &S::max_restarts, "restarts of a crashed child",
           config::InRange(0, 1000))
      .AddCustom(
          "worker_dds", "DDS vendor of the workers if not transport.dds (mixed runs)", "VENDOR",
          [](S& s, std::string_view v) {
            if (!v.empty() && !transport::ParseBackend(v)) {
              throw std::invalid_argument("must be fastdds, cyclonedds or empty, got '" +
                                          std::string(v) + "'");
            }
            s.worker_dds = std::string(v);
          },
          [](const S& s) { return s.worker_dds; });
  return keys;
}

std::string RunConfig::RunDir() const { return run_root + "/" + run_id; }

transport::TransportSettings RunConfig::Transport(std::string_view role) const {
  transport::TransportSettings t = transport;
  t.run_id = run_id;
  t.security = security::ResolveSecurityFiles(security, role);
  return t;
}

nn::Mlp RunConfig::InitialActor(std::uint64_t seed) const {
  const rl::LearnerSettings& l = trainer.learner;
  nn::Mlp actor = agent::MakeActor(env::ObservationSize(trainer.env.observation), env::kActionDim,
                                   l.actor_hidden, l.actor_anchor_keep);
  std::mt19937_64 rng(seed);
  actor.Initialize(rng, l.final_layer_init);
  return actor;
}

std::uint64_t RunConfig::FollowerSlack() const {
  return FollowerSlackUpdates(learner_service.publish_every_updates);
}

const config::Keys<RunConfig>& RunConfigKeys() {
  static const config::Keys<RunConfig> keys = BuildKeys();
  return keys;
}

std::vector<std::string> PresetNames() { return {"default", "paper"}; }

// The preset bundles: learner settings from rl::Preset plus the environment, acting and
// rate-limiting choices that go with them (see docs/reproduction.md for the measurements
// behind "default").
RunConfig PresetConfig(const std::string& name) {
  RunConfig c;
  auto trainer = agent::TrainerPreset(name);
  if (!trainer) throw ConfigError("preset: unknown preset '" + name + "' (default or paper)");
  c.preset = name;
  c.trainer = *trainer;
  c.trainer.eval.keep_traces = false;
  // `softarm train` with no flags gives the best policy: the default preset goes on to
  // the precision goal (budget as the cap); the paper preset stops at the paper's bars.
  c.train.stop_at_precision_goal = name == "default";
  return c;
}

RunConfig LoadRunConfig(const std::string& config_file,
                        const std::vector<config::Assignment>& overrides) {
  return LoadRunConfigFrom(
      config_file.empty() ? std::vector<config::Assignment>() : config::ReadConfigFile(config_file),
      overrides);
}

RunConfig LoadRunConfigFrom(const std::vector<config::Assignment>& file_values,
                            const std::vector<config::Assignment>& overrides) {
  std::vector<config::Assignment> values;
  if (const char* level = std::getenv("SPDLOG_LEVEL"); level != nullptr && *level != '\0') {
    values.push_back({"log.level", level, "SPDLOG_LEVEL"});
  }
  values.insert(values.end(), file_values.begin(), file_values.end());
  values.insert(values.end(), overrides.begin(), overrides.end());
  std::string preset = "default";
  for (const config::Assignment& a : values) {
    if (a.key == "preset") preset = a.value;
  }
  RunConfig c = PresetConfig(preset);
  std::vector<config::Assignment> rest;
  for (const config::Assignment& a : values) {
    if (a.key != "preset") rest.push_back(a);
  }
  const config::Keys<RunConfig>& keys = RunConfigKeys();
  config::Apply(keys, rest, c);
  agent::Derive(c.trainer);
  config::Validate(keys, c);
  return c;
}

std::vector<config::Assignment> FlagAssignments(
    const std::vector<std::pair<std::string, std::string>>& flags) {
  std::vector<config::Assignment> values;
  for (const auto& [k, v] : flags) values.push_back({k, v, "--" + k});
  return values;
}

const std::vector<config::NamedDefaults<RunConfig>>& Presets() {
  static const std::vector<config::NamedDefaults<RunConfig>> presets = [] {
    std::vector<config::NamedDefaults<RunConfig>> p;
    for (const std::string& name : PresetNames()) p.push_back({name, PresetConfig(name)});
    return p;
  }();
  return presets;
}

std::string ConfigHelp() {
  return "configuration keys (in a --config file as 'key = value', or as --key VALUE;\n"
         "[default preset value; paper preset value where it differs]):\n" +
         config::Help(RunConfigKeys(), Presets());
}

std::string DumpRunConfig(const RunConfig& config) { return config::Dump(RunConfigKeys(), config); }

}  // namespace softarm::services
