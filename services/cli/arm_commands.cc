// `softarm fk` and `softarm ik`: the arm model from the command line.
#include <iomanip>
#include <iostream>

#include "libs/arm/ik.h"
#include "libs/arm/pcc_model.h"
#include "libs/util/flags.h"
#include "services/cli/commands.h"

namespace softarm::cli {
namespace {

void AddArmFlags(util::Flags& flags) {
  const arm::ArmParams d;
  flags.Add("chamber-radius", "MM", "chamber distance from the segment axis",
            std::to_string(d.chamber_radius_mm));
  flags.Add("min-length", "MM", "shortest chamber length", std::to_string(d.min_length_mm));
  flags.Add("max-length", "MM", "longest chamber length", std::to_string(d.max_length_mm));
  flags.Add("connector", "MM", "rigid connector between the segments",
            std::to_string(d.connector_mm));
  flags.Add("initial-length", "MM", "start length of every chamber (ik start pose)",
            std::to_string(d.initial_length_mm));
  flags.AddBool("help", "show this help");
}

// Builds the model from the flags; nullopt (after printing the error) when invalid.
std::optional<arm::PccModel> ModelFromFlags(const util::Flags& flags, const char* command) {
  arm::ArmParams p;
  p.chamber_radius_mm = flags.GetDouble("chamber-radius", p.chamber_radius_mm);
  p.min_length_mm = flags.GetDouble("min-length", p.min_length_mm);
  p.max_length_mm = flags.GetDouble("max-length", p.max_length_mm);
  p.connector_mm = flags.GetDouble("connector", p.connector_mm);
  p.initial_length_mm = flags.GetDouble("initial-length", p.initial_length_mm);
  if (auto error = p.Validate()) {
    std::cerr << "softarm " << command << ": " << *error << "\n";
    return std::nullopt;
  }
  return arm::PccModel(p);
}

// Parses exactly `count` numeric positionals; prints an error and returns false otherwise.
bool ParseNumbers(const util::Flags& flags, size_t count, const char* command, double* out) {
  if (flags.positionals().size() != count) {
    std::cerr << "softarm " << command << ": expected " << count << " numbers, got "
              << flags.positionals().size() << " (see --help)\n";
    return false;
  }
  for (size_t i = 0; i < count; ++i) {
    auto v = util::ParseDouble(flags.positionals()[i]);
    if (!v) {
      std::cerr << "softarm " << command << ": not a finite number: '" << flags.positionals()[i]
                << "'\n";
      return false;
    }
    out[i] = *v;
  }
  return true;
}

}  // namespace

int RunFkCommand(std::span<const std::string> args) {
  util::Flags flags;
  AddArmFlags(flags);
  try {
    flags.Parse(args);
  } catch (const util::FlagError& e) {
    std::cerr << "softarm fk: " << e.what() << "\n";
    return kExitUsage;
  }
  if (flags.GetBool("help")) {
    std::cout << "usage: softarm fk L1 L2 L3 L4 L5 L6 [flags]\n\n"
                 "Prints the tip position (mm) for six chamber lengths (mm): L1..L3 segment 1,\n"
                 "L4..L6 segment 2, chambers at 90, 210, 330 degrees. Lengths outside the\n"
                 "bounds are an error (exit 2).\n\nflags:\n"
              << flags.Help();
    return kExitOk;
  }
  std::optional<arm::PccModel> model;
  double values[6];
  try {
    model = ModelFromFlags(flags, "fk");
  } catch (const util::FlagError& e) {
    std::cerr << "softarm fk: " << e.what() << "\n";
    return kExitUsage;
  }
  if (!model || !ParseNumbers(flags, 6, "fk", values)) return kExitUsage;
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

int RunIkCommand(std::span<const std::string> args) {
  util::Flags flags;
  AddArmFlags(flags);
  flags.Add("tolerance", "MM", "success tolerance", "0.0001");
  flags.AddBool("plan", "also print the +-1 mm increment schedule from the start pose");
  try {
    flags.Parse(args);
  } catch (const util::FlagError& e) {
    std::cerr << "softarm ik: " << e.what() << "\n";
    return kExitUsage;
  }
  if (flags.GetBool("help")) {
    std::cout << "usage: softarm ik X Y Z [flags]\n\n"
                 "Solves for the chamber lengths (mm) that put the tip at (X, Y, Z) mm, by\n"
                 "damped least squares from the start pose within the chamber bounds.\n"
                 "Exit 0 with lengths=..., or exit 1 with 'unreachable' and the closest\n"
                 "distance.\n\nflags:\n"
              << flags.Help();
    return kExitOk;
  }
  std::optional<arm::PccModel> model;
  arm::IkSettings settings;
  double xyz[3];
  try {
    model = ModelFromFlags(flags, "ik");
    settings.tolerance_mm = flags.GetDouble("tolerance", settings.tolerance_mm);
  } catch (const util::FlagError& e) {
    std::cerr << "softarm ik: " << e.what() << "\n";
    return kExitUsage;
  }
  if (!model || !ParseNumbers(flags, 3, "ik", xyz)) return kExitUsage;
  if (!(settings.tolerance_mm > 0)) {
    std::cerr << "softarm ik: --tolerance must be > 0\n";
    return kExitUsage;
  }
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
  if (flags.GetBool("plan")) {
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

}  // namespace softarm::cli
