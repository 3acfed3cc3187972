// `softarm export`: a policy file as a C99 header, an ONNX model or JSON, each with the
// observation layout, the scalings, the arm and the actuation (libs/export). Writes
// atomically.
#include <iostream>
#include <memory>
#include <string>

#include "libs/export/policy_export.h"
#include "libs/policy/policy_file.h"
#include "libs/util/atomic_file.h"
#include "services/cli/commands.h"

namespace softarm::cli {
namespace {

struct ExportOptions {
  std::string policy;
  std::string format;
  std::string out;
};

int Run(const ExportOptions& o) {
  const util::Result<policy::LoadedPolicy> policy = policy::LoadPolicyFile(o.policy);
  if (!policy.ok()) {
    std::cerr << "softarm export: --policy: " << policy.error().message() << "\n";
    return kExitFailure;
  }
  std::string bytes;
  try {
    if (o.format == "c") {
      bytes = exporter::ExportC(*policy);
    } else if (o.format == "onnx") {
      bytes = exporter::ExportOnnx(*policy);
    } else {
      bytes = exporter::ExportJson(*policy);
    }
  } catch (const std::exception& e) {
    std::cerr << "softarm export: " << e.what() << "\n";
    return kExitFailure;
  }
  if (util::Status written = util::WriteFileAtomically(o.out, bytes); !written.ok()) {
    return services::ExitWith(std::cerr, "softarm export",
                              std::move(written).error().WithContext("--out"));
  }
  std::cout << "wrote " << o.out << " (" << o.format << ", " << bytes.size() << " bytes)\n";
  return kExitOk;
}

constexpr const char* kDescription =
    "Writes a policy file (softarm pull, the evaluator's best policy) in a form a\n"
    "controller runs:\n"
    "  c     one dependency-free C99 header: static const weights,\n"
    "        softarm_policy_observation(target, tip, prev_action, lengths,\n"
    "        target_velocity, obs) and softarm_policy_act(obs, action); for a policy\n"
    "        trained on a non-ideal actuation also the actuation model\n"
    "        (softarm_policy_actuation_rest/_step, softarm_policy_apply_action), whose\n"
    "        state the observation builder takes as well\n"
    "  onnx  ONNX model, opset 13: input 'observation' [batch, observation size],\n"
    "        output 'action' [batch, 6], float32\n"
    "  json  the policy file as protobuf JSON, with the layout spelled out\n"
    "Every format carries the observation layout and scaling, the action scaling, the\n"
    "arm and the actuation (actuation.* keys) the policy was trained on. See\n"
    "docs/operations.md, 'Deploying a policy'.";

}  // namespace

void AddExportCommand(CLI::App& root, CommandTable& table) {
  auto o = std::make_shared<ExportOptions>();
  CLI::App* app =
      AddSubcommand(root, "export", "a policy as a C header, an ONNX model or JSON", kDescription);
  app->add_option("--policy", o->policy, "policy file to export")->required()->type_name("FILE");
  app->add_option("--format", o->format, "c, onnx or json")
      ->required()
      ->check(CLI::IsMember({"c", "onnx", "json"}));
  app->add_option("--out", o->out, "file to write")->required()->type_name("FILE");
  table.Bind(app, [o] { return Run(*o); });
}

}  // namespace softarm::cli
