// `softarm calibrate`: fits the arm model to measured poses (default), plans poses that
// identify its parameters (--plan N), scores a model on other measurements (--check),
// or evaluates controllers open loop on a measured "plant" arm (--evaluate). With a log
// of commands at the control step (a `step` column; --dynamic --plan SECONDS plans one)
// the fit identifies the actuation (libs/calib identification.h) with the geometry. See
// docs/calibration.md. Bad input exits 2 naming the line and column; nothing is written
// on failure, and what is written is written atomically.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "libs/actuation/actuator.h"
#include "libs/calib/calibration.h"
#include "libs/calib/identification.h"
#include "libs/config/loader.h"
#include "libs/eval/evaluation.h"
#include "libs/policy/policy_controller.h"
#include "libs/policy/policy_file.h"
#include "libs/util/atomic_file.h"
#include "services/cli/arm_options.h"
#include "services/cli/calibrate_rig.h"
#include "services/cli/commands.h"
#include "services/cli/rig_session.h"

namespace softarm::cli {
namespace {

struct CalibrateOptions {
  std::string measurements;
  std::string out;
  int plan = 0;
  bool check = false;
  bool evaluate = false;
  bool simulate = false;
  bool dynamic = false;
  bool with_lengths = false;
  bool rig = false;
  RigCalibrationSettings rig_settings;
  double rig_timeout_s = 2.0;
  std::string poses;
  int random = 0;
  std::string plant;
  std::string policy;
  int candidates = 4000;
  std::uint64_t seed = 1;
  int max_iterations = 100;
  double noise_mm = 0.2;
  int heldout = 20;
  std::unique_ptr<ArmOptions> arm;
};

std::string Fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), format, v);
  return buf;
}

std::string ReadInput(const std::string& option, const std::string& path) {
  const util::Result<std::string> text = util::ReadFile(path);
  if (!text.ok()) throw calib::InputError(option + ": " + text.error().message());
  return *text;
}

void Write(const std::string& path, const std::string& text) {
  const util::Status written = util::WriteFileAtomically(path, text);
  if (!written.ok()) throw std::runtime_error("--out: " + written.error().message());
}

// An arm and its actuation, from a file of arm.* and actuation.* keys (what `calibrate
// --out` writes); no actuation.* key is the ideal actuation.
struct ArmFile {
  arm::ArmParams arm;
  actuation::ActuationParams actuation;
};

ArmFile ReadArmFile(const std::string& path) {
  const std::vector<config::Assignment> all = config::ReadConfigFile(path);
  std::vector<config::Assignment> arm_values, actuation_values;
  for (config::Assignment a : all) {
    if (a.key.rfind("arm.", 0) == 0) {
      a.key = a.key.substr(4);
      arm_values.push_back(a);
    } else if (a.key.rfind("actuation.", 0) == 0) {
      a.key = a.key.substr(10);
      actuation_values.push_back(a);
    } else {
      throw config::ConfigError(
          a.origin + ": only arm.* and actuation.* keys belong in an arm file, got " + a.key);
    }
  }
  ArmFile file;
  const auto arm_keys = arm::ArmParamsKeys();
  config::Apply(arm_keys, arm_values, file.arm);
  config::Validate(arm_keys, file.arm);
  const auto actuation_keys = actuation::ActuationParamsKeys();
  config::Apply(actuation_keys, actuation_values, file.actuation);
  if (auto problem = file.actuation.Validate()) throw config::ConfigError(path + ": " + *problem);
  for (int k = 0; k < actuation::kChambers; ++k) {
    if (auto where = actuation::MapNotRisingAt(file.actuation, k, file.arm.initial_length_mm,
                                               file.arm.min_length_mm, file.arm.max_length_mm)) {
      throw config::ConfigError(path +
                                ": actuation.map_gain, actuation.map_quadratic_per_mm: "
                                "chamber " +
                                std::to_string(k + 1) + "'s static map does not rise at " +
                                config::FormatDouble(*where) + " mm");
    }
  }
  return file;
}

std::string ResidualLine(const calib::Residuals& r) {
  return "residual_rms_mm=" + Fmt("%.4f", r.rms_mm) +
         " residual_mean_mm=" + Fmt("%.4f", r.mean_mm) +
         " residual_worst_mm=" + Fmt("%.4f", r.worst_mm) + " (line " +
         std::to_string(r.worst_line) + ")";
}

int RunDynamicFit(const CalibrateOptions& o, const std::string& text,
                  const services::RunConfig& config) {
  const arm::ArmParams& start = config.trainer.env.arm;
  const actuation::ActuationParams& start_act = config.trainer.env.actuation;
  const calib::DynamicLog log = calib::ParseDynamicLog(text, o.measurements, start);
  calib::IdentifySettings settings;
  settings.max_iterations = o.max_iterations;
  const auto t0 = std::chrono::steady_clock::now();
  const calib::IdentifyResult fit = calib::Identify(log, start, start_act, settings);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::string report =
      "fit (dynamic): " + std::to_string(log.rows.size()) + " rows (" +
      Fmt("%.1f", log.rows.size() * calib::kControlStepSeconds) +
      " s of arm time; fitted from row " + std::to_string(fit.first_fitted_row + 1) +
      ", after the return to a " + "known state), " + std::to_string(fit.holds) + " hold points" +
      (log.has_lengths ? ", measured lengths l1..l6" : ", tip only") + ", " +
      std::to_string(fit.fitted_count) + " parameters fitted, " + std::to_string(fit.iterations) +
      " iterations, " + Fmt("%.2f", seconds) + " s\n";
  char line[200];
  std::snprintf(line, sizeof(line), "%-34s %10s %10s %10s %10s  %s\n", "parameter", "start",
                "initial", "fitted", "std_error", "unit");
  report += line;
  const auto nominal = calib::DynamicParamVector(start, start_act);
  for (int p = 0; p < calib::kNumDynamicParams; ++p) {
    if (fit.fitted[p]) {
      std::snprintf(line, sizeof(line), "%-34s %10.6g %10.6g %10.6g %10.3g  %s\n",
                    calib::DynamicParamName(p).c_str(), nominal[p], fit.initial[p], fit.value[p],
                    fit.standard_error[p], calib::DynamicParamUnit(p));
    } else {
      std::snprintf(line, sizeof(line), "%-34s %10.6g %10s %10.6g %10s  %s\n",
                    calib::DynamicParamName(p).c_str(), nominal[p], "-", fit.value[p], "not fitted",
                    calib::DynamicParamUnit(p));
    }
    report += line;
  }
  report += ResidualLine(fit.residuals) + "\n";
  if (log.has_lengths) report += "length_residual_rms_mm=" + Fmt("%.4f", fit.length_rms_mm) + "\n";
  report += "sigma_mm=" + Fmt("%.4f", fit.sigma_mm) +
            " (per coordinate) rank=" + std::to_string(fit.rank) + "/" +
            std::to_string(fit.fitted_count) + " condition=" + Fmt("%.1f", fit.condition) + "\n";
  for (const std::string& w : fit.warnings) report += "warning: " + w + "\n";
  std::string comment = "Fitted by `softarm calibrate` from " + o.measurements + " (" +
                        std::to_string(log.rows.size()) +
                        " rows, dynamic): " + ResidualLine(fit.residuals) + "\nstandard errors:";
  for (int p = 0; p < calib::kNumDynamicParams; ++p) {
    if (!fit.fitted[p]) continue;
    comment += "\n  " + calib::DynamicParamName(p) + " +- " + Fmt("%.4g", fit.standard_error[p]) +
               " " + calib::DynamicParamUnit(p);
  }
  for (const std::string& w : fit.warnings) comment += "\nwarning: " + w;
  comment += "\nUse with: softarm train|play|calibrate --check --config " + o.out;
  Write(o.out, calib::DynamicConfigText(fit.arm, fit.actuation, comment));
  std::cout << report << "wrote " << o.out << "\n";
  return kExitOk;
}

int RunFit(const CalibrateOptions& o, const services::RunConfig& config) {
  const arm::ArmParams& start = config.trainer.env.arm;
  if (o.measurements.empty()) throw calib::InputError("--measurements FILE is required to fit");
  if (o.out.empty()) throw calib::InputError("--out FILE (the fitted arm.conf) is required");
  const std::string text = ReadInput("--measurements", o.measurements);
  if (calib::IsDynamicCsv(text)) return RunDynamicFit(o, text, config);
  const auto m = calib::ParseMeasurements(text, o.measurements, start);
  calib::FitSettings fs;
  fs.max_iterations = o.max_iterations;
  const calib::FitResult fit = calib::Fit(m, start, fs);
  const auto nominal = calib::ParamVector(start);
  std::string report = "fit: " + std::to_string(m.size()) + " measurements, " +
                       std::to_string(calib::kNumParams) + " parameters, " +
                       std::to_string(fit.iterations) + " iterations\n";
  char line[160];
  std::snprintf(line, sizeof(line), "%-28s %10s %10s %10s  %s\n", "parameter", "start", "fitted",
                "std_error", "unit");
  report += line;
  for (int p = 0; p < calib::kNumParams; ++p) {
    std::snprintf(line, sizeof(line), "%-28s %10.4f %10.4f %10.4f  %s\n",
                  calib::ParamName(p).c_str(), nominal[p], fit.value[p], fit.standard_error[p],
                  calib::ParamUnit(p));
    report += line;
  }
  report += ResidualLine(fit.residuals) + "\n";
  report += "sigma_mm=" + Fmt("%.4f", fit.sigma_mm) +
            " (per coordinate) rank=" + std::to_string(fit.rank) + "/" +
            std::to_string(calib::kNumParams) + " condition=" + Fmt("%.1f", fit.condition) + "\n";
  for (const std::string& w : fit.warnings) report += "warning: " + w + "\n";
  std::string comment = "Fitted by `softarm calibrate` from " + o.measurements + " (" +
                        std::to_string(m.size()) + " poses): " + ResidualLine(fit.residuals) +
                        "\nstandard errors:";
  for (int p = 0; p < calib::kNumParams; ++p) {
    comment += "\n  " + calib::ParamName(p) + " +- " + Fmt("%.4g", fit.standard_error[p]) + " " +
               calib::ParamUnit(p);
  }
  for (const std::string& w : fit.warnings) comment += "\nwarning: " + w;
  comment += "\nUse with: softarm train|play|fk|calibrate --check --config " + o.out;
  Write(o.out, calib::ArmConfigText(fit.arm, comment));
  std::cout << report << "wrote " << o.out << "\n";
  return kExitOk;
}

int RunDynamicPlan(const CalibrateOptions& o, const arm::ArmParams& arm) {
  const calib::ExcitationPlan plan = calib::PlanExcitation(arm, o.plan, o.seed);
  Write(o.out, calib::FormatPlanCsv(plan.commands));
  std::cout << "plan (dynamic): " << plan.commands.size() << " control steps ("
            << Fmt("%.1f", plan.commands.size() * calib::kControlStepSeconds)
            << " s of arm time at 10 ms, seed " << o.seed << "), " << plan.holds
            << " holds, largest step input " << Fmt("%.2f", plan.largest_jump_mm)
            << " mm, ramps <= " << Fmt("%.2f", plan.largest_ramp_mm_per_step)
            << " mm/step, commands in [" << config::FormatDouble(arm.min_length_mm) << ", "
            << config::FormatDouble(arm.max_length_mm) << "] mm\n"
            << "Send c1..c6 at each step, log the tip after it, and save " << calib::kPlanHeader
            << ",x,y,z rows (optionally ,l1..l6) for `softarm calibrate --measurements`.\nwrote "
            << o.out << "\n";
  return kExitOk;
}

int RunPlan(const CalibrateOptions& o, const arm::ArmParams& arm) {
  if (o.out.empty()) throw calib::InputError("--out FILE (the planned poses CSV) is required");
  if (o.dynamic) return RunDynamicPlan(o, arm);
  calib::PlanSettings ps;
  ps.poses = o.plan;
  ps.candidates = o.candidates;
  ps.seed = o.seed;
  const calib::Plan plan = calib::PlanPoses(arm, ps, o.noise_mm);
  Write(o.out, calib::FormatPlan(plan));
  std::cout << "plan: " << plan.poses.size() << " poses (greedy D-optimal over " << o.candidates
            << " random candidates, seed " << o.seed << "), log_det=" << Fmt("%.2f", plan.log_det)
            << "\nexpected standard errors at " << o.noise_mm << " mm RMS measurement noise:\n";
  for (int p = 0; p < calib::kNumParams; ++p) {
    std::cout << "  " << calib::ParamName(p) << " " << Fmt("%.4f", plan.expected_standard_error[p])
              << " " << calib::ParamUnit(p) << "\n";
  }
  std::cout << "Command each pose, measure the tip, and save " << calib::kMeasurementHeader
            << " rows for `softarm calibrate --measurements`.\nwrote " << o.out << "\n";
  return kExitOk;
}

// Residuals of the --config arm and actuation on a dynamic log: the commands simulated
// from rest at the first one, compared with the measured tip at every row.
int RunDynamicCheck(const CalibrateOptions& o, const std::string& text,
                    const services::RunConfig& config) {
  const arm::ArmParams& arm = config.trainer.env.arm;
  const calib::DynamicLog log = calib::ParseDynamicLog(text, o.measurements, arm);
  if (!log.has_position) throw calib::InputError(o.measurements + ": no x,y,z columns");
  if (log.rows.empty()) throw calib::InputError(o.measurements + ": no rows");
  std::vector<arm::Lengths> commands;
  for (const calib::DynamicRow& r : log.rows) commands.push_back(r.command);
  const calib::DynamicLog model =
      calib::SimulateDynamic(arm, config.trainer.env.actuation, commands, 0, 0);
  calib::Residuals r;
  double sum2 = 0;
  std::string csv = "line,residual_mm\n";
  for (size_t t = 0; t < log.rows.size(); ++t) {
    const double e = (log.rows[t].position - model.rows[t].position).norm();
    sum2 += e * e;
    r.mean_mm += e;
    if (e >= r.worst_mm) {
      r.worst_mm = e;
      r.worst_line = log.rows[t].line;
    }
    csv += std::to_string(log.rows[t].line) + "," + Fmt("%.4f", e) + "\n";
  }
  r.rms_mm = std::sqrt(sum2 / log.rows.size());
  r.mean_mm /= log.rows.size();
  if (!o.out.empty()) Write(o.out, csv);
  std::cout << "check (dynamic): " << log.rows.size() << " rows, " << ResidualLine(r) << "\n";
  return kExitOk;
}

int RunCheck(const CalibrateOptions& o, const services::RunConfig& config) {
  const arm::ArmParams& arm = config.trainer.env.arm;
  if (o.measurements.empty()) throw calib::InputError("--check needs --measurements FILE");
  const std::string text = ReadInput("--measurements", o.measurements);
  if (calib::IsDynamicCsv(text)) return RunDynamicCheck(o, text, config);
  const auto m = calib::ParseMeasurements(text, o.measurements, arm);
  if (m.empty()) throw calib::InputError(o.measurements + ": no measurements");
  const calib::Residuals r = calib::CheckModel(arm::PccModel(arm), m);
  std::string csv = "line,residual_mm\n";
  for (size_t i = 0; i < m.size(); ++i) {
    csv += std::to_string(m[i].line) + "," + Fmt("%.4f", r.per_measurement_mm[i]) + "\n";
  }
  if (!o.out.empty()) Write(o.out, csv);
  std::cout << "check: " << m.size() << " measurements, " << ResidualLine(r) << "\n";
  return kExitOk;
}

std::string Summary(const eval::EvalReport& r) {
  return "position_success=" + Fmt("%.3f", r.position_success_rate) +
         " steady_state_mean_mm=" + Fmt("%.3f", r.steady_state_mean_mm) +
         " steady_state_max_mm=" + Fmt("%.3f", r.steady_state_max_mm) +
         " tracking_mean_mm=" + Fmt("%.3f", r.tracking_mean_mm) +
         " tracking_max_mm=" + Fmt("%.3f", r.tracking_max_mm);
}

int RunEvaluate(const CalibrateOptions& o, const services::RunConfig& config) {
  if (o.plant.empty()) throw calib::InputError("--evaluate needs --plant ARM.conf (the true arm)");
  const ArmFile plant_file = ReadArmFile(o.plant);
  const arm::ArmParams& plant = plant_file.arm;
  env::EnvSettings env;
  env.arm = config.trainer.env.arm;
  env.actuation = config.trainer.env.actuation;
  std::optional<policy::LoadedPolicy> policy;
  if (!o.policy.empty()) {
    util::Result<policy::LoadedPolicy> loaded = policy::LoadPolicyFile(o.policy);
    if (!loaded.ok()) throw std::runtime_error("--policy: " + loaded.error().message());
    policy = std::move(loaded).value();
    // The policy is drawn on its own arm; a --config arm must be that one.
    if (const std::optional<std::string> conflict =
            o.arm->PolicyArmConflict(config, policy->env.arm)) {
      throw calib::InputError(*conflict);
    }
    env = policy->env;
  }
  eval::EvalSettings es;
  es.heldout_count = o.heldout;
  es.include_curves = false;
  es.keep_traces = false;
  // Held targets in sequence (each approached from where the last one left the arm, so
  // from different directions: what hysteresis cares about) and the paper's lines at
  // 0.5 mm/step.
  es.sequence_count = 3;
  es.sequence_length = 4;
  es.sequence_hold_steps = 100;
  es.tracking_speed_mm_per_step = 0.5;
  es.plant_arm = plant;
  es.plant_actuation = plant_file.actuation;
  es.plant_feedback = false;
  std::cout << "evaluate: open loop on the plant " << o.plant << " (its geometry and actuation), "
            << "the paper's 2 targets, " << o.heldout
            << " held-out targets, 3 sequences of 4 held targets and the paper's lines at "
               "0.5 mm/step, drawn on the "
            << (policy ? "policy's" : "configured") << " arm\n";
  if (policy) {
    std::cout << "policy " << o.policy << ": "
              << Summary(eval::Evaluate(env, es, policy::PolicyController(policy->actor))) << "\n";
  }
  std::cout << "ik_baseline on the " << (policy ? "policy's" : "configured") << " model: "
            << Summary(eval::Evaluate(
                   env, es,
                   eval::IkBaselineController(arm::PccModel(env.arm), env.max_increment_mm)))
            << "\n";
  if (!env.actuation.IsIdeal()) {
    std::cout << "compensator on the " << (policy ? "policy's" : "configured")
              << " model: " << Summary(eval::Evaluate(env, es, eval::CompensatorController()))
              << "\n";
  }
  return kExitOk;
}

int RunSimulate(const CalibrateOptions& o, const arm::ArmParams& config_arm) {
  if (o.plant.empty()) throw calib::InputError("--simulate needs --plant ARM.conf (the true arm)");
  if (o.out.empty()) throw calib::InputError("--simulate needs --out FILE.csv");
  if (o.poses.empty() == (o.random == 0)) {
    throw calib::InputError("--simulate needs one of --poses FILE.csv or --random N");
  }
  const ArmFile plant = ReadArmFile(o.plant);
  std::vector<arm::Lengths> poses;
  if (!o.poses.empty()) {
    const std::string text = ReadInput("--poses", o.poses);
    if (calib::IsDynamicCsv(text)) {
      // A dynamic plan: the commands run through the plant's actuation step by step.
      const calib::DynamicLog plan = calib::ParseDynamicLog(text, o.poses, config_arm);
      std::vector<arm::Lengths> commands;
      for (const calib::DynamicRow& r : plan.rows) commands.push_back(r.command);
      const calib::DynamicLog log = calib::SimulateDynamic(plant.arm, plant.actuation, commands,
                                                           o.noise_mm, o.seed, o.with_lengths);
      Write(o.out, "# synthetic: " + o.plant + " (geometry and actuation) answering " + o.poses +
                       ", plus " + Fmt("%g", o.noise_mm) + " mm RMS tracker noise (seed " +
                       std::to_string(o.seed) + ")\n" + calib::FormatDynamicLog(log));
      std::cout << "simulate (dynamic): " << log.rows.size() << " control steps of " << o.plant
                << "\nwrote " << o.out << "\n";
      return kExitOk;
    }
    poses = calib::ParsePoses(text, o.poses, config_arm);
  } else {
    poses = calib::RandomPoses(config_arm, o.random, o.seed);
  }
  // Each pose held until the arm is at rest: the chambers at the static map of the
  // command (hysteresis centred, as from no particular direction).
  std::vector<arm::Lengths> rest = poses;
  if (!plant.actuation.IsIdeal()) {
    actuation::ArmActuator actuator(plant.actuation, plant.arm.initial_length_mm,
                                    plant.arm.min_length_mm, plant.arm.max_length_mm);
    for (arm::Lengths& l : rest) {
      for (int k = 0; k < 6; ++k) l[k] = actuator.chamber(k).Map(l[k]);
    }
  }
  auto m = calib::Simulate(plant.arm, rest, o.noise_mm, o.seed);
  for (size_t i = 0; i < m.size(); ++i) m[i].lengths = poses[i];
  Write(o.out, "# synthetic: the tips of " + o.plant + " plus " + Fmt("%g", o.noise_mm) +
                   " mm RMS noise (seed " + std::to_string(o.seed) + ")\n" +
                   calib::FormatMeasurements(m));
  std::cout << "simulate: " << m.size() << " measurements of " << o.plant << "\nwrote " << o.out
            << "\n";
  return kExitOk;
}

// --rig: the plan's measurements taken through the run's rig (calibrate_rig.h), then
// the fit of `--measurements LOG` on them.
int RunWithRig(CalibrateOptions& o, const services::RunConfig& config) {
  if (util::Status run = CheckRunIdGiven(o.arm->options()); !run.ok()) {
    throw calib::InputError(run.error().message());
  }
  if (o.plan == 0) throw calib::InputError("--rig needs --plan N (poses; with --dynamic: SECONDS)");
  if (o.out.empty()) throw calib::InputError("--rig needs --out FILE (the fitted arm.conf)");
  if (o.check || o.evaluate || o.simulate || !o.measurements.empty()) {
    throw calib::InputError(
        "--rig takes its measurements from the rig: not with --measurements, --check, "
        "--evaluate or --simulate");
  }
  RigCalibrationSettings settings = o.rig_settings;
  settings.dynamic = o.dynamic;
  settings.plan = o.plan;
  settings.seed = o.seed;
  settings.candidates = o.candidates;
  settings.noise_mm = o.noise_mm;
  settings.timeout = TimeoutOf(o.rig_timeout_s);
  settings.out = o.out;
  const util::Result<std::string> log = RecordThroughRig(config, config.trainer.env.arm, settings);
  if (!log.ok()) {
    std::cerr << "softarm calibrate --rig: " << log.error().message() << "\n";
    return log.error().exit_code();
  }
  std::cout << "wrote " << *log << "\n";
  o.measurements = *log;
  return RunFit(o, config);
}

int Run(CalibrateOptions& o) {
  const std::optional<services::RunConfig> config = o.arm->Load("calibrate");
  if (!config) return kExitUsage;
  const arm::ArmParams& arm = config->trainer.env.arm;
  const int modes = (o.plan > 0) + o.check + o.evaluate + o.simulate;
  try {
    if (modes > 1) {
      throw calib::InputError("--plan, --check, --evaluate and --simulate exclude each other");
    }
    if (o.dynamic && o.plan == 0) {
      throw calib::InputError(
          "--dynamic goes with --plan SECONDS (a log with a step column is "
          "recognised by its header everywhere else)");
    }
    if (o.rig) return RunWithRig(o, *config);
    if (o.simulate) return RunSimulate(o, arm);
    if (o.plan > 0) return RunPlan(o, arm);
    if (o.check) return RunCheck(o, *config);
    if (o.evaluate) return RunEvaluate(o, *config);
    return RunFit(o, *config);
  } catch (const calib::InputError& e) {
    std::cerr << "softarm calibrate: " << e.what() << "\n";
    return kExitUsage;
  } catch (const config::ConfigError& e) {
    std::cerr << "softarm calibrate: " << e.what() << "\n";
    return kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "softarm calibrate: " << e.what() << "\n";
    return kExitFailure;
  }
}

constexpr const char* kDescription =
    "Fits the arm model (chamber distance per segment, connector, a length offset per\n"
    "chamber, the tracker frame's translation and rotation) to measured poses by\n"
    "Levenberg-Marquardt on the model's exact Jacobian, prints the fitted values with\n"
    "standard errors, the residual RMS and worst residual and a warning naming any\n"
    "parameter the poses cannot identify, and writes the fitted arm as arm.* keys that\n"
    "train, play, fk, ik and the services accept as --config FILE.\n\n"
    "  softarm calibrate --measurements M.csv --out arm.conf      fit\n"
    "  softarm calibrate --plan 30 --out poses.csv                plan poses to measure\n"
    "  softarm calibrate --check --measurements M2.csv --config arm.conf\n"
    "  softarm calibrate --evaluate --plant true.conf [--policy P.pb] [--config arm.conf]\n"
    "  softarm calibrate --simulate --plant true.conf --poses poses.csv --out M.csv\n"
    "                                        synthetic measurements (or --random N poses)\n"
    "  softarm calibrate --dynamic --plan 1200 --out plan.csv    an excitation plan (seconds)\n"
    "  softarm calibrate --simulate --plant hidden.conf --poses plan.csv --out log.csv\n"
    "  softarm calibrate --measurements log.csv --out arm.conf   fit actuation and geometry\n"
    "  softarm calibrate --rig --run.id RUN --plan 30 --out arm.conf\n"
    "  softarm calibrate --rig --run.id RUN --dynamic --plan 600 --out arm.conf\n"
    "                                        the plan through the run's rig, then the fit\n"
    "                                        (the log beside arm.conf: arm.rig_static.csv,\n"
    "                                        arm.rig_dynamic.csv)\n\n"
    "Dynamic logs: CSV step,c1..c6,x,y,z[,l1..l6], one row per 10 ms control step (the\n"
    "commands sent, the tip after the step); the fit adds the actuation.* keys.\n"
    "Measurements: CSV with header l1,l2,l3,l4,l5,l6,x,y,z (commanded chamber lengths and\n"
    "the tracker's tip position, mm; '#' comments). Bad rows exit 2 naming line and\n"
    "column; nothing is written on failure. See docs/calibration.md.";

}  // namespace

void AddCalibrateCommand(CLI::App& root, CommandTable& table) {
  auto o = std::make_shared<CalibrateOptions>();
  CLI::App* app = AddSubcommand(
      root, "calibrate", "fit the arm model to measured poses; plan and check them", kDescription);
  app->add_option("--measurements", o->measurements,
                  "measured poses CSV, or a dynamic log step,c1..c6,x,y,z[,l1..l6] (fit, --check)")
      ->type_name("FILE.csv");
  app->add_option("--out", o->out,
                  "fit: arm.conf to write; --plan: poses CSV; --check: residuals CSV")
      ->type_name("FILE");
  app->add_option("--plan", o->plan,
                  "plan N poses instead of fitting (with --dynamic: SECONDS of excitation)")
      ->type_name("N")
      ->check(CLI::Range(1, 100000));
  app->add_flag("--dynamic", o->dynamic,
                "--plan: an excitation plan of commands at the 10 ms control step");
  app->add_flag("--with-lengths", o->with_lengths,
                "--simulate of a dynamic plan: also write measured chamber lengths l1..l6");
  app->add_flag("--check", o->check, "residuals of the --config arm on --measurements");
  app->add_flag("--evaluate", o->evaluate,
                "policy and IK baseline open loop on --plant (held-out targets)");
  app->add_flag("--simulate", o->simulate,
                "write synthetic measurements of --plant at --poses or --random N poses");
  app->add_option(
         "--poses", o->poses,
         "--simulate: poses CSV (l1..l6, as --plan writes) or a dynamic plan (step,c1..c6)")
      ->type_name("FILE.csv");
  app->add_option("--random", o->random, "--simulate: N random poses in the bounds")
      ->type_name("N")
      ->check(CLI::Range(1, 100000));
  app->add_option("--plant", o->plant,
                  "--evaluate, --simulate: the true arm (arm.* and actuation.* file)")
      ->type_name("ARM.conf");
  app->add_option("--policy", o->policy, "--evaluate: policy file to run")->type_name("FILE");
  app->add_option("--heldout", o->heldout, "--evaluate: held-out targets (besides the paper's 2)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  app->add_option("--candidates", o->candidates, "--plan: random candidate poses")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000000));
  app->add_option("--seed", o->seed, "--plan, --simulate: seed")->capture_default_str();
  app->add_option("--noise", o->noise_mm, "--plan, --simulate: measurement noise, 3-D RMS, mm")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app->add_option("--max-iterations", o->max_iterations, "fit: Levenberg-Marquardt iterations")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  app->add_flag("--rig", o->rig,
                "take the --plan's measurements through the run's rig (--run.id RUN), then fit");
  app->add_option("--hold-steps", o->rig_settings.hold_steps,
                  "--rig static: control steps each pose is held once applied")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  app->add_option("--average-steps", o->rig_settings.average_steps,
                  "--rig static: last steps of the hold whose tips are averaged")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  app->add_option("--timeout", o->rig_timeout_s, "--rig: seconds to wait for the rig's answer")
      ->capture_default_str()
      ->check(CLI::Range(0.001, 600.0));
  o->arm = std::make_unique<ArmOptions>(*app, std::vector<std::string>{"run.", "transport."});
  table.Bind(app, [o] { return Run(*o); });
}

}  // namespace softarm::cli
