#include "libs/policy/policy_file.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "libs/nn/network_codec.h"
#include "libs/util/atomic_file.h"
#include "libs/util/frame.h"
#include "libs/wire/limits.h"

namespace softarm::policy {
namespace {

constexpr util::FrameFormat kPolicyFrame{
    .magic = std::string_view("SAPOLI\r\n", 8),
    .version = wire::kPolicyFrameVersion,
    .name = "policy file",
    .foreign_hint =
        "files written before the frame was introduced are refused: pull or export "
        "the policy again"};

// Finite and in (0, max] ((lo_inclusive: [0, max])): geometry and scales of a policy.
bool Within(double v, double max, bool zero_ok) {
  return std::isfinite(v) && (zero_ok ? v >= 0.0 : v > 0.0) && v <= max;
}

std::optional<std::string> CheckEnvironmentBounds(const proto::PolicyEnvironment& e) {
  const proto::ArmGeometry& a = e.arm();
  const struct {
    const char* name;
    double value;
    double max;
    bool zero_ok;
  } fields[] = {
      {"arm.chamber_radius_mm", a.chamber_radius_mm(), wire::kMaxGeometryMm, false},
      {"arm.chamber_radius2_mm", a.chamber_radius2_mm(), wire::kMaxGeometryMm, true},
      {"arm.min_length_mm", a.min_length_mm(), wire::kMaxGeometryMm, false},
      {"arm.max_length_mm", a.max_length_mm(), wire::kMaxGeometryMm, false},
      {"arm.connector_mm", a.connector_mm(), wire::kMaxGeometryMm, true},
      {"arm.initial_length_mm", a.initial_length_mm(), wire::kMaxGeometryMm, false},
      {"error_scale", e.error_scale(), wire::kMaxErrorScale, false},
      {"max_increment_mm", e.max_increment_mm(), wire::kMaxGeometryMm, false},
      {"success_threshold_mm", e.success_threshold_mm(), wire::kMaxGeometryMm, false},
  };
  for (const auto& f : fields) {
    if (!Within(f.value, f.max, f.zero_ok)) {
      return std::string("environment ") + f.name + " = " + std::to_string(f.value) +
             " is outside " + (f.zero_ok ? "[0, " : "(0, ") + std::to_string(f.max) + "]";
    }
  }
  // Calibration terms: offsets and the tracker frame are signed, bounded like geometry.
  const auto bounded = [](const auto& values, double max) {
    for (double v : values) {
      if (!std::isfinite(v) || std::abs(v) > max) return false;
    }
    return true;
  };
  if (!bounded(a.length_offset_mm(), wire::kMaxGeometryMm) ||
      !bounded(a.base_position_mm(), wire::kMaxGeometryMm) ||
      !bounded(a.base_rotation_deg(), 360.0)) {
    return std::string(
               "environment arm calibration (length_offset_mm, base_position_mm, "
               "base_rotation_deg) must be finite and within +-") +
           std::to_string(wire::kMaxGeometryMm) + " mm / +-360 deg";
  }
  return std::nullopt;
}

std::uint64_t Params(const proto::Network& n) {
  std::uint64_t p = 0;
  for (const proto::DenseLayer& l : n.layers()) {
    p += static_cast<std::uint64_t>(l.weights_size()) + static_cast<std::uint64_t>(l.biases_size());
  }
  return p;
}

}  // namespace

std::string FramePolicyFile(std::string_view message) { return util::Frame(kPolicyFrame, message); }

util::Result<std::string_view> UnframePolicyFile(std::string_view contents) {
  SOFTARM_ASSIGN_OR_RETURN(const util::Unframed unframed, util::Unframe(kPolicyFrame, contents));
  return unframed.message;
}

proto::PolicyEnvironment ToProto(const env::EnvSettings& env) {
  proto::PolicyEnvironment p;
  proto::ArmGeometry* arm = p.mutable_arm();
  arm->set_chamber_radius_mm(env.arm.chamber_radius_mm);
  arm->set_min_length_mm(env.arm.min_length_mm);
  arm->set_max_length_mm(env.arm.max_length_mm);
  arm->set_connector_mm(env.arm.connector_mm);
  arm->set_initial_length_mm(env.arm.initial_length_mm);
  arm->set_chamber_radius2_mm(env.arm.chamber_radius2_mm);
  for (double v : env.arm.length_offset_mm) arm->add_length_offset_mm(v);
  for (double v : env.arm.base_position_mm) arm->add_base_position_mm(v);
  for (double v : env.arm.base_rotation_deg) arm->add_base_rotation_deg(v);
  p.set_error_scale(env.observation.error_scale);
  p.set_max_increment_mm(env.max_increment_mm);
  p.set_success_threshold_mm(env.reward.success_threshold_mm);
  // The paper's layout stays implicit, so such a file reads the same in old readers.
  if (!env::IsPaperLayout(env.observation)) {
    for (env::ObsBlock b : env.observation.blocks) {
      p.add_observation(static_cast<proto::ObservationBlock>(static_cast<int>(b)));
    }
    p.set_velocity_scale(env.observation.velocity_scale);
    if (env::BlockOffset(env.observation, env::ObsBlock::kErrorFine) >= 0) {
      p.set_error_fine_mm(env.observation.error_fine_mm);
    }
  }
  const actuation::ActuationParams& a = env.actuation;
  if (!(a == actuation::ActuationParams{})) {
    proto::ActuationModel* m = p.mutable_actuation();
    for (int k = 0; k < actuation::kChambers; ++k) {
      m->add_dead_time_steps(a.dead_time_steps[k]);
      m->add_lag_steps(a.lag_steps[k]);
      m->add_rate_limit_mm(a.rate_limit_mm[k]);
      m->add_hysteresis_mm(a.hysteresis_mm[k]);
      m->add_map_gain(a.map_gain[k]);
      m->add_map_quadratic_per_mm(a.map_quadratic_per_mm[k]);
      m->add_map_cubic_per_mm2(a.map_cubic_per_mm2[k]);
    }
    m->set_hysteresis_operators(static_cast<uint32_t>(a.hysteresis_operators));
    m->set_max_command_step_mm(a.max_command_step_mm);
  }
  return p;
}

env::EnvSettings FromProto(const proto::PolicyEnvironment& p, env::EnvSettings base) {
  base.arm.chamber_radius_mm = p.arm().chamber_radius_mm();
  base.arm.min_length_mm = p.arm().min_length_mm();
  base.arm.max_length_mm = p.arm().max_length_mm();
  base.arm.connector_mm = p.arm().connector_mm();
  base.arm.initial_length_mm = p.arm().initial_length_mm();
  base.arm.chamber_radius2_mm = p.arm().chamber_radius2_mm();
  // A list of the wrong size is refused by CheckPolicyFile(); here it leaves the default.
  const auto copy = [](const auto& from, auto& to) {
    if (static_cast<size_t>(from.size()) == to.size())
      std::copy(from.begin(), from.end(), to.begin());
  };
  copy(p.arm().length_offset_mm(), base.arm.length_offset_mm);
  copy(p.arm().base_position_mm(), base.arm.base_position_mm);
  copy(p.arm().base_rotation_deg(), base.arm.base_rotation_deg);
  base.observation.error_scale = p.error_scale();
  base.max_increment_mm = p.max_increment_mm();
  base.reward.success_threshold_mm = p.success_threshold_mm();
  // No layout: the paper's. Unknown block values are kept out of range on purpose so
  // that Validate() refuses the file instead of feeding the policy a wrong input.
  base.observation.blocks = {env::ObsBlock::kError, env::ObsBlock::kPreviousAction};
  if (p.observation_size() > 0) {
    base.observation.blocks.clear();
    for (int b : p.observation()) base.observation.blocks.push_back(static_cast<env::ObsBlock>(b));
    base.observation.velocity_scale = p.velocity_scale();
    // Absent (0) without the block; with it, 0 is refused by ValidateLayout().
    if (env::BlockOffset(base.observation, env::ObsBlock::kErrorFine) >= 0) {
      base.observation.error_fine_mm = p.error_fine_mm();
    }
  }
  base.actuation = actuation::ActuationParams{};
  if (p.has_actuation()) {
    const proto::ActuationModel& m = p.actuation();
    actuation::ActuationParams& a = base.actuation;
    copy(m.dead_time_steps(), a.dead_time_steps);
    copy(m.lag_steps(), a.lag_steps);
    copy(m.rate_limit_mm(), a.rate_limit_mm);
    copy(m.hysteresis_mm(), a.hysteresis_mm);
    copy(m.map_gain(), a.map_gain);
    copy(m.map_quadratic_per_mm(), a.map_quadratic_per_mm);
    copy(m.map_cubic_per_mm2(), a.map_cubic_per_mm2);
    // Out of range on purpose when absurd, so that Validate() refuses the file.
    a.hysteresis_operators = static_cast<int>(std::min<uint32_t>(m.hysteresis_operators(), 1000));
    a.max_command_step_mm = m.max_command_step_mm();
  }
  // The file's task region may not fit a different arm; clamp it into the bounds.
  base.task_region.min_length_mm = std::max(base.task_region.min_length_mm, base.arm.min_length_mm);
  base.task_region.max_length_mm = std::min(base.task_region.max_length_mm, base.arm.max_length_mm);
  if (base.task_region.max_length_mm <= base.task_region.min_length_mm) {
    base.task_region.whole_arm = true;
  }
  return base;
}

proto::PolicyFile MakePolicyFile(const proto::Network& actor,
                                 const proto::PolicyEnvironment& environment, PolicyOrigin origin) {
  proto::PolicyFile file;
  file.set_format_version(wire::kPolicyFileFormatVersion);
  *file.mutable_actor() = actor;
  file.set_policy_version(origin.policy_version);
  file.set_updates(origin.updates);
  *file.mutable_environment() = environment;
  // Absent, not empty, for a raw export (has_report() tells the two apart).
  if (origin.report) *file.mutable_report() = std::move(*origin.report);
  file.set_run_id(std::move(origin.run_id));
  file.set_saved_time_ns(origin.saved_time_ns);
  return file;
}

util::Result<LoadedPolicy> CheckPolicyFile(const proto::PolicyFile& file) {
  if (file.format_version() != wire::kPolicyFileFormatVersion) {
    return util::BadInput("policy file format_version " + std::to_string(file.format_version()) +
                          " is not supported (expected " +
                          std::to_string(wire::kPolicyFileFormatVersion) + ")");
  }
  LoadedPolicy out;
  util::Result<nn::Mlp> actor = nn::MlpFromProto(file.actor());
  if (!actor.ok()) return std::move(actor).error().WithContext("policy file actor");
  out.actor = std::move(actor).value();
  if (Params(file.actor()) > wire::kMaxPolicyNetworkParams) {
    return util::BadInput("policy file actor has " + std::to_string(Params(file.actor())) +
                          " parameters, more than " +
                          std::to_string(wire::kMaxPolicyNetworkParams));
  }
  if (!file.has_environment()) {
    return util::BadInput("policy file has no environment settings");
  }
  if (auto e = CheckEnvironmentBounds(file.environment())) {
    return util::BadInput("policy file " + *e);
  }
  const proto::ArmGeometry& arm = file.environment().arm();
  if ((arm.length_offset_mm_size() != 0 && arm.length_offset_mm_size() != 6) ||
      (arm.base_position_mm_size() != 0 && arm.base_position_mm_size() != 3) ||
      (arm.base_rotation_deg_size() != 0 && arm.base_rotation_deg_size() != 3)) {
    return util::BadInput(
        "policy file arm: length_offset_mm needs 6 values, base_position_mm and "
        "base_rotation_deg 3 each (or none)");
  }
  if (file.environment().has_actuation()) {
    const proto::ActuationModel& m = file.environment().actuation();
    for (int size : {m.dead_time_steps_size(), m.lag_steps_size(), m.rate_limit_mm_size(),
                     m.hysteresis_mm_size(), m.map_gain_size(), m.map_quadratic_per_mm_size(),
                     m.map_cubic_per_mm2_size()}) {
      if (size != actuation::kChambers) {
        return util::BadInput("policy file actuation: every per-chamber field needs 6 values");
      }
    }
  }
  out.env = FromProto(file.environment());
  if (auto e = out.env.Validate()) {
    return util::BadInput("policy file environment: " + *e);
  }
  const int obs_dim = env::ObservationSize(out.env.observation);
  if (out.actor.input_size() != obs_dim || out.actor.output_size() != env::kActionDim) {
    return util::BadInput(
        "policy file actor must map " + std::to_string(obs_dim) + " observations (layout " +
        env::FormatObservationBlocks(out.env.observation.blocks) + ") to 6 actions");
  }
  out.file = file;
  return out;
}

util::Status SavePolicyFile(const std::string& path, const proto::PolicyFile& file) {
  std::string bytes;
  if (!file.SerializeToString(&bytes)) return util::Internal("cannot serialize the policy file");
  return util::WriteFileAtomically(path, FramePolicyFile(bytes));
}

util::Result<LoadedPolicy> LoadPolicyFile(const std::string& path) {
  SOFTARM_ASSIGN_OR_RETURN(const std::string bytes,
                           util::ReadFile(path, wire::kMaxPolicyFileBytes));
  util::Result<std::string_view> message = UnframePolicyFile(bytes);
  if (!message.ok()) return std::move(message).error().WithContext(path);
  proto::PolicyFile file;
  if (!file.ParseFromArray(message->data(), static_cast<int>(message->size()))) {
    return util::BadInput(path + ": not a softarm policy file (protobuf parse failed)");
  }
  util::Result<LoadedPolicy> loaded = CheckPolicyFile(file);
  if (!loaded.ok()) return std::move(loaded).error().WithContext(path);
  return loaded;
}

}  // namespace softarm::policy
