// `softarm calibrate`: fits the arm model to measured poses (default), plans poses that
// identify its parameters (--plan N), scores a model on other measurements (--check),
// or evaluates controllers open loop on a measured "plant" arm (--evaluate). See
// docs/calibration.md. Bad input exits 2 naming the line and column; nothing is written
// on failure, and what is written is written atomically.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "libs/calib/calibration.h"
#include "libs/config/loader.h"
#include "libs/eval/evaluation.h"
#include "libs/policy/policy_controller.h"
#include "libs/policy/policy_file.h"
#include "libs/util/atomic_file.h"
#include "services/cli/arm_options.h"
#include "services/cli/commands.h"

namespace softarm::cli {
namespace {

struct CalibrateOptions {
  std::string measurements;
  std::string out;
  int plan = 0;
  bool check = false;
  bool evaluate = false;
  bool simulate = false;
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

std::vector<calib::Measurement> ReadMeasurements(const std::string& path,
                                                 const arm::ArmParams& bounds) {
  std::string error;
  const std::optional<std::string> text = util::ReadFile(path, &error);
  if (!text) throw calib::InputError("--measurements: " + error);
  return calib::ParseMeasurements(*text, path, bounds);
}

void Write(const std::string& path, const std::string& text) {
  std::string error;
  if (!util::WriteFileAtomically(path, text, &error)) throw std::runtime_error("--out: " + error);
}

// An arm from a file of arm.* keys (what `calibrate --out` writes).
arm::ArmParams ReadArmFile(const std::string& path) {
  const std::vector<config::Assignment> all = config::ReadConfigFile(path);
  std::vector<config::Assignment> values;
  for (config::Assignment a : all) {
    if (a.key.rfind("arm.", 0) != 0) {
      throw config::ConfigError(a.origin + ": only arm.* keys belong in an arm file, got " + a.key);
    }
    a.key = a.key.substr(4);
    values.push_back(a);
  }
  arm::ArmParams arm;
  const auto keys = arm::ArmParamsKeys();
  config::Apply(keys, values, arm);
  config::Validate(keys, arm);
  return arm;
}

std::string ResidualLine(const calib::Residuals& r) {
  return "residual_rms_mm=" + Fmt("%.4f", r.rms_mm) +
         " residual_mean_mm=" + Fmt("%.4f", r.mean_mm) +
         " residual_worst_mm=" + Fmt("%.4f", r.worst_mm) + " (line " +
         std::to_string(r.worst_line) + ")";
}

int RunFit(const CalibrateOptions& o, const arm::ArmParams& start) {
  if (o.measurements.empty()) throw calib::InputError("--measurements FILE is required to fit");
  if (o.out.empty()) throw calib::InputError("--out FILE (the fitted arm.conf) is required");
  const auto m = ReadMeasurements(o.measurements, start);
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

int RunPlan(const CalibrateOptions& o, const arm::ArmParams& arm) {
  if (o.out.empty()) throw calib::InputError("--out FILE (the planned poses CSV) is required");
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

int RunCheck(const CalibrateOptions& o, const arm::ArmParams& arm) {
  if (o.measurements.empty()) throw calib::InputError("--check needs --measurements FILE");
  const auto m = ReadMeasurements(o.measurements, arm);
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
         " steady_state_max_mm=" + Fmt("%.3f", r.steady_state_max_mm);
}

int RunEvaluate(const CalibrateOptions& o, const services::RunConfig& config) {
  if (o.plant.empty()) throw calib::InputError("--evaluate needs --plant ARM.conf (the true arm)");
  const arm::ArmParams plant = ReadArmFile(o.plant);
  env::EnvSettings env;
  env.arm = config.trainer.env.arm;
  std::optional<policy::LoadedPolicy> policy;
  if (!o.policy.empty()) {
    std::string error;
    policy = policy::LoadPolicyFile(o.policy, &error);
    if (!policy) throw std::runtime_error("--policy: " + error);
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
  es.plant_arm = plant;
  es.plant_feedback = false;
  std::cout << "evaluate: open loop on the plant " << o.plant << ", the paper's 2 targets and "
            << o.heldout << " held-out targets, drawn on the "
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
  return kExitOk;
}

int RunSimulate(const CalibrateOptions& o, const arm::ArmParams& config_arm) {
  if (o.plant.empty()) throw calib::InputError("--simulate needs --plant ARM.conf (the true arm)");
  if (o.out.empty()) throw calib::InputError("--simulate needs --out FILE.csv");
  if (o.poses.empty() == (o.random == 0)) {
    throw calib::InputError("--simulate needs one of --poses FILE.csv or --random N");
  }
  const arm::ArmParams plant = ReadArmFile(o.plant);
  std::vector<arm::Lengths> poses;
  if (!o.poses.empty()) {
    std::string error;
    const std::optional<std::string> text = util::ReadFile(o.poses, &error);
    if (!text) throw calib::InputError("--poses: " + error);
    poses = calib::ParsePoses(*text, o.poses, config_arm);
  } else {
    poses = calib::RandomPoses(config_arm, o.random, o.seed);
  }
  const auto m = calib::Simulate(plant, poses, o.noise_mm, o.seed);
  Write(o.out, "# synthetic: the tips of " + o.plant + " plus " + Fmt("%g", o.noise_mm) +
                   " mm RMS noise (seed " + std::to_string(o.seed) + ")\n" +
                   calib::FormatMeasurements(m));
  std::cout << "simulate: " << m.size() << " measurements of " << o.plant << "\nwrote " << o.out
            << "\n";
  return kExitOk;
}

int Run(const CalibrateOptions& o) {
  const std::optional<services::RunConfig> config = o.arm->Load("calibrate");
  if (!config) return kExitUsage;
  const arm::ArmParams& arm = config->trainer.env.arm;
  const int modes = (o.plan > 0) + o.check + o.evaluate + o.simulate;
  try {
    if (modes > 1) {
      throw calib::InputError("--plan, --check, --evaluate and --simulate exclude each other");
    }
    if (o.simulate) return RunSimulate(o, arm);
    if (o.plan > 0) return RunPlan(o, arm);
    if (o.check) return RunCheck(o, arm);
    if (o.evaluate) return RunEvaluate(o, *config);
    return RunFit(o, arm);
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
    "                                        synthetic measurements (or --random N poses)\n\n"
    "Measurements: CSV with header l1,l2,l3,l4,l5,l6,x,y,z (commanded chamber lengths and\n"
    "the tracker's tip position, mm; '#' comments). Bad rows exit 2 naming line and\n"
    "column; nothing is written on failure. See docs/calibration.md.";

}  // namespace

void AddCalibrateCommand(CLI::App& root, CommandTable& table) {
  auto o = std::make_shared<CalibrateOptions>();
  CLI::App* app = AddSubcommand(
      root, "calibrate", "fit the arm model to measured poses; plan and check them", kDescription);
  app->add_option("--measurements", o->measurements, "measured poses CSV (fit, --check)")
      ->type_name("FILE.csv");
  app->add_option("--out", o->out,
                  "fit: arm.conf to write; --plan: poses CSV; --check: residuals CSV")
      ->type_name("FILE");
  app->add_option("--plan", o->plan, "plan N poses instead of fitting")
      ->type_name("N")
      ->check(CLI::Range(1, 100000));
  app->add_flag("--check", o->check, "residuals of the --config arm on --measurements");
  app->add_flag("--evaluate", o->evaluate,
                "policy and IK baseline open loop on --plant (held-out targets)");
  app->add_flag("--simulate", o->simulate,
                "write synthetic measurements of --plant at --poses or --random N poses");
  app->add_option("--poses", o->poses, "--simulate: poses CSV (l1..l6, as --plan writes)")
      ->type_name("FILE.csv");
  app->add_option("--random", o->random, "--simulate: N random poses in the bounds")
      ->type_name("N")
      ->check(CLI::Range(1, 100000));
  app->add_option("--plant", o->plant, "--evaluate, --simulate: the true arm (arm.* file)")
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
  o->arm = std::make_unique<ArmOptions>(*app);
  table.Bind(app, [o] { return Run(*o); });
}

}  // namespace softarm::cli
