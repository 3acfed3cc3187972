#include "services/common/run_config.h"

#include <algorithm>
#include <fstream>
#include <functional>
#include <optional>
#include <sstream>
#include <tuple>

#include "libs/util/flags.h"

namespace softarm::services {
namespace {

struct Entry {
  std::string name;
  std::string help;
  std::function<void(RunConfig&, const std::string&)> set;  // throws std::invalid_argument
  std::function<std::string(const RunConfig&)> get;
};

std::string Trim(const std::string& s) {
  const size_t b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const size_t e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

double ToDouble(const std::string& v) {
  auto d = util::ParseDouble(v);
  if (!d) throw std::invalid_argument("not a finite number: '" + v + "'");
  return *d;
}
long long ToInt(const std::string& v) {
  auto n = util::ParseInt(v);
  if (!n) throw std::invalid_argument("not an integer: '" + v + "'");
  return *n;
}
bool ToBool(const std::string& v) {
  if (v == "true" || v == "1" || v == "yes" || v == "on") return true;
  if (v == "false" || v == "0" || v == "no" || v == "off") return false;
  throw std::invalid_argument("not a boolean (true/false): '" + v + "'");
}
std::vector<std::string> ToList(const std::string& v) {
  std::vector<std::string> out;
  std::stringstream in(v);
  std::string item;
  while (std::getline(in, item, ',')) {
    item = Trim(item);
    if (!item.empty()) out.push_back(item);
  }
  return out;
}
std::vector<int> ToWidths(const std::string& v) {
  std::vector<int> out;
  for (const std::string& s : ToList(v)) {
    const long long w = ToInt(s);
    if (w < 1 || w > 65536) throw std::invalid_argument("layer width out of [1, 65536]: " + s);
    out.push_back(static_cast<int>(w));
  }
  if (out.empty()) throw std::invalid_argument("needs at least one hidden width");
  return out;
}
template <typename T>
std::string Str(const T& v) {
  std::ostringstream out;
  out << v;
  return out.str();
}
// Appends rather than operator+: GCC 12 warns falsely (-Wrestrict) on "," + std::string.
std::string Join(const std::vector<int>& v) {
  std::string s;
  for (int w : v) {
    if (!s.empty()) s.push_back(',');
    s.append(std::to_string(w));
  }
  return s;
}
std::string JoinS(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& w : v) {
    if (!s.empty()) s.push_back(',');
    s.append(w);
  }
  return s;
}

#define SOFTARM_DOUBLE(key, field, help_text)                                          \
  Entry {                                                                              \
    key, help_text, [](RunConfig& c, const std::string& v) { c.field = ToDouble(v); }, \
        [](const RunConfig& c) { return Str(c.field); }                                \
  }
#define SOFTARM_FLOAT(key, field, help_text)                                                   \
  Entry {                                                                                      \
    key, help_text,                                                                            \
        [](RunConfig& c, const std::string& v) { c.field = static_cast<float>(ToDouble(v)); }, \
        [](const RunConfig& c) { return Str(c.field); }                                        \
  }
#define SOFTARM_INT(key, field, help_text)                                  \
  Entry {                                                                   \
    key, help_text,                                                         \
        [](RunConfig& c, const std::string& v) {                            \
          c.field = static_cast<std::decay_t<decltype(c.field)>>(ToInt(v)); \
        },                                                                  \
        [](const RunConfig& c) { return Str(c.field); }                     \
  }
#define SOFTARM_BOOL(key, field, help_text)                                          \
  Entry {                                                                            \
    key, help_text, [](RunConfig& c, const std::string& v) { c.field = ToBool(v); }, \
        [](const RunConfig& c) { return std::string(c.field ? "true" : "false"); }   \
  }
#define SOFTARM_STRING(key, field, help_text)                                \
  Entry {                                                                    \
    key, help_text, [](RunConfig& c, const std::string& v) { c.field = v; }, \
        [](const RunConfig& c) { return c.field; }                           \
  }

const std::vector<Entry>& Entries() {
  static const std::vector<Entry> entries = {
      Entry{"preset", "starting point: default (tuned for 2 cores) or paper (the paper's DDPG)",
            [](RunConfig& c, const std::string& v) { c.preset = v; },
            [](const RunConfig& c) { return c.preset; }},
      SOFTARM_STRING("run.id", run_id, "run id: DDS topic prefix and folder name"),
      SOFTARM_STRING("run.root", run_root, "folder holding the runs' files"),
      SOFTARM_DOUBLE("metrics.period_s", metrics_period_s, "seconds between metrics snapshots"),
      Entry{"transport.dds", "DDS vendor: fastdds or cyclonedds",
            [](RunConfig& c, const std::string& v) {
              auto b = transport::ParseBackend(v);
              if (!b) throw std::invalid_argument("must be fastdds or cyclonedds, got '" + v + "'");
              c.transport.backend = *b;
            },
            [](const RunConfig& c) {
              return std::string(transport::BackendName(c.transport.backend));
            }},
      SOFTARM_INT("transport.domain_id", transport.domain_id, "DDS domain id (0..232)"),
      SOFTARM_BOOL("transport.loopback_only", transport.loopback_only,
                   "all traffic on 127.0.0.1 (single host, tests)"),
      SOFTARM_BOOL("transport.multicast", transport.multicast, "multicast discovery"),
      SOFTARM_STRING("transport.interface", transport.interface_address,
                     "IPv4 address of the network interface to use"),
      Entry{"transport.peers", "unicast discovery peers, comma-separated IPv4 addresses",
            [](RunConfig& c, const std::string& v) { c.transport.peers = ToList(v); },
            [](const RunConfig& c) { return JoinS(c.transport.peers); }},
      SOFTARM_STRING("transport.vendor_config", transport.vendor_config_file,
                     "vendor XML replacing the embedded tuning (deploy/dds/)"),
      SOFTARM_DOUBLE("arm.chamber_radius_mm", trainer.env.arm.chamber_radius_mm,
                     "chamber distance from the segment axis"),
      SOFTARM_DOUBLE("arm.min_length_mm", trainer.env.arm.min_length_mm, "shortest chamber length"),
      SOFTARM_DOUBLE("arm.max_length_mm", trainer.env.arm.max_length_mm, "longest chamber length"),
      SOFTARM_DOUBLE("arm.connector_mm", trainer.env.arm.connector_mm, "connector length"),
      SOFTARM_DOUBLE("arm.initial_length_mm", trainer.env.arm.initial_length_mm,
                     "start length of every chamber"),
      SOFTARM_INT("env.max_steps", trainer.env.max_steps, "steps per episode (truncation)"),
      SOFTARM_DOUBLE("env.max_increment_mm", trainer.env.max_increment_mm, "mm per action unit"),
      SOFTARM_DOUBLE("env.error_scale", trainer.env.observation.error_scale,
                     "observation scale of the tip error (1/mm)"),
      Entry{"env.hold", "episodes go on after reaching (the hold variant; paper: false)",
            [](RunConfig& c, const std::string& v) {
              c.trainer.env.terminate_on_success = !ToBool(v);
            },
            [](const RunConfig& c) {
              return std::string(c.trainer.env.terminate_on_success ? "false" : "true");
            }},
      SOFTARM_DOUBLE("env.reward.threshold_mm", trainer.env.reward.success_threshold_mm,
                     "success threshold eps (paper 5)"),
      SOFTARM_DOUBLE("env.reward.success", trainer.env.reward.success_reward,
                     "reward inside the threshold (paper 500)"),
      SOFTARM_DOUBLE("env.reward.distance", trainer.env.reward.distance_coeff,
                     "weight of the distance outside (paper 0.001)"),
      SOFTARM_DOUBLE("env.reward.inside", trainer.env.reward.inside_distance_coeff,
                     "weight of the distance inside (paper 0)"),
      SOFTARM_DOUBLE("env.reward.action", trainer.env.reward.action_coeff,
                     "weight of the action L1 norm (paper 0.05)"),
      SOFTARM_DOUBLE("env.reward.axis", trainer.env.reward.axis_coeff,
                     "weight of the per-axis errors (paper 0.0003)"),
      SOFTARM_DOUBLE("env.task.min_length_mm", trainer.env.task_region.min_length_mm,
                     "training targets: lower end of the chamber-length box"),
      SOFTARM_DOUBLE("env.task.max_length_mm", trainer.env.task_region.max_length_mm,
                     "training targets: upper end of the chamber-length box"),
      Entry{
          "learner.actor_hidden", "actor hidden widths, e.g. 400,400,400,400",
          [](RunConfig& c, const std::string& v) { c.trainer.learner.actor_hidden = ToWidths(v); },
          [](const RunConfig& c) { return Join(c.trainer.learner.actor_hidden); }},
      Entry{
          "learner.critic_hidden", "critic hidden widths, e.g. 400,400",
          [](RunConfig& c, const std::string& v) { c.trainer.learner.critic_hidden = ToWidths(v); },
          [](const RunConfig& c) { return Join(c.trainer.learner.critic_hidden); }},
      SOFTARM_FLOAT("learner.lr_actor", trainer.learner.actor_optimizer.learning_rate,
                    "actor learning rate"),
      SOFTARM_FLOAT("learner.lr_critic", trainer.learner.critic_optimizer.learning_rate,
                    "critic learning rate"),
      SOFTARM_FLOAT("learner.gamma", trainer.learner.gamma, "discount"),
      SOFTARM_FLOAT("learner.tau", trainer.learner.tau, "soft target update rate"),
      SOFTARM_INT("learner.batch_size", trainer.learner.batch_size, "minibatch size"),
      SOFTARM_INT("learner.n_step", trainer.learner.n_step, "n-step return horizon"),
      SOFTARM_BOOL("learner.twin_critics", trainer.learner.twin_critics, "TD3 twin critics"),
      SOFTARM_FLOAT("learner.target_noise_std", trainer.learner.target_noise_std,
                    "TD3 target policy smoothing noise (0: off)"),
      SOFTARM_INT("learner.actor_delay", trainer.learner.actor_delay, "TD3 delayed actor updates"),
      SOFTARM_FLOAT("learner.max_grad_norm", trainer.learner.max_grad_norm,
                    "global gradient-norm clip (0: off)"),
      SOFTARM_INT("learner.replay_capacity", trainer.learner.replay.capacity, "replay transitions"),
      SOFTARM_BOOL("learner.prioritized", trainer.learner.replay.prioritized, "prioritized replay"),
      SOFTARM_INT("learner.seed", trainer.learner.seed, "seed of the learner's random streams"),
      SOFTARM_INT("learner.publish_every_updates", learner_service.publish_every_updates,
                  "broadcast the actor every N updates"),
      SOFTARM_INT("learner.checkpoint_every_updates", learner_service.checkpoint_every_updates,
                  "checkpoint every N updates"),
      SOFTARM_DOUBLE("learner.checkpoint_every_s", learner_service.checkpoint_every_s,
                     "checkpoint at least every T seconds"),
      SOFTARM_INT("learner.checkpoints_kept", learner_service.checkpoints_kept,
                  "checkpoints kept on disk"),
      SOFTARM_INT("learner.max_updates", learner_service.max_updates,
                  "stop after N updates (0: never)"),
      SOFTARM_DOUBLE("rate.samples_per_insert", trainer.rate_limiter.samples_per_insert,
                     "replay ratio: samples per inserted transition"),
      SOFTARM_INT("rate.min_replay", trainer.rate_limiter.min_size_to_sample,
                  "transitions before the first update"),
      SOFTARM_DOUBLE("rate.error_buffer", trainer.rate_limiter.error_buffer,
                     "allowed drift from the ratio, in samples"),
      SOFTARM_INT("rollout.num_envs", trainer.rollout.num_envs, "environments per worker"),
      SOFTARM_INT("rollout.seed", trainer.rollout.seed, "base seed of the workers"),
      SOFTARM_FLOAT("rollout.noise_std", trainer.rollout.noise.standard_deviation,
                    "OU exploration standard deviation"),
      SOFTARM_FLOAT("rollout.noise_theta", trainer.rollout.noise.mean_attraction_constant,
                    "OU mean attraction constant"),
      SOFTARM_FLOAT("rollout.noise_decay", trainer.rollout.noise.standard_deviation_decay_rate,
                    "OU standard deviation decay rate per step"),
      SOFTARM_FLOAT("rollout.noise_min", trainer.rollout.noise.standard_deviation_min,
                    "OU standard deviation floor"),
      SOFTARM_INT("rollout.random_steps", trainer.rollout.random_steps,
                  "uniform random steps per env before the actor acts"),
      SOFTARM_INT("rollout.her", trainer.rollout.hindsight.relabels_per_step,
                  "hindsight relabels per step (0: off)"),
      SOFTARM_STRING("worker.id", worker.id, "worker name"),
      SOFTARM_INT("worker.index", worker.index, "worker index (seeds differ per index)"),
      SOFTARM_BOOL("worker.wait_for_weights", worker.wait_for_weights,
                   "wait for the learner's first weights before acting"),
      SOFTARM_INT("worker.batch_transitions", worker.batch_transitions,
                  "transitions per published batch"),
      SOFTARM_INT("worker.max_batches_in_flight", worker.max_batches_in_flight,
                  "credit window: batches not yet taken by the learner (0: off)"),
      SOFTARM_DOUBLE("worker.credit_timeout_s", worker.credit_timeout_s,
                     "publish anyway after waiting this long for credit"),
      SOFTARM_INT("worker.max_env_steps", worker.max_env_steps,
                  "stop after N env steps (0: never)"),
      SOFTARM_INT("evaluator.every_kth", evaluator.every_kth,
                  "evaluate every k-th weights version"),
      SOFTARM_BOOL("evaluator.baseline", evaluator.baseline, "score the IK baseline once"),
      SOFTARM_INT("evaluator.heldout_count", trainer.eval.heldout_count,
                  "held-out position targets"),
      SOFTARM_INT("evaluator.heldout_seed", trainer.eval.heldout_seed, "seed of the held-out set"),
      SOFTARM_DOUBLE("evaluator.tracking_speed", trainer.eval.tracking_speed_mm_per_step,
                     "tracking speed, mm per step"),
      SOFTARM_INT("train.workers", train.workers, "rollout workers launched by softarm train"),
      SOFTARM_INT("train.budget_env_steps", train.budget_env_steps,
                  "stop after N env steps over all workers (0: no limit)"),
      SOFTARM_DOUBLE("train.budget_seconds", train.budget_seconds,
                     "stop after T seconds (0: no limit)"),
      SOFTARM_BOOL("train.stop_at_paper_bars", train.stop_at_paper_bars,
                   "stop once an evaluation meets the paper's bars"),
      SOFTARM_BOOL("train.stop_at_precision_goal", train.stop_at_precision_goal,
                   "go on past the paper's bars until the best policy holds every position task "
                   "within 1 mm and tracks within 2 mm"),
      SOFTARM_INT("train.max_restarts", train.max_restarts, "restarts of a crashed child"),
      Entry{"train.worker_dds", "DDS vendor of the workers if not transport.dds (mixed runs)",
            [](RunConfig& c, const std::string& v) {
              if (!v.empty() && !transport::ParseBackend(v)) {
                throw std::invalid_argument("must be fastdds, cyclonedds or empty, got '" + v +
                                            "'");
              }
              c.train.worker_dds = v;
            },
            [](const RunConfig& c) { return c.train.worker_dds; }},
  };
  return entries;
}

const Entry* FindEntry(const std::string& key) {
  for (const Entry& e : Entries()) {
    if (e.name == key) return &e;
  }
  return nullptr;
}

// The preset bundles: learner settings from rl::Preset plus the environment, acting and
// rate-limiting choices that go with them (see docs/reproduction.md for the measurements
// behind "default").
RunConfig Preset(const std::string& name) {
  RunConfig c;
  auto trainer = agent::TrainerPreset(name);
  if (!trainer) throw ConfigError("preset: unknown preset '" + name + "' (default or paper)");
  c.preset = name;
  c.trainer = *trainer;
  c.trainer.eval.keep_traces = false;
  return c;
}

void Apply(RunConfig& c, const std::string& key, const std::string& value,
           const std::string& where) {
  const Entry* e = FindEntry(key);
  if (e == nullptr) throw ConfigError(where + "unknown config key '" + key + "' (see --help)");
  try {
    e->set(c, value);
  } catch (const std::invalid_argument& error) {
    throw ConfigError(where + key + ": " + error.what());
  }
}

}  // namespace

std::string RunConfig::RunDir() const { return run_root + "/" + run_id; }

std::vector<ConfigKey> ConfigKeys() {
  std::vector<ConfigKey> keys;
  for (const Entry& e : Entries()) keys.push_back({e.name, e.help});
  return keys;
}

RunConfig LoadRunConfig(const std::string& config_file,
                        const std::vector<std::pair<std::string, std::string>>& overrides) {
  std::vector<std::tuple<std::string, std::string, std::string>> values;  // key, value, where
  if (!config_file.empty()) {
    std::ifstream in(config_file);
    if (!in) throw ConfigError("--config: cannot open '" + config_file + "'");
    std::string line;
    int number = 0;
    while (std::getline(in, line)) {
      ++number;
      if (const size_t hash = line.find('#'); hash != std::string::npos) line.resize(hash);
      line = Trim(line);
      if (line.empty()) continue;
      const size_t eq = line.find('=');
      const std::string where = config_file + ":" + std::to_string(number) + ": ";
      if (eq == std::string::npos) throw ConfigError(where + "expected 'key = value'");
      values.emplace_back(Trim(line.substr(0, eq)), Trim(line.substr(eq + 1)), where);
    }
  }
  for (const auto& [k, v] : overrides) values.emplace_back(k, v, "--" + k + ": ");
  std::string preset = "default";
  for (const auto& [k, v, where] : values) {
    if (k == "preset") preset = v;
  }
  RunConfig c = Preset(preset);
  for (const auto& [k, v, where] : values) {
    if (k != "preset") Apply(c, k, v, where == "--" + k + ": " ? "" : where);
  }
  // Cross-checks, naming the key that is wrong.
  if (auto e = c.trainer.Validate()) throw ConfigError(*e);
  try {
    transport::CheckSettings(c.transport);
  } catch (const std::exception& e) {
    throw ConfigError(std::string("transport: ") + e.what());
  }
  if (c.metrics_period_s <= 0) throw ConfigError("metrics.period_s must be > 0");
  if (c.learner_service.publish_every_updates < 1) {
    throw ConfigError("learner.publish_every_updates must be >= 1");
  }
  if (c.learner_service.checkpoint_every_updates < 1) {
    throw ConfigError("learner.checkpoint_every_updates must be >= 1");
  }
  if (c.learner_service.checkpoints_kept < 1)
    throw ConfigError("learner.checkpoints_kept must be >= 1");
  if (c.worker.max_batches_in_flight < 0 || c.worker.max_batches_in_flight > 1'000'000) {
    throw ConfigError("worker.max_batches_in_flight must be in [0, 1000000]");
  }
  if (!(c.worker.credit_timeout_s > 0 && c.worker.credit_timeout_s <= 3600)) {
    throw ConfigError("worker.credit_timeout_s must be in (0, 3600]");
  }
  if (c.worker.batch_transitions < 1 || c.worker.batch_transitions > 65536) {
    throw ConfigError("worker.batch_transitions must be in [1, 65536]");
  }
  if (c.evaluator.every_kth < 1) throw ConfigError("evaluator.every_kth must be >= 1");
  if (c.train.workers < 1 || c.train.workers > 64)
    throw ConfigError("train.workers must be in [1, 64]");
  if (c.trainer.learner.n_step != c.trainer.rollout.n_step)
    c.trainer.rollout.n_step = c.trainer.learner.n_step;
  c.trainer.rollout.gamma = c.trainer.learner.gamma;
  return c;
}

CommandLine ParseCommandLine(std::span<const std::string> args,
                             const std::vector<std::string>& extra_bool) {
  CommandLine out;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--help" || a == "-h") {
      out.help = true;
      continue;
    }
    if (a.size() <= 2 || !a.starts_with("--")) {
      out.positionals.push_back(a);
      continue;
    }
    std::string key = a.substr(2);
    std::optional<std::string> value;
    if (const size_t eq = key.find('='); eq != std::string::npos) {
      value = key.substr(eq + 1);
      key.resize(eq);
    }
    if (std::find(extra_bool.begin(), extra_bool.end(), key) != extra_bool.end()) {
      if (value) throw ConfigError("--" + key + " takes no value");
      out.bools.push_back(key);
      continue;
    }
    if (key != "config" && FindEntry(key) == nullptr) {
      throw ConfigError("unknown flag --" + key + " (see --help)");
    }
    if (!value) {
      if (i + 1 >= args.size()) throw ConfigError("--" + key + " needs a value");
      value = args[++i];
    }
    if (key == "config") {
      out.config_file = *value;
    } else {
      out.overrides.emplace_back(key, *value);
    }
  }
  return out;
}

std::string ConfigHelp() {
  std::ostringstream out;
  out << "configuration keys (in a --config file as 'key = value', or as --key VALUE):\n";
  for (const Entry& e : Entries()) {
    std::string left = "  --" + e.name;
    out << left << std::string(left.size() < 36 ? 36 - left.size() : 1, ' ') << e.help << "\n";
  }
  return out.str();
}

std::string DumpRunConfig(const RunConfig& config) {
  std::ostringstream out;
  for (const Entry& e : Entries()) out << e.name << " = " << e.get(config) << "\n";
  return out.str();
}

}  // namespace softarm::services
