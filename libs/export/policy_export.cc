#include "libs/export/policy_export.h"

#include <google/protobuf/util/json_util.h>

#include <array>
#include <cstdio>
#include <functional>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "libs/actuation/actuation_params.h"
#include "libs/actuation/actuator.h"
#include "libs/arm/arm_params.h"
#include "libs/env/env_settings.h"
#include "libs/env/observation.h"
#include "libs/export/onnx_subset.pb.h"
#include "libs/util/version.h"

namespace softarm::exporter {
namespace {

std::string Num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.9g", v);
  return buf;
}

// A float literal that reads back as the same float (9 significant digits).
std::string FloatLiteral(float v) {
  char buf[48];
  std::snprintf(buf, sizeof(buf), "%.9ef", static_cast<double>(v));
  return buf;
}

// A double literal that reads back as the same double.
std::string DoubleLiteral(double v) {
  char buf[48];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  std::string out = buf;
  if (out.find_first_of(".eEn") == std::string::npos) out += ".0";
  return out;
}

// The policy's actuation model in C99: libs/actuation/actuator.cc's operations, in the
// same order and in double, with the parameters baked in (MakeChamberModel(), the lag's
// alpha to 17 digits). Only FMA contraction (a -march=native C++ build) separates them:
// the last bits of a double, tests/export.
std::string ActuationC(const env::EnvSettings& env) {
  std::array<actuation::ChamberModel, actuation::kChambers> m;
  for (int k = 0; k < actuation::kChambers; ++k) {
    m[k] = actuation::MakeChamberModel(env.actuation, k, env.arm.initial_length_mm);
  }
  const auto row = [&m](const std::function<std::string(const actuation::ChamberModel&)>& f) {
    std::string out = "{";
    for (int k = 0; k < actuation::kChambers; ++k) out.append(k ? ", " : "").append(f(m[k]));
    return out + "}";
  };
  std::string c =
      "/* The actuation model (libs/actuation/actuator.cc), per chamber: command -> dead time\n"
      " * (fractional: the delayed command is interpolated in the history) -> first-order lag\n"
      " * (lag += alpha (delayed - lag)) -> rate limit -> Prandtl-Ishlinskii plays (radius_i =\n"
      " * hysteresis_mm i / (n + 1), equal weights) -> static map l = r + g x + q x^2 + c x^3,\n"
      " * x = h - r, r = the arm's initial length. The policy's parameters are baked in; the\n"
      " * operations are the C++ model's, in the same order, in double. One state per arm. */\n";
  c += "#define SOFTARM_POLICY_COMMAND_STEP_MM " + DoubleLiteral(env.CommandStepMm()) + "\n";
  c += "#define SOFTARM_POLICY_COMMAND_MIN_MM " + DoubleLiteral(env.arm.min_length_mm) + "\n";
  c += "#define SOFTARM_POLICY_COMMAND_MAX_MM " + DoubleLiteral(env.arm.max_length_mm) + "\n";
  c += "#define SOFTARM_POLICY_ACTUATION_REFERENCE_MM " + DoubleLiteral(env.arm.initial_length_mm) +
       "\n";
  c += "#define SOFTARM_POLICY_ACTUATION_HISTORY " +
       std::to_string(actuation::kMaxDeadTimeSteps + 2) + "\n";
  c += "#define SOFTARM_POLICY_ACTUATION_MAX_PLAYS " +
       std::to_string(actuation::kMaxPlayOperators) + "\n\n";
  c += "/* The hidden state of one arm's six chambers. */\n"
       "typedef struct softarm_policy_actuation_state {\n"
       "  double history[6][SOFTARM_POLICY_ACTUATION_HISTORY]; /* recent commands, newest at "
       "head */\n"
       "  int head[6];\n"
       "  double lag[6];                                   /* lag (and rate limit) output, mm */\n"
       "  double play[6][SOFTARM_POLICY_ACTUATION_MAX_PLAYS]; /* play operator outputs, mm */\n"
       "  double command[6];                               /* the last command, mm */\n"
       "  double direction[6]; /* sign of the last command change: +1, -1, 0 before any */\n"
       "  double length[6];    /* the chamber's length now, mm (the estimate) */\n"
       "} softarm_policy_actuation_state;\n\n";
  c += "static const int softarm_policy_act_whole_[6] = " +
       row([](const auto& x) { return std::to_string(x.history_whole); }) + ";\n";
  c += "static const double softarm_policy_act_frac_[6] = " +
       row([](const auto& x) { return DoubleLiteral(x.history_frac); }) + ";\n";
  c += "static const double softarm_policy_act_alpha_[6] = " +
       row([](const auto& x) { return DoubleLiteral(x.lag_alpha); }) + ";\n";
  c += "static const double softarm_policy_act_rate_[6] = " +
       row([](const auto& x) { return DoubleLiteral(x.rate_limit); }) + ";\n";
  c += "static const int softarm_policy_act_plays_[6] = " +
       row([](const auto& x) { return std::to_string(x.plays); }) + ";\n";
  c += "static const double softarm_policy_act_radius_[6][SOFTARM_POLICY_ACTUATION_MAX_PLAYS] = " +
       row([](const auto& x) {
         std::string r = "{";
         for (int i = 0; i < actuation::kMaxPlayOperators; ++i) {
           r.append(i ? ", " : "").append(DoubleLiteral(x.radius[i]));
         }
         return r + "}";
       }) +
       ";\n";
  c += "static const double softarm_policy_act_gain_[6] = " +
       row([](const auto& x) { return DoubleLiteral(x.gain); }) + ";\n";
  c += "static const double softarm_policy_act_quadratic_[6] = " +
       row([](const auto& x) { return DoubleLiteral(x.quadratic); }) + ";\n";
  c += "static const double softarm_policy_act_cubic_[6] = " +
       row([](const auto& x) { return DoubleLiteral(x.cubic); }) + ";\n";
  c += R"(
static double softarm_policy_act_clamp_(double v, double lo, double hi) {
  return v < lo ? lo : (hi < v ? hi : v);
}

static double softarm_policy_act_map_(int k, double h) {
  const double x = h - SOFTARM_POLICY_ACTUATION_REFERENCE_MM;
  return SOFTARM_POLICY_ACTUATION_REFERENCE_MM +
         x * (softarm_policy_act_gain_[k] +
              x * (softarm_policy_act_quadratic_[k] + x * softarm_policy_act_cubic_[k]));
}

/* The hysteresis output of chamber k: the plays' mean (the lag output without plays). */
static double softarm_policy_act_hysteresis_(const softarm_policy_actuation_state *s, int k) {
  double sum = 0;
  int i;
  if (softarm_policy_act_plays_[k] == 0) return s->lag[k];
  for (i = 0; i < softarm_policy_act_plays_[k]; ++i) sum += s->play[k][i];
  return sum / softarm_policy_act_plays_[k];
}

/* Every chamber at rest holding commands[k] (mm): the history full of it, the lag
 * settled, the plays centred, no direction. Call once before the first step (at the
 * start, the commands are SOFTARM_POLICY_INITIAL_LENGTH_MM). */
static void softarm_policy_actuation_rest(softarm_policy_actuation_state *s,
                                          const double commands[6]) {
  int k, i;
  for (k = 0; k < 6; ++k) {
    const double c = commands[k];
    for (i = 0; i < SOFTARM_POLICY_ACTUATION_HISTORY; ++i) s->history[k][i] = c;
    s->head[k] = 0;
    s->lag[k] = c;
    for (i = 0; i < SOFTARM_POLICY_ACTUATION_MAX_PLAYS; ++i) s->play[k][i] = c;
    s->command[k] = c;
    s->direction[k] = 0.0;
    s->length[k] = softarm_policy_act_map_(k, c);
  }
}

/* One control step with the commands sent (mm); s->length holds the chambers' lengths
 * afterwards (a real chamber also stops at SOFTARM_POLICY_MIN/MAX_LENGTH_MM). */
static void softarm_policy_actuation_step(softarm_policy_actuation_state *s,
                                          const double commands[6]) {
  const int n = SOFTARM_POLICY_ACTUATION_HISTORY;
  int k, i;
  for (k = 0; k < 6; ++k) {
    const double c = commands[k];
    const int whole = softarm_policy_act_whole_[k];
    const double frac = softarm_policy_act_frac_[k];
    const double rate = softarm_policy_act_rate_[k];
    double delayed, change;
    s->head[k] = (s->head[k] + 1) % n;
    s->history[k][s->head[k]] = c;
    if (c != s->command[k]) s->direction[k] = c > s->command[k] ? 1.0 : -1.0;
    s->command[k] = c;
    delayed = s->history[k][(s->head[k] - whole + n) % n];
    if (frac != 0) {
      const double older = s->history[k][(s->head[k] - whole - 1 + 2 * n) % n];
      delayed = (1 - frac) * delayed + frac * older;
    }
    change = softarm_policy_act_alpha_[k] * (delayed - s->lag[k]);
    if (rate > 0) change = softarm_policy_act_clamp_(change, -rate, rate);
    s->lag[k] += change;
    for (i = 0; i < softarm_policy_act_plays_[k]; ++i) {
      const double r = softarm_policy_act_radius_[k][i];
      s->play[k][i] = softarm_policy_act_clamp_(s->play[k][i], s->lag[k] - r, s->lag[k] + r);
    }
    s->length[k] = softarm_policy_act_map_(k, softarm_policy_act_hysteresis_(s, k));
  }
}

/* The action rule: clip each action to [-1, 1] (a non-finite one to 0) into applied[]
 * (the next prev_action), move each command by applied * SOFTARM_POLICY_COMMAND_STEP_MM
 * and clamp it to [SOFTARM_POLICY_COMMAND_MIN_MM, SOFTARM_POLICY_COMMAND_MAX_MM]. Send
 * the commands, then softarm_policy_actuation_step(state, commands). */
static void softarm_policy_apply_action(const float action[6], float applied[6],
                                        double commands[6]) {
  int k;
  for (k = 0; k < 6; ++k) {
    const float a = (action[k] - action[k]) == 0.0f ? action[k] : 0.0f;
    const float lower = -1.0f < a ? a : -1.0f;
    const float clipped = lower < 1.0f ? lower : 1.0f;
    const double moved = commands[k] + clipped * SOFTARM_POLICY_COMMAND_STEP_MM;
    const double above = SOFTARM_POLICY_COMMAND_MIN_MM < moved ? moved
                                                                : SOFTARM_POLICY_COMMAND_MIN_MM;
    commands[k] = above < SOFTARM_POLICY_COMMAND_MAX_MM ? above : SOFTARM_POLICY_COMMAND_MAX_MM;
    applied[k] = clipped;
  }
}

)";
  return c;
}

const char* ActivationName(nn::Activation a) {
  switch (a) {
    case nn::Activation::kRelu:
      return "relu";
    case nn::Activation::kTanh:
      return "tanh";
    case nn::Activation::kIdentity:
      break;
  }
  return "identity";
}

std::string CommentBlock(const std::string& text, const std::string& prefix) {
  std::string out;
  size_t pos = 0;
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    out += prefix + text.substr(pos, end - pos) + "\n";
    pos = end + 1;
  }
  return out;
}

// The description as plain lines (C comments, ONNX doc_string).
std::string DescriptionText(const ObservationDescription& d) {
  std::string t = "Observation (float32[" + std::to_string(d.observation.size()) + "]):\n";
  for (const InterfaceField& f : d.observation) {
    t += "  obs[" + std::to_string(f.index) + "] " + f.name + " = " + f.definition + " (" + f.unit +
         ")\n";
  }
  t += "Action (float32[" + std::to_string(d.action.size()) + "], each in [-1, 1]):\n";
  for (const InterfaceField& f : d.action) {
    t += "  action[" + std::to_string(f.index) + "] " + f.name + ": " + f.definition + "\n";
  }
  t += d.action_rule + "\n";
  t += "Arm the policy was trained on (softarm --config keys):\n";
  for (const auto& [k, v] : d.arm) t += "  " + k + " = " + v + "\n";
  if (!d.actuation_ideal) {
    t += "Actuation the policy was trained on (softarm --config keys):\n";
    for (const auto& [k, v] : d.actuation) t += "  " + k + " = " + v + "\n";
  }
  return t;
}

}  // namespace

ObservationDescription DescribeObservation(const proto::PolicyEnvironment& environment) {
  const env::EnvSettings env = policy::FromProto(environment);
  ObservationDescription d;
  d.error_scale = env.observation.error_scale;
  d.max_increment_mm = env.CommandStepMm();
  d.actuation_ideal = env.actuation.IsIdeal();
  const auto actuation_keys = actuation::ActuationParamsKeys();
  for (const auto& key : actuation_keys.keys()) {
    d.actuation.emplace_back("actuation." + key.name, key.get(env.actuation));
  }
  d.min_length_mm = env.arm.min_length_mm;
  d.max_length_mm = env.arm.max_length_mm;
  d.initial_length_mm = env.arm.initial_length_mm;
  d.velocity_scale = env.observation.velocity_scale;
  d.error_fine_mm = env.observation.error_fine_mm;
  d.blocks = env.observation.blocks;
  const std::string scale = Num(d.error_scale);
  const char* axes[3] = {"x", "y", "z"};
  int index = 0;
  for (env::ObsBlock block : env.observation.blocks) {
    switch (block) {
      case env::ObsBlock::kError:
        for (int k = 0; k < 3; ++k) {
          d.observation.push_back({index++, std::string("err_") + axes[k],
                                   std::string("(target_") + axes[k] + " - tip_" + axes[k] +
                                       ") * " + scale + ", positions in the tracker frame in mm",
                                   "1"});
        }
        break;
      case env::ObsBlock::kPreviousAction:
        for (int k = 0; k < env::kActionDim; ++k) {
          d.observation.push_back({index++, "prev_a" + std::to_string(k + 1),
                                   "the action[" + std::to_string(k) +
                                       "] applied at the previous step, clipped to [-1, 1] (0 at "
                                       "the start)",
                                   "1"});
        }
        break;
      case env::ObsBlock::kLengths:
        for (int k = 0; k < env::kActionDim; ++k) {
          d.observation.push_back({index++, "len_" + std::to_string(k + 1),
                                   "2 * (l_" + std::to_string(k + 1) + " - " +
                                       Num(d.min_length_mm) + ") / (" + Num(d.max_length_mm) +
                                       " - " + Num(d.min_length_mm) +
                                       ") - 1, l = commanded chamber length now (mm)",
                                   "1"});
        }
        break;
      case env::ObsBlock::kTargetVelocity:
        for (int k = 0; k < 3; ++k) {
          d.observation.push_back({index++, std::string("tvel_") + axes[k],
                                   std::string("(target_") + axes[k] + "(t) - target_" + axes[k] +
                                       "(t-1)) * " + Num(d.velocity_scale) +
                                       ", mm per step (0 for a fixed target and at the start)",
                                   "1"});
        }
        break;
      case env::ObsBlock::kErrorFine:
        for (int k = 0; k < 3; ++k) {
          d.observation.push_back({index++, std::string("err_fine_") + axes[k],
                                   std::string("tanh((target_") + axes[k] + " - tip_" + axes[k] +
                                       ") / " + Num(d.error_fine_mm) + "), positions in mm",
                                   "1"});
        }
        break;
      case env::ObsBlock::kChamberEstimate:
        for (int k = 0; k < env::kActionDim; ++k) {
          const std::string c = std::to_string(k + 1);
          d.observation.push_back(
              {index++, "est_" + c,
               "2 * (e_" + c + " - " + Num(d.min_length_mm) + ") / (" + Num(d.max_length_mm) +
                   " - " + Num(d.min_length_mm) + ") - 1, e = chamber length estimated by the " +
                   "actuation model stepped with the commands sent (mm; = l with ideal "
                   "actuation)",
               "1"});
        }
        break;
      case env::ObsBlock::kCommandPending:
        for (int k = 0; k < env::kActionDim; ++k) {
          const std::string c = std::to_string(k + 1);
          d.observation.push_back(
              {index++, "pend_" + c,
               "tanh((l_" + c + " - lag_" + c + ") / " + Num(env::kPendingScaleMm) +
                   "), lag = the model's lag output (mm): what the dead time and the lag have "
                   "yet to deliver (0 with ideal actuation)",
               "1"});
        }
        break;
      case env::ObsBlock::kHysteresisState:
        for (int k = 0; k < env::kActionDim; ++k) {
          const std::string c = std::to_string(k + 1);
          d.observation.push_back(
              {index++, "hyst_" + c,
               "clamp((h_" + c + " - lag_" + c + ") / rmax_" + c +
                   ", -1, 1), h = the model's hysteresis output (the plays' mean), rmax = its "
                   "largest play radius; 0 without hysteresis",
               "1"});
        }
        break;
      case env::ObsBlock::kCommandDirection:
        for (int k = 0; k < env::kActionDim; ++k) {
          const std::string c = std::to_string(k + 1);
          d.observation.push_back(
              {index++, "dir_" + c,
               "sign of the last change of command " + c +
                   ": +1, -1, 0 (0 at rest, before any change, and with ideal actuation)",
               "1"});
        }
        break;
    }
  }
  for (int k = 0; k < env::kActionDim; ++k) {
    d.action.push_back({k, "a" + std::to_string(k + 1),
                        std::string(d.actuation_ideal ? "" : "command ") + "increment of chamber " +
                            std::to_string(k + 1) + " (segment " + std::to_string(k / 3 + 1) +
                            ") in units of " + Num(d.max_increment_mm) + " mm",
                        "1"});
  }
  if (!d.actuation_ideal) {
    d.action_rule =
        "Each step: clip every action to [-1, 1]; command c_i += action[i] * " +
        Num(d.max_increment_mm) + " mm, then clamp c_i to [" + Num(d.min_length_mm) + ", " +
        Num(d.max_length_mm) + "] mm; every c_i starts at " + Num(d.initial_length_mm) +
        " mm (straight arm, the actuation at rest). The chambers follow the commands through "
        "the actuation model below (dead time, first-order lag, rate limit, hysteresis, static "
        "map), each length clamped to the same bounds. Lengths (len_i) are the commands.";
  } else {
    d.action_rule =
        "Each step: clip every action to [-1, 1]; commanded length l_i += action[i] * " +
        Num(d.max_increment_mm) + " mm, then clamp l_i to [" + Num(d.min_length_mm) + ", " +
        Num(d.max_length_mm) + "] mm; every l_i starts at " + Num(d.initial_length_mm) +
        " mm (straight arm). Lengths are the commanded ones.";
  }
  const auto keys = arm::ArmParamsKeys();
  for (const auto& key : keys.keys()) d.arm.emplace_back("arm." + key.name, key.get(env.arm));
  return d;
}

std::string ObservationTable(const ObservationDescription& d) {
  std::string md = "| index | name | definition | unit |\n|---:|---|---|---|\n";
  for (const InterfaceField& f : d.observation) {
    md += "| obs[" + std::to_string(f.index) + "] | " + f.name + " | " + f.definition + " | " +
          f.unit + " |\n";
  }
  return md;
}

std::string ExportC(const policy::LoadedPolicy& policy) {
  const ObservationDescription d = DescribeObservation(policy.file.environment());
  const nn::Mlp& net = policy.actor;
  const env::EnvSettings env = policy::FromProto(policy.file.environment());
  const bool ideal = d.actuation_ideal;
  std::string h;
  h += "/* Generated by `softarm export --format c` (" + std::string(util::Version()) + ", git " +
       std::string(util::GitCommit()) + ").\n";
  h += " * Policy " +
       (policy.file.run_id().empty() ? std::string("(no run id)") : policy.file.run_id()) +
       ", version " + std::to_string(policy.file.policy_version()) + ", " +
       std::to_string(policy.file.updates()) + " updates.\n *\n";
  h += ideal ? " * Dependency-free C99 (needs only <math.h> for tanhf; link with -lm). Usage, once "
               "per\n"
               " * control step:\n"
             : " * Dependency-free C99 (needs only <math.h> for tanhf and tanh; link with -lm). "
               "Usage,\n"
               " * once per control step:\n";
  if (!ideal) {
    h += " *   softarm_policy_observation(target, tip, prev_action, lengths, target_velocity,\n"
         " *                              &state, obs);\n"
         " *   softarm_policy_act(obs, action);\n"
         " *   softarm_policy_apply_action(action, prev_action, commands);\n"
         " *   send commands[] to the arm; softarm_policy_actuation_step(&state, commands);\n"
         " * where lengths[] are the commands sent (as float), state is the actuation model's\n"
         " * state (softarm_policy_actuation_rest(&state, commands) once at the start) and\n"
         " * prev_action starts at zeros: the header keeps the actuation estimate from the\n"
         " * commands it is given.\n *\n";
  } else {
    h += " *   softarm_policy_observation(target, tip, prev_action, lengths, target_velocity, "
         "obs);\n"
         " *   softarm_policy_act(obs, action);\n"
         " *   then apply the action as below and keep it as the next prev_action.\n *\n";
  }
  h += CommentBlock(DescriptionText(d), " * ");
  h += " */\n#ifndef SOFTARM_POLICY_H_\n#define SOFTARM_POLICY_H_\n\n#include <math.h>\n\n";
  h += "#define SOFTARM_POLICY_OBS_DIM " + std::to_string(net.input_size()) + "\n";
  h += "#define SOFTARM_POLICY_ACTION_DIM " + std::to_string(net.output_size()) + "\n";
  h += "#define SOFTARM_POLICY_ERROR_SCALE " + FloatLiteral(static_cast<float>(d.error_scale)) +
       "\n";
  h += "#define SOFTARM_POLICY_VELOCITY_SCALE " + Num(d.velocity_scale) + "\n";
  h += "#define SOFTARM_POLICY_ERROR_FINE_MM " + Num(d.error_fine_mm) + "\n";
  h += "#define SOFTARM_POLICY_MAX_INCREMENT_MM " + Num(d.max_increment_mm) + "\n";
  h += "#define SOFTARM_POLICY_MIN_LENGTH_MM " + Num(d.min_length_mm) + "\n";
  h += "#define SOFTARM_POLICY_MAX_LENGTH_MM " + Num(d.max_length_mm) + "\n";
  h += "#define SOFTARM_POLICY_INITIAL_LENGTH_MM " + Num(d.initial_length_mm) + "\n";
  h += "#define SOFTARM_POLICY_MAX_WIDTH " + std::to_string(net.max_width()) + "\n\n";
  const auto array = [&h](const std::string& name, const float* v, size_t n) {
    // append() rather than "literal" + string: GCC 12 warns falsely (-Wrestrict) on that.
    h.append("static const float ").append(name).append("[").append(std::to_string(n));
    h.append("] = {");
    for (size_t i = 0; i < n; ++i) {
      if (i % 6 == 0) h.append("\n   ");
      h.append(" ").append(FloatLiteral(v[i])).append(i + 1 < n ? "," : "");
    }
    h.append("\n};\n");
  };
  for (int l = 0; l < net.num_layers(); ++l) {
    const nn::LayerLayout& layer = net.layer(l);
    h += "/* layer " + std::to_string(l) + ": " + std::to_string(layer.inputs) + " -> " +
         std::to_string(layer.outputs) + ", " + ActivationName(layer.activation) +
         "; W column-major (W[o + i * outputs]) */\n";
    array("softarm_policy_w" + std::to_string(l), net.weights(l),
          static_cast<size_t>(layer.inputs) * layer.outputs);
    array("softarm_policy_b" + std::to_string(l), net.biases(l), layer.outputs);
  }
  if (net.has_output_scaling()) {
    h += "/* output scaling: action = scale * y + bias */\n";
    array("softarm_policy_out_scale", net.output_scale().data(), net.output_scale().size());
    std::vector<float> bias = net.output_bias();
    bias.resize(net.output_scale().size(), 0.0f);
    array("softarm_policy_out_bias", bias.data(), bias.size());
  }
  if (!ideal) h += "\n" + ActuationC(env);
  std::string builder =
      ideal ? ""
            : "/* With actuation: lengths[] are the commands sent, and the actuation blocks come\n"
              " * from the state (softarm_policy_actuation_step() with those commands). */\n";
  builder +=
      "/* The observation of the layout above. target, tip: tracker frame, mm (the tip measured,\n"
      " * closed loop, or from the model, open loop); prev_action: the previous step's action\n"
      " * (zeros at the start); lengths: the commanded chamber lengths now (mm);\n"
      " * target_velocity: target(t) - target(t-1) in mm (zeros for a fixed target). Inputs\n"
      " * the layout does not use are not read and may be NULL. */\n"
      "static void softarm_policy_observation(const float target[3], const float tip[3],\n"
      "                                       const float prev_action[6], const float "
      "lengths[6],\n";
  builder +=
      ideal
          ? "                                       const float target_velocity[3], float *obs) {\n"
          : "                                       const float target_velocity[3],\n"
            "                                       const softarm_policy_actuation_state *state,\n"
            "                                       float *obs) {\n";
  builder += "  int k;\n";
  int offset = 0;
  for (env::ObsBlock block : d.blocks) {
    const std::string o = std::to_string(offset);
    switch (block) {
      case env::ObsBlock::kError:
        builder += "  for (k = 0; k < 3; ++k) obs[" + o +
                   " + k] = (target[k] - tip[k]) * SOFTARM_POLICY_ERROR_SCALE;\n";
        break;
      case env::ObsBlock::kPreviousAction:
        builder += "  for (k = 0; k < 6; ++k) {\n    const float a = prev_action[k];\n    obs[" +
                   o + " + k] = a > 1.0f ? 1.0f : (a < -1.0f ? -1.0f : a);\n  }\n";
        break;
      case env::ObsBlock::kLengths:
        builder += "  for (k = 0; k < 6; ++k) {\n    obs[" + o +
                   " + k] = (float)(2.0 * (lengths[k] - SOFTARM_POLICY_MIN_LENGTH_MM) /\n"
                   "                     (SOFTARM_POLICY_MAX_LENGTH_MM - "
                   "SOFTARM_POLICY_MIN_LENGTH_MM) - 1.0);\n  }\n";
        break;
      case env::ObsBlock::kTargetVelocity:
        builder += "  for (k = 0; k < 3; ++k) obs[" + o +
                   " + k] = (float)(target_velocity[k] * SOFTARM_POLICY_VELOCITY_SCALE);\n";
        break;
      case env::ObsBlock::kErrorFine:
        builder += "  for (k = 0; k < 3; ++k) obs[" + o +
                   " + k] = tanhf((target[k] - tip[k]) / (float)SOFTARM_POLICY_ERROR_FINE_MM);\n";
        break;
      case env::ObsBlock::kChamberEstimate:
        // As env::BuildObservation(): the model's length, unclamped (lengths when ideal).
        builder += "  for (k = 0; k < 6; ++k) {\n    obs[" + o + " + k] = (float)(2.0 * (" +
                   (ideal ? "lengths[k]" : "state->length[k]") +
                   " - SOFTARM_POLICY_MIN_LENGTH_MM) /\n"
                   "                     (SOFTARM_POLICY_MAX_LENGTH_MM - "
                   "SOFTARM_POLICY_MIN_LENGTH_MM) - 1.0);\n  }\n";
        break;
      case env::ObsBlock::kCommandPending:
        builder += ideal ? "  for (k = 0; k < 6; ++k) obs[" + o + " + k] = 0.0f;\n"
                         : "  for (k = 0; k < 6; ++k) {\n    obs[" + o +
                               " + k] = (float)tanh((state->command[k] - state->lag[k]) / " +
                               DoubleLiteral(env::kPendingScaleMm) + ");\n  }\n";
        break;
      case env::ObsBlock::kHysteresisState:
        builder +=
            ideal
                ? "  for (k = 0; k < 6; ++k) obs[" + o + " + k] = 0.0f;\n"
                : "  for (k = 0; k < 6; ++k) {\n"
                  "    const int plays = softarm_policy_act_plays_[k];\n"
                  "    const double half = plays > 0 ? softarm_policy_act_radius_[k][plays - 1] "
                  ": 0.0;\n"
                  "    obs[" +
                      o +
                      " + k] = half > 0\n"
                      "        ? (float)softarm_policy_act_clamp_(\n"
                      "              (softarm_policy_act_hysteresis_(state, k) - state->lag[k]) / "
                      "half, -1.0, 1.0)\n"
                      "        : 0.0f;\n  }\n";
        break;
      case env::ObsBlock::kCommandDirection:
        builder +=
            ideal ? "  for (k = 0; k < 6; ++k) obs[" + o + " + k] = 0.0f;\n"
                  : "  for (k = 0; k < 6; ++k) obs[" + o + " + k] = (float)state->direction[k];\n";
        break;
    }
    offset += env::BlockSize(block);
  }
  builder +=
      ideal
          ? "  (void)target; (void)tip; (void)prev_action; (void)lengths; "
            "(void)target_velocity;\n}\n\n"
          : "  (void)target; (void)tip; (void)prev_action; (void)lengths; (void)target_velocity;\n"
            "  (void)state;\n}\n\n";
  std::string body =
      R"(
/* y = act(W x + b) for one layer; act 0 identity, 1 relu, 2 tanh. */
static void softarm_policy_dense_(const float *w, const float *b, int inputs, int outputs,
                                  int act, const float *x, float *y) {
  int o, i;
  for (o = 0; o < outputs; ++o) y[o] = b[o];
  for (i = 0; i < inputs; ++i) {
    const float xi = x[i];
    const float *col = w + (long)i * outputs;
    for (o = 0; o < outputs; ++o) y[o] += col[o] * xi;
  }
  if (act == 1) {
    for (o = 0; o < outputs; ++o) y[o] = y[o] > 0.0f ? y[o] : 0.0f;
  } else if (act == 2) {
    for (o = 0; o < outputs; ++o) y[o] = tanhf(y[o]);
  }
}

)" + builder +
      R"(/* The policy: obs[SOFTARM_POLICY_OBS_DIM] -> action[SOFTARM_POLICY_ACTION_DIM], each in
 * [-1, 1] (one unit = SOFTARM_POLICY_MAX_INCREMENT_MM of chamber length). Reentrant; uses
 * 2 * SOFTARM_POLICY_MAX_WIDTH floats of stack. */
static void softarm_policy_act(const float *obs, float *action) {
  float a[SOFTARM_POLICY_MAX_WIDTH], b[SOFTARM_POLICY_MAX_WIDTH];
  const float *in = obs;
  float *out = a;
  int k;
)";
  const auto dense_calls = [&net](bool skip_last_activation) {
    std::string calls;
    for (int l = 0; l < net.num_layers(); ++l) {
      const nn::LayerLayout& layer = net.layer(l);
      int act = layer.activation == nn::Activation::kRelu   ? 1
                : layer.activation == nn::Activation::kTanh ? 2
                                                            : 0;
      if (skip_last_activation && l + 1 == net.num_layers()) act = 0;
      calls += "  softarm_policy_dense_(softarm_policy_w" + std::to_string(l) +
               ", softarm_policy_b" + std::to_string(l) + ", " + std::to_string(layer.inputs) +
               ", " + std::to_string(layer.outputs) + ", " + std::to_string(act) + ", in, out);\n";
      calls += "  in = out;\n  out = (out == a) ? b : a;\n";
    }
    return calls;
  };
  const std::string scale_line =
      net.has_output_scaling() ? "softarm_policy_out_scale[k] * y + softarm_policy_out_bias[k];\n"
                               : "y;\n";
  if (!net.anchored()) {
    h += body + dense_calls(false);
    h.append("  for (k = 0; k < SOFTARM_POLICY_ACTION_DIM; ++k) {\n    const float y = in[k];\n")
        .append("    action[k] = ")
        .append(scale_line)
        .append("  }\n");
    h += "  (void)out;\n}\n\n#endif /* SOFTARM_POLICY_H_ */\n";
    return h;
  }
  // Zero-anchored: the last layer's pre-activation for the observation and for its
  // anchor (obs * keep), then the activation of their difference.
  array("softarm_policy_anchor_keep", net.anchor_keep().data(), net.anchor_keep().size());
  const int last_act = net.layer(net.num_layers() - 1).activation == nn::Activation::kRelu   ? 1
                       : net.layer(net.num_layers() - 1).activation == nn::Activation::kTanh ? 2
                                                                                             : 0;
  std::string anchored = body;
  // The layers become one pass returning the last pre-activation.
  const std::string act_head = "/* The policy: obs[";
  const std::string act_sig = "static void softarm_policy_act(const float *obs, float *action) {";
  const std::size_t head = anchored.find(act_head);
  anchored.replace(head, anchored.find(act_sig) + act_sig.size() - head,
                   "/* One pass of the layers, the last without its activation. */\n"
                   "static void softarm_policy_pre_(const float *obs, float *pre) {");
  anchored += dense_calls(true);
  anchored +=
      "  for (k = 0; k < SOFTARM_POLICY_ACTION_DIM; ++k) pre[k] = in[k];\n  (void)out;\n}\n\n";
  anchored +=
      "/* Zero-anchored: action = scale * act(z(obs) - z(obs * keep)) + bias, so the action is\n"
      " * exactly the bias at rest (no error, no previous action, a still target). */\n"
      "static void softarm_policy_act(const float *obs, float *action) {\n"
      "  float anchor[SOFTARM_POLICY_OBS_DIM], z[SOFTARM_POLICY_ACTION_DIM],\n"
      "      z0[SOFTARM_POLICY_ACTION_DIM];\n"
      "  int k;\n"
      "  for (k = 0; k < SOFTARM_POLICY_OBS_DIM; ++k) anchor[k] = obs[k] * "
      "softarm_policy_anchor_keep[k];\n"
      "  softarm_policy_pre_(obs, z);\n"
      "  softarm_policy_pre_(anchor, z0);\n"
      "  for (k = 0; k < SOFTARM_POLICY_ACTION_DIM; ++k) {\n"
      "    float y = z[k] - z0[k];\n";
  if (last_act == 1) anchored += "    y = y > 0.0f ? y : 0.0f;\n";
  if (last_act == 2) anchored += "    y = tanhf(y);\n";
  anchored.append("    action[k] = ")
      .append(scale_line)
      .append("  }\n}\n\n#endif /* SOFTARM_POLICY_H_ */\n");
  h += anchored;
  return h;
}

std::string ExportOnnx(const policy::LoadedPolicy& policy) {
  const ObservationDescription d = DescribeObservation(policy.file.environment());
  const nn::Mlp& net = policy.actor;
  onnx::ModelProto model;
  model.set_ir_version(7);  // the IR of opset 13
  onnx::OperatorSetIdProto* opset = model.add_opset_import();
  opset->set_domain("");
  opset->set_version(13);
  model.set_producer_name("softarm");
  model.set_producer_version(std::string(util::Version()));
  model.set_model_version(static_cast<std::int64_t>(policy.file.policy_version()));
  model.set_doc_string(DescriptionText(d));
  const auto meta = [&model](const std::string& k, const std::string& v) {
    onnx::StringStringEntryProto* e = model.add_metadata_props();
    e->set_key(k);
    e->set_value(v);
  };
  meta("softarm.run_id", policy.file.run_id());
  meta("softarm.policy_version", std::to_string(policy.file.policy_version()));
  meta("softarm.observation.error_scale", Num(d.error_scale));
  meta("softarm.observation.layout", env::FormatObservationBlocks(d.blocks));
  meta("softarm.observation.velocity_scale", Num(d.velocity_scale));
  meta("softarm.observation.error_fine_mm", Num(d.error_fine_mm));
  for (const InterfaceField& f : d.observation) {
    meta("softarm.observation." + std::to_string(f.index), f.name + " = " + f.definition);
  }
  meta("softarm.action.max_increment_mm", Num(d.max_increment_mm));
  meta("softarm.action.rule", d.action_rule);
  for (const auto& [k, v] : d.arm) meta("softarm." + k, v);
  if (!d.actuation_ideal) {
    for (const auto& [k, v] : d.actuation) meta("softarm." + k, v);
  }

  onnx::GraphProto* g = model.mutable_graph();
  g->set_name("softarm_actor");
  const auto value_info = [](onnx::ValueInfoProto* vi, const std::string& name, int width,
                             const std::string& doc) {
    vi->set_name(name);
    vi->set_doc_string(doc);
    onnx::TypeProto::Tensor* t = vi->mutable_type()->mutable_tensor_type();
    t->set_elem_type(onnx::TensorProto::FLOAT);
    t->mutable_shape()->add_dim()->set_dim_param("batch");
    t->mutable_shape()->add_dim()->set_dim_value(width);
  };
  value_info(g->add_input(), "observation", net.input_size(),
             "one row per arm, the layout in the model's doc_string");
  value_info(g->add_output(), "action", net.output_size(), "increments in [-1, 1]");
  const auto tensor = [g](const std::string& name, std::vector<std::int64_t> dims, const float* v,
                          size_t n) {
    onnx::TensorProto* t = g->add_initializer();
    t->set_name(name);
    t->set_data_type(onnx::TensorProto::FLOAT);
    for (std::int64_t dim : dims) t->add_dims(dim);
    t->mutable_float_data()->Add(v, v + n);
  };
  const auto node = [g](const std::string& op, std::vector<std::string> in,
                        const std::string& out) {
    onnx::NodeProto* n = g->add_node();
    n->set_op_type(op);
    n->set_name(out);
    for (auto& i : in) n->add_input(i);
    n->add_output(out);
    return n;
  };
  const int last = net.num_layers() - 1;
  for (int l = 0; l <= last; ++l) {
    const nn::LayerLayout& layer = net.layer(l);
    // The network's column-major outputs x inputs matrix is row-major inputs x outputs:
    // Gemm(x, W) with W of shape [inputs, outputs] needs no transpose.
    tensor("w" + std::to_string(l), {layer.inputs, layer.outputs}, net.weights(l),
           static_cast<size_t>(layer.inputs) * layer.outputs);
    tensor("b" + std::to_string(l), {layer.outputs}, net.biases(l), layer.outputs);
  }
  // The layers on input `x`, node names suffixed; the last layer's activation only when
  // `activate_last`. Returns the output's name (`final_name` when it is the action).
  const auto chain = [&](std::string x, const std::string& suffix, bool activate_last,
                         const std::string& final_name) {
    for (int l = 0; l <= last; ++l) {
      const nn::LayerLayout& layer = net.layer(l);
      const bool final_output = l == last && !final_name.empty();
      const bool activated =
          layer.activation != nn::Activation::kIdentity && (l < last || activate_last);
      // append(), not "literal" + string: GCC 12 warns falsely (-Wrestrict) on that.
      const std::string z = (final_output && !activated)
                                ? final_name
                                : std::string("z").append(std::to_string(l)).append(suffix);
      node("Gemm",
           {x, std::string("w").append(std::to_string(l)),
            std::string("b").append(std::to_string(l))},
           z);
      x = z;
      if (activated) {
        const std::string y =
            final_output ? final_name : std::string("h").append(std::to_string(l)).append(suffix);
        node(layer.activation == nn::Activation::kRelu ? "Relu" : "Tanh", {x}, y);
        x = y;
      }
    }
    return x;
  };
  std::string x;
  if (!net.anchored()) {
    x = chain("observation", "", true, net.has_output_scaling() ? "" : "action");
  } else {
    // Zero-anchored: act(z(obs) - z(obs * keep)), the two passes sharing the weights.
    tensor("anchor_keep", {net.input_size()}, net.anchor_keep().data(), net.anchor_keep().size());
    node("Mul", {"observation", "anchor_keep"}, "anchor");
    const std::string z = chain("observation", "", false, "");
    const std::string z0 = chain("anchor", "_anchor", false, "");
    const nn::Activation act = net.layer(last).activation;
    const bool final_output = !net.has_output_scaling() && act == nn::Activation::kIdentity;
    node("Sub", {z, z0}, final_output ? "action" : "anchored");
    x = final_output ? "action" : "anchored";
    if (act != nn::Activation::kIdentity) {
      const std::string y = net.has_output_scaling() ? "anchored_act" : "action";
      node(act == nn::Activation::kRelu ? "Relu" : "Tanh", {x}, y);
      x = y;
    }
  }
  if (net.has_output_scaling()) {
    std::vector<float> bias = net.output_bias();
    bias.resize(net.output_scale().size(), 0.0f);
    tensor("out_scale", {static_cast<std::int64_t>(net.output_scale().size())},
           net.output_scale().data(), net.output_scale().size());
    tensor("out_bias", {static_cast<std::int64_t>(bias.size())}, bias.data(), bias.size());
    node("Mul", {x, "out_scale"}, "scaled");
    node("Add", {"scaled", "out_bias"}, "action");
  }
  std::string bytes;
  if (!model.SerializeToString(&bytes)) throw std::runtime_error("cannot serialise the ONNX model");
  return bytes;
}

std::string ExportJson(const policy::LoadedPolicy& policy) {
  const ObservationDescription d = DescribeObservation(policy.file.environment());
  std::string file_json;
  google::protobuf::util::JsonPrintOptions options;
  options.preserve_proto_field_names = true;
  if (!google::protobuf::util::MessageToJsonString(policy.file, &file_json, options).ok()) {
    throw std::runtime_error("cannot write the policy file as JSON");
  }
  nlohmann::ordered_json j;
  j["format"] = "softarm-policy-json-1";
  const auto fields = [](const std::vector<InterfaceField>& v) {
    nlohmann::ordered_json a = nlohmann::ordered_json::array();
    for (const InterfaceField& f : v) {
      a.push_back(
          {{"index", f.index}, {"name", f.name}, {"definition", f.definition}, {"unit", f.unit}});
    }
    return a;
  };
  j["observation"] = fields(d.observation);
  j["action"] = fields(d.action);
  j["action_rule"] = d.action_rule;
  j["error_scale"] = d.error_scale;
  j["observation_layout"] = env::FormatObservationBlocks(d.blocks);
  j["velocity_scale"] = d.velocity_scale;
  j["error_fine_mm"] = d.error_fine_mm;
  j["max_increment_mm"] = d.max_increment_mm;
  // The network in policy_file.actor is zero-anchored (anchor_keep; see the C header).
  j["actor_anchored"] = policy.actor.anchored();
  nlohmann::ordered_json arm = nlohmann::ordered_json::object();
  for (const auto& [k, v] : d.arm) arm[k] = v;
  j["arm"] = arm;
  // The actuation the policy was trained on (ideal: commands are lengths, at once).
  j["actuation_ideal"] = d.actuation_ideal;
  nlohmann::ordered_json act = nlohmann::ordered_json::object();
  for (const auto& [k, v] : d.actuation) act[k] = v;
  j["actuation"] = act;
  j["policy_file"] = nlohmann::ordered_json::parse(file_json);
  return j.dump(1) + "\n";
}

}  // namespace softarm::exporter
