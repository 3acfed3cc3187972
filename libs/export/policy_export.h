// A trained policy in the forms controllers run (`softarm export`): a dependency-free C99
// header, an ONNX model, or JSON. Every form carries the observation layout and scaling,
// the action scaling and the arm the policy was trained on, all from ONE description
// (DescribeObservation()), so the formats cannot disagree about what the inputs mean.
//
// Contract: pure functions of a checked policy (policy::CheckPolicyFile() / LoadPolicyFile());
// they allocate their output and never throw for such a policy, except ExportOnnx() and
// ExportJson(), which throw std::runtime_error if protobuf cannot serialise. No I/O.
//
// Actuation (libs/actuation): a policy trained on a non-ideal actuation acts on COMMANDS
// (each action moves a chamber's command by action * the command step), and the chambers
// follow through the policy's actuation model. Every form lists the actuation.* keys; the
// C header also carries that model, with the policy's parameters baked in and the same
// double arithmetic as libs/actuation/actuator.cc, so that a controller keeps the
// actuation estimate from the commands it sends and the observation builder fills the
// actuation blocks (chamber_estimate, command_pending, hysteresis_state,
// command_direction) from it. Ideal actuation: the header is as before, no model.
#ifndef SOFTARM_LIBS_EXPORT_POLICY_EXPORT_H_
#define SOFTARM_LIBS_EXPORT_POLICY_EXPORT_H_

#include <string>
#include <utility>
#include <vector>

#include "libs/env/observation.h"
#include "libs/policy/policy_file.h"
#include "proto/policy_file.pb.h"

namespace softarm::exporter {

// One input or output of the policy.
struct InterfaceField {
  int index = 0;
  std::string name;        // "err_x", "prev_a1", "a1"
  std::string definition;  // how to compute it, in words and symbols
  std::string unit;
};

struct ObservationDescription {
  std::vector<InterfaceField> observation;  // env::ObservationSize(layout) entries, in order
  std::vector<env::ObsBlock> blocks;        // the layout, in order
  double velocity_scale = 0;                // target velocity multiplier (per mm per step)
  double error_fine_mm = 0;                 // error_fine block: tanh(error / this)
  std::vector<InterfaceField> action;       // env::kActionDim entries
  double error_scale = 0;                   // 1/mm
  double max_increment_mm = 0;              // mm per action unit (the command step)
  double min_length_mm = 0;
  double max_length_mm = 0;
  double initial_length_mm = 0;
  // How the action is applied, one sentence.
  std::string action_rule;
  // The arm the policy was trained on, as `arm.<key>` = value (loadable by --config).
  std::vector<std::pair<std::string, std::string>> arm;
  // False when the policy's actuation is not ideal: actions move commands and the
  // chambers follow through the model described by `actuation`.
  bool actuation_ideal = true;
  // Every actuation key, as `actuation.<key>` = value (loadable by --config); listed by
  // the text forms only when the actuation is not ideal.
  std::vector<std::pair<std::string, std::string>> actuation;
};

// THE description of a policy's interface, from the layout its file records
// (PolicyEnvironment.observation, libs/env/observation.h; empty: the paper's error and
// previous action). Field names: err_x..z, prev_a1..6, len_1..6, tvel_x..z, err_fine_x..z,
// est_1..6 (chamber_estimate), pend_1..6 (command_pending), hyst_1..6 (hysteresis_state),
// dir_1..6 (command_direction).
ObservationDescription DescribeObservation(const proto::PolicyEnvironment& environment);

// The description as a markdown table (docs, --help) and as commented text lines.
std::string ObservationTable(const ObservationDescription& d);

// C99 header: static const weight arrays, softarm_policy_act(obs, action) and
// softarm_policy_observation(target, tip, prev_action, lengths, target_velocity, obs),
// generated for the policy's layout. Needs only <math.h> (tanhf, tanh). With non-ideal
// actuation, also softarm_policy_actuation_state, softarm_policy_actuation_rest(state,
// commands), softarm_policy_actuation_step(state, commands) and
// softarm_policy_apply_action(action, applied, commands), and the builder takes the
// state as well: softarm_policy_observation(target, tip, prev_action, commands,
// target_velocity, state, obs).
std::string ExportC(const policy::LoadedPolicy& policy);
// ONNX (opset 13, IR 7): input "observation" [batch, ObservationSize] float32, output "action"
// [batch, 6]; Gemm + Relu/Tanh (+ Mul/Add for the output scaling); the description in
// doc_string and metadata_props. Returns the serialised ModelProto.
std::string ExportOnnx(const policy::LoadedPolicy& policy);
// {"format": "softarm-policy-json-1", "observation": [...], "action": [...], "arm": {...},
//  "policy_file": <the PolicyFile as protobuf JSON, proto field names>}.
std::string ExportJson(const policy::LoadedPolicy& policy);

}  // namespace softarm::exporter

#endif  // SOFTARM_LIBS_EXPORT_POLICY_EXPORT_H_
