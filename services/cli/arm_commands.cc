// `softarm fk` and `softarm ik`: the arm model from the command line. The arm is the
// run configuration's (arm.* keys, or --config FILE such as a calibrated arm.conf).
#include <iomanip>
#include <iostream>
#include <memory>

#include "libs/arm/ik.h"
#include "libs/arm/pcc_model.h"
#include "services/cli/arm_options.h"
#include "services/cli/commands.h"

namespace softarm::cli {
namespace {

struct ArmCommandOptions {
  std::vector<std::string> numbers;
  double tolerance_mm = 1e-4;
  bool plan = false;
  std::unique_ptr<ArmOptions> arm;
};

// The model of the configured arm; nullopt (after printing the error) when invalid.
std::optional<arm::PccModel> Model(const ArmCommandOptions& o, const char* command) {
  const std::optional<services::RunConfig> config = o.arm->Load(command);
  if (!config) return std::nullopt;
  return arm::PccModel(config->trainer.env.arm);
}

bool ParseNumbers(const ArmCommandOptions& o, const char* command, double* out) {
  for (size_t i = 0; i < o.numbers.size(); ++i) {
    try {
      out[i] = config::ParseFinite(o.numbers[i], 1e9);
    } catch (const std::invalid_argument& e) {
      std::cerr << "softarm " << command << ": " << e.what() << "\n";
      return false;
    }
  }
  return true;
}

int RunFk(const ArmCommandOptions& o) {
  std::optional<arm::PccModel> model = Model(o, "fk");
  double values[6];
  if (!model || !ParseNumbers(o, "fk", values)) return kExitUsage;
  arm::Lengths l;
  for (int i = 0; i < 6; ++i) l[i] = values[i];
  if (!model->WithinBounds(l)) {
    std::cerr << "softarm fk: chamber lengths must lie within [" << model->params().min_length_mm
              << ", " << model->params().max_length_mm << "] mm\n";
    return kExitUsage;
  }
  const Eigen::Vector3d tip = model->Tip(l);
  std::cout << std::fixed << std::setprecision(3) << "tip_mm=" << tip.x() << " " << tip.y() << " "
            << tip.z() << "\n";
  return kExitOk;
}

int RunIk(const ArmCommandOptions& o) {
  std::optional<arm::PccModel> model = Model(o, "ik");
  double xyz[3];
  if (!model || !ParseNumbers(o, "ik", xyz)) return kExitUsage;
  arm::IkSettings settings;
  settings.tolerance_mm = o.tolerance_mm;
  const Eigen::Vector3d target(xyz[0], xyz[1], xyz[2]);
  const arm::IkResult r = arm::SolveIk(*model, target, model->InitialLengths(), settings);
  std::cout << std::fixed << std::setprecision(3);
  if (!r.reached) {
    std::cout << "unreachable closest_distance_mm=" << r.error_mm << " closest_tip_mm=" << r.tip.x()
              << " " << r.tip.y() << " " << r.tip.z() << "\n";
    return kExitFailure;
  }
  // Six decimals: a segment-1 chamber moves the tip ~9 mm per mm, so three would not
  // reproduce the target to 0.01 mm.
  std::cout << std::setprecision(6) << "lengths_mm=";
  for (int i = 0; i < 6; ++i) std::cout << (i ? " " : "") << r.lengths[i];
  std::cout << "\nerror_mm=" << r.error_mm << "\n";
  if (o.plan) {
    const arm::IkController controller(*model);
    const auto plan = controller.Plan(model->InitialLengths(), target, 0.01, 1000);
    std::cout << std::setprecision(4) << "step,a1,a2,a3,a4,a5,a6\n";
    for (size_t s = 0; s < plan.size(); ++s) {
      std::cout << s;
      for (int i = 0; i < 6; ++i) std::cout << "," << plan[s][i];
      std::cout << "\n";
    }
  }
  return kExitOk;
}

}  // namespace

void AddArmCommands(CLI::App& root, CommandTable& table) {
  auto fk = std::make_shared<ArmCommandOptions>();
  CLI::App* fk_app = AddSubcommand(
      root, "fk", "forward kinematics: six chamber lengths -> tip position",
      "Prints the tip position (mm) for six chamber lengths (mm): L1..L3 segment 1, L4..L6\n"
      "segment 2, chambers at 90, 210, 330 degrees. Lengths outside the bounds are an\n"
      "error (exit 2).");
  fk_app->add_option("lengths", fk->numbers, "L1 L2 L3 L4 L5 L6, mm")
      ->expected(6)
      ->required()
      ->type_name("MM");
  fk->arm = std::make_unique<ArmOptions>(*fk_app);
  table.Bind(fk_app, [fk] { return RunFk(*fk); });

  auto ik = std::make_shared<ArmCommandOptions>();
  CLI::App* ik_app = AddSubcommand(
      root, "ik", "inverse kinematics: tip position -> six chamber lengths",
      "Solves for the chamber lengths (mm) that put the tip at (X, Y, Z) mm, by damped\n"
      "least squares from the start pose within the chamber bounds. Exit 0 with\n"
      "lengths_mm=..., or exit 1 with 'unreachable' and the closest distance.");
  ik_app->add_option("target", ik->numbers, "X Y Z, mm")->expected(3)->required()->type_name("MM");
  ik_app->add_option("--tolerance", ik->tolerance_mm, "success tolerance, mm")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  ik_app->add_flag("--plan", ik->plan,
                   "also print the +-1 mm increment schedule from the start pose");
  ik->arm = std::make_unique<ArmOptions>(*ik_app);
  table.Bind(ik_app, [ik] { return RunIk(*ik); });
}

}  // namespace softarm::cli
