// The configuration every softarm process reads: one flat key = value file shared by
// the learner, the workers, the evaluator and `softarm train`, so that all of them agree
// on the environment, the networks and the transport.
//
// Format: one `key = value` per line, `#` starts a comment, keys as listed by
// `softarm config` (e.g. `learner.batch_size = 256`). `preset = default|paper` is applied
// first wherever it appears; every other key then overrides it. On the command line any
// key may be given as `--key value` or `--key=value`, overriding the file (--config FILE).
// Each key is declared next to the field it sets (e.g. rl::LearnerSettingsKeys() in
// libs/rl/learner_settings.cc); this file only mounts them under their prefixes.
//
// Contract: LoadRunConfig() never touches the network; any problem (unknown key, bad
// value, invalid combination) throws ConfigError whose message names the key (and the
// file and line when it came from a file). Processes print it and exit 2 before they
// join DDS.
#ifndef SOFTARM_SERVICES_COMMON_RUN_CONFIG_H_
#define SOFTARM_SERVICES_COMMON_RUN_CONFIG_H_

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "libs/agent/trainer.h"
#include "libs/config/keys.h"
#include "libs/config/loader.h"
#include "libs/rig/rig_settings.h"
#include "libs/security/security_settings.h"
#include "libs/transport/transport.h"

namespace softarm::services {

using ConfigError = config::ConfigError;

struct LearnerServiceSettings {
  // Publish the actor every this many updates.
  int publish_every_updates = 50;
  // Checkpoint every this many updates, and at least every checkpoint_every_s seconds.
  std::int64_t checkpoint_every_updates = 5000;
  double checkpoint_every_s = 30.0;
  // Checkpoints kept (newest first); older ones are deleted.
  int checkpoints_kept = 2;
  // Stop after this many updates (0: run until stopped).
  std::int64_t max_updates = 0;
  // A learner that holds no predecessor's incarnation (a fresh run folder: a new run,
  // or the same run id started on another host) listens this long on the metrics topic
  // for a live learner of the run before it takes or publishes anything; one that
  // started earlier makes it step down (exit 3). 0: no wait (it still steps down when
  // it hears one later).
  double ownership_probe_s = 2.0;
};

struct WorkerServiceSettings {
  // Name on the wire and in metrics; `softarm train` sets worker-<index>.
  std::string id = "worker-0";
  // Seeds differ per worker: the rollout seed is rollout.seed + 7919 * index.
  int index = 0;
  // Wait for the learner's first weights before acting (else act with a random actor).
  bool wait_for_weights = true;
  // Most transitions per published batch: a worker publishes once it holds this many,
  // and a step that adds more (all envs ending an episode at once, with hindsight
  // relabels: 26 112 transitions at 64 envs) is split into batches of at most this.
  int batch_transitions = 512;
  // Credit window: most transitions in batches published but not yet taken by the
  // learner (0: no window, only DDS back-pressure); 8 batches of 512 by default. Bounds
  // the data waiting in DDS, in bytes, and the policy lag. At least batch_transitions.
  int max_transitions_in_flight = 4096;
  // A worker refused credit this long publishes anyway (a lost learner; a successor
  // releases the window at once). Long enough that a live learner the rate limiter
  // holds back for seconds on a loaded machine does not trip it: at 1 s it fired about
  // once a second per worker there, and the backlog in DDS grew past the window.
  double credit_timeout_s = 10.0;
  // Stop after this many env steps (0: run until stopped).
  std::int64_t max_env_steps = 0;
};

struct EvaluatorServiceSettings {
  // Evaluate every k-th weights version received (the newest one when it falls due).
  int every_kth = 1;
  // Also score the IK baseline once at start.
  bool baseline = true;
  // Most of the wall time spent scoring, in [0.01, 1]: after an evaluation of t seconds the
  // evaluator rests t (1 / max_duty - 1) before it takes the newest weights. 1 scores
  // back to back (a whole core); less leaves CPU to a learner with learner.threads > 1
  // on a small machine, at the cost of scoring fewer versions.
  double max_duty = 1.0;
};

struct TrainServiceSettings {
  // Rollout workers launched by `softarm train`.
  int workers = 2;
  // Stop after this many env steps over all workers (0: no limit).
  std::int64_t budget_env_steps = 3'000'000;
  // Stop after this many seconds (0: no limit). 15 minutes: the default preset met the
  // whole-workspace precision goal after 405-527 s in 3 of 4 runs on 2 cores
  // (docs/tuning.md, "Where the tracking maximum comes from"); the other ended here with
  // the best policy kept.
  double budget_seconds = 900;
  // Stop as soon as an evaluation report meets the paper's bars.
  bool stop_at_paper_bars = true;
  // Stop at the precision goal (eval::MeetsPrecisionGoal) instead; overrides the above.
  bool stop_at_precision_goal = false;
  // Restarts of one crashed child before the run gives up.
  int max_restarts = 5;
  // DDS vendor of the workers when it should differ from transport.dds (the two
  // interoperate); empty: the same.
  std::string worker_dds;
};

config::Keys<LearnerServiceSettings> LearnerServiceKeys();
config::Keys<WorkerServiceSettings> WorkerServiceKeys();
config::Keys<EvaluatorServiceSettings> EvaluatorServiceKeys();
config::Keys<TrainServiceSettings> TrainServiceKeys();

struct RunConfig {
  // Name of the preset the other values started from.
  std::string preset = "default";
  // Run id: topic prefix on the wire and folder name under run.root.
  std::string run_id = "default";
  // Folder holding every run's files (checkpoints, best policy, metrics, plots).
  std::string run_root = "runs";
  // Accept a run.root on a network or FUSE filesystem (services/common/run_lock.h).
  bool allow_network_root = false;
  // Seconds between metrics snapshots of every process.
  double metrics_period_s = 1.0;
  // spdlog level of every process: trace, debug, info, warn, error, critical or off.
  std::string log_level = "info";
  // Log records as text lines (text) or JSON lines for journald/ELK (json).
  std::string log_format = "text";
  transport::TransportSettings transport;
  // DDS Security files (security.*); each process adds its identity in Transport().
  security::SecuritySettings security;
  // env, learner, rollout, rate limiter, eval suite; and for train-local (local.*) the
  // budget and evaluation period of the in-process trainer.
  agent::TrainerSettings trainer;
  LearnerServiceSettings learner_service;
  WorkerServiceSettings worker;
  EvaluatorServiceSettings evaluator;
  TrainServiceSettings train;
  // softarm-rig (rig.*, docs/rig.md): driver, pacing, safety envelope, simulated arm.
  rig::RigSettings rig;

  // run_root/run_id
  std::string RunDir() const;
  // The transport settings of a process of this run (run_id filled in), with the DDS
  // Security files of identity `role` (learner, evaluator, worker-<n>, operator; or
  // security.identity) when security.enabled. Checks those files exist and are
  // readable: throws ConfigError naming the key (the process exits 2 before joining
  // DDS). Without security it reads nothing and never throws.
  transport::TransportSettings Transport(std::string_view role = "") const;

  // What the weights' followers (workers, the evaluator) need of the learner's settings,
  // so that they do not read them. The actor the learner publishes, with the layout's
  // input size, learner.actor_hidden and the anchor mask, randomly initialised from
  // `seed` (a worker acts with it before the first weights and accepts only weights of
  // its architecture).
  nn::Mlp InitialActor(std::uint64_t seed) const;
  // How far a weights version may fall behind the newest one seen before a follower
  // takes it for a new learner (FollowerSlackUpdates of learner.publish_every_updates).
  std::uint64_t FollowerSlack() const;
};

// Every key of a run, mounted from the structs that declare them: run.*, log.*,
// metrics.*, transport.*, arm.*, env.*, learner.*, rate.*, rollout.*, worker.*,
// evaluator.*, train.*, local.*, rig.*. Built once; the order is the order of `softarm config`.
const config::Keys<RunConfig>& RunConfigKeys();

// The named presets ("default", "paper") and the configuration each starts from.
std::vector<std::string> PresetNames();
// Throws ConfigError naming `preset` for an unknown name.
RunConfig PresetConfig(const std::string& name);

// Builds a RunConfig in layers: the preset (the last `preset` assignment of any layer,
// else "default"), `SPDLOG_LEVEL` from the environment as log.level, the file (when
// non-empty), then `overrides` (command-line values). Then agent::Derive() (the fields
// that follow from others), every key's check and the cross checks. Throws ConfigError
// naming the key; reads nothing but the file.
RunConfig LoadRunConfig(const std::string& config_file,
                        const std::vector<config::Assignment>& overrides);
// The same with the file's assignments already read (config::ReadConfigFile).
RunConfig LoadRunConfigFrom(const std::vector<config::Assignment>& file_values,
                            const std::vector<config::Assignment>& overrides);
// (key, value) pairs as command-line assignments (origin "--key").
std::vector<config::Assignment> FlagAssignments(
    const std::vector<std::pair<std::string, std::string>>& flags);

// Every preset by name, built once.
const std::vector<config::NamedDefaults<RunConfig>>& Presets();

// Text for --help: every key with its type, description and default per preset.
std::string ConfigHelp();

// The whole configuration as key = value lines (loadable again by LoadRunConfig); what
// `softarm config` prints and a run writes to config.txt.
std::string DumpRunConfig(const RunConfig& config);

}  // namespace softarm::services

#endif  // SOFTARM_SERVICES_COMMON_RUN_CONFIG_H_
