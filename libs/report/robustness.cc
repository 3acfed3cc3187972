#include "libs/report/robustness.h"

#include <utility>

#include "libs/arm/pcc_model.h"

namespace softarm::report {
namespace {

std::string Cell(const HeldOutSummary& s, bool with_steady = true) {
  return Percent(s.success_rate) + " / " + (with_steady ? Fixed(s.steady_mean_mm) + " / " : "") +
         Fixed(s.tracking_mean_mm);
}

}  // namespace

std::vector<RobustnessVariant> StandardRobustnessVariants() {
  std::vector<RobustnessVariant> out = {{"(training arm)", 1.0, {}}};
  const std::vector<std::pair<std::string, std::function<double&(arm::ArmParams&)>>> fields = {
      {"chamber_radius_mm", [](arm::ArmParams& a) -> double& { return a.chamber_radius_mm; }},
      {"connector_mm", [](arm::ArmParams& a) -> double& { return a.connector_mm; }},
      {"min_length_mm", [](arm::ArmParams& a) -> double& { return a.min_length_mm; }},
      {"max_length_mm", [](arm::ArmParams& a) -> double& { return a.max_length_mm; }},
  };
  for (const auto& [name, field] : fields) {
    for (double factor : {0.90, 0.95, 1.05, 1.10}) out.push_back({name, factor, field});
  }
  return out;
}

std::vector<RobustnessRow> RobustnessStudy(const env::EnvSettings& training,
                                           const eval::Controller& policy,
                                           const eval::EvalSettings& es,
                                           const std::vector<RobustnessVariant>& variants,
                                           const Progress& progress) {
  eval::EvalSettings quiet = es;
  quiet.keep_traces = false;
  const arm::PccModel training_model(training.arm);
  std::vector<RobustnessRow> rows;
  for (const RobustnessVariant& v : variants) {
    RobustnessRow row;
    row.parameter = v.parameter;
    row.factor = v.factor;
    row.reference = !v.field;
    arm::ArmParams plant = training.arm;
    if (v.field) {
      v.field(plant) *= v.factor;
      row.value = v.field(plant);
    }
    if (auto invalid = plant.Validate()) {
      row.invalid = *invalid;
      rows.push_back(std::move(row));
      continue;
    }
    if (progress) progress("robustness " + v.parameter + " x" + Fixed(v.factor));
    quiet.plant_arm = plant;
    quiet.plant_feedback = false;
    row.policy_open = Summarize(eval::Evaluate(training, quiet, policy));
    row.ik_open = Summarize(eval::Evaluate(
        training, quiet, eval::IkBaselineController(training_model, training.max_increment_mm)));
    quiet.plant_feedback = true;
    row.policy_closed = Summarize(eval::Evaluate(training, quiet, policy));
    row.ik_told = Summarize(eval::Evaluate(
        training, quiet,
        eval::IkBaselineController(arm::PccModel(plant), training.max_increment_mm)));
    rows.push_back(std::move(row));
  }
  return rows;
}

std::string RobustnessSection(const env::EnvSettings& training,
                              const std::vector<RobustnessRow>& rows, const eval::EvalSettings& es,
                              std::string* key_values) {
  std::string md = "## Robustness to model mismatch\n\n";
  md +=
      "Each row changes one parameter of the arm the actions act on (the plant) by the given "
      "factor; the training arm is " +
      ArmText(training.arm) +
      ". The targets are the same in every row (drawn on the training arm), as a user "
      "would command them. **Open loop**: the controller runs on the training model, as a "
      "schedule computed offline would, and the plant is commanded that schedule's chamber "
      "lengths, clamped to its own bounds (what the paper's open-loop control does on a "
      "physical arm). **Closed loop**: "
      "the policy observes the plant's tip error (a tip sensor); it still scales "
      "observations as in training. IK open loop plans on the training model; IK told the "
      "plant knows the changed arm and shows what is reachable at all. Cells: held-out "
      "success / steady-state mean (mm) / tracking mean (mm).\n\n";
  md +=
      "| parameter | factor | value | policy, open loop | policy, closed loop | IK, open loop | "
      "IK told the plant (success / tracking) |\n|---|---:|---:|---|---|---|---|\n";
  for (const RobustnessRow& row : rows) {
    const std::string value = row.reference ? "-" : Fixed(row.value);
    const std::string prefix =
        "| " + row.parameter + " | " + Fixed(row.factor) + " | " + value + " | ";
    if (!row.invalid.empty()) {
      md += prefix + "invalid arm: " + row.invalid + " | | | |\n";
      continue;
    }
    md += prefix + Cell(row.policy_open) + " | " + Cell(row.policy_closed) + " | " +
          Cell(row.ik_open) + " | " + Cell(row.ik_told, false) + " |\n";
    if (key_values != nullptr) {
      const std::string key = "robustness." +
                              (row.reference ? std::string("training") : row.parameter) + "_x" +
                              Fixed(row.factor) + ".";
      *key_values +=
          key + "policy_open_success=" + Fixed(row.policy_open.success_rate, 3) + "\n" + key +
          "policy_open_steady_mean_mm=" + Fixed(row.policy_open.steady_mean_mm, 3) + "\n" + key +
          "policy_closed_success=" + Fixed(row.policy_closed.success_rate, 3) + "\n" + key +
          "policy_closed_steady_mean_mm=" + Fixed(row.policy_closed.steady_mean_mm, 3) + "\n" +
          key + "ik_open_steady_mean_mm=" + Fixed(row.ik_open.steady_mean_mm, 3) + "\n";
    }
  }
  md += "\nSuccess is over the " + std::to_string(es.heldout_count) +
        " held-out targets; tracking over the paper's two lines, the circle and the helix.\n";
  return md;
}

}  // namespace softarm::report
