// `softarm export` end to end: a policy file is played by `softarm play`, exported, and
// the exported forms (C header compiled with the system C compiler, ONNX checked by
// onnx.checker and run by a numpy forward pass, JSON parsed back) must act as the C++
// actor does to 1e-5 on that schedule's observations.
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "libs/arm/pcc_model.h"
#include "libs/env/env_settings.h"
#include "libs/env/observation.h"
#include "libs/env/reach_env.h"
#include "libs/export/policy_export.h"
#include "libs/nn/mlp.h"
#include "libs/nn/network_codec.h"
#include "libs/policy/policy_file.h"
#include "tests/support/shell.h"

namespace softarm::exporter {
namespace {

namespace fs = std::filesystem;

using Result = testing_support::ShellResult;

Result Sh(const std::string& cmd_line) { return testing_support::RunShell(cmd_line); }

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void Spit(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

// One step of the schedule: what the C++ side computed.
struct Step {
  std::array<float, 3> target;
  std::array<float, 3> tip;  // before the action
  std::array<float, 6> prev_action;
  std::array<float, 9> obs;
  std::array<float, 6> action;
};

class ExportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("softarm_export_test_" + std::to_string(getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
    // A small untrained actor of the real shape family (ReLU hidden, tanh out, scaling),
    // with weights large enough that its actions vary, on a calibrated arm.
    nn::MlpSpec spec;
    spec.input_size = env::kObsDim;
    spec.hidden = {32, 24};
    spec.output_size = env::kActionDim;
    spec.hidden_activation = nn::Activation::kRelu;
    spec.output_activation = nn::Activation::kTanh;
    spec.output_scale = {1.0f, 0.9f, 0.8f, 1.0f, 0.7f, 1.0f};
    spec.output_bias = {0.0f, 0.05f, -0.05f, 0.0f, 0.1f, 0.0f};
    if (Anchored()) spec.anchor_keep = {0, 0, 0, 1, 1, 0, 0, 0, 0};
    actor_ = nn::Mlp(spec);
    std::mt19937_64 rng(5);
    actor_.Initialize(rng, 1.0f);
    env::EnvSettings env;
    env.arm.chamber_radius2_mm = 19.4;
    env.arm.length_offset_mm = {0.4, -0.3, 0.5, -0.5, 0.2, -0.1};
    env.arm.base_position_mm = {3.0, -2.5, 4.0};
    env.arm.base_rotation_deg = {2.0, -1.5, 3.0};
    env_ = env;
    policy::PolicyOrigin origin;
    origin.policy_version = 7;
    origin.run_id = "export_test";
    file_ = policy::MakePolicyFile(nn::MlpToProto(actor_), policy::ToProto(env), origin);
    const util::Status saved = policy::SavePolicyFile((dir_ / "p.pb").string(), file_);
    ASSERT_TRUE(saved.ok()) << saved.error().message();
  }
  void TearDown() override { fs::remove_all(dir_); }
  // A zero-anchored actor (nn::Mlp::anchor_keep()) instead of a plain one.
  virtual bool Anchored() const { return false; }
  void CheckCHeader();
  void CheckOnnx();

  // Plays the policy to a target and rebuilds, from the schedule, the observation the
  // policy saw at each step and its action.
  std::vector<Step> PlaySchedule() {
    const Result play = Sh(std::string(SOFTARM_BIN) + " play --policy " + (dir_ / "p.pb").string() +
                           " --target 60 -40 320 --steps 80 --out " + (dir_ / "s.csv").string());
    EXPECT_EQ(play.code, 0) << play.out;
    std::istringstream csv(Slurp(dir_ / "s.csv"));
    std::string line;
    std::getline(csv, line);  // header
    EXPECT_EQ(line,
              "step,l1,l2,l3,l4,l5,l6,x,y,z,target_x,target_y,target_z,error,c1,c2,c3,c4,c5,c6");
    const arm::PccModel model(env_.arm);
    const Eigen::Vector3d start = model.Tip(model.InitialLengths());
    std::array<float, 3> tip = {float(start.x()), float(start.y()), float(start.z())};
    std::array<float, 6> prev{};
    std::array<double, 6> lengths;
    lengths.fill(env_.arm.initial_length_mm);
    nn::MlpWorkspace ws(actor_, 1);
    std::vector<Step> steps;
    while (std::getline(csv, line)) {
      std::vector<double> v;
      std::istringstream fields(line);
      std::string f;
      while (std::getline(fields, f, ',')) v.push_back(std::stod(f));
      EXPECT_EQ(v.size(), 20u);  // step, l1..l6, x, y, z, targets, error, c1..c6
      Step s;
      for (int k = 0; k < 3; ++k) s.target[k] = static_cast<float>(v[10 + k]);
      s.tip = tip;
      s.prev_action = prev;
      for (int k = 0; k < 3; ++k) {
        s.obs[k] = static_cast<float>((double(s.target[k]) - double(tip[k])) *
                                      env_.observation.error_scale);
      }
      for (int k = 0; k < 6; ++k) s.obs[3 + k] = prev[k];
      const nn::ConstMatrixView out = actor_.Forward(nn::ConstMatrixView(s.obs.data(), 9, 1), &ws);
      for (int k = 0; k < 6; ++k) s.action[k] = out(k, 0);
      // The schedule's lengths are this action applied: the C++ actor is what play ran.
      for (int k = 0; k < 6; ++k) {
        const float a = std::min(1.0f, std::max(-1.0f, s.action[k]));
        lengths[k] = std::clamp(lengths[k] + a * env_.max_increment_mm, env_.arm.min_length_mm,
                                env_.arm.max_length_mm);
        EXPECT_NEAR(lengths[k], v[1 + k], 2e-4) << "step " << v[0] << " chamber " << k;
        lengths[k] = v[1 + k];
        prev[k] = a;
      }
      for (int k = 0; k < 3; ++k) tip[k] = static_cast<float>(v[7 + k]);
      steps.push_back(s);
    }
    EXPECT_EQ(steps.size(), 80u);
    return steps;
  }

  fs::path dir_;
  nn::Mlp actor_;
  env::EnvSettings env_;
  proto::PolicyFile file_;
};

// The same checks on a zero-anchored actor: the exporters must run its two passes.
class AnchoredExportTest : public ExportTest {
 protected:
  bool Anchored() const override { return true; }
};

void ExportTest::CheckCHeader() {
  if (Sh("command -v cc").code != 0) GTEST_SKIP() << "no system C compiler (cc) on PATH";
  const std::vector<Step> steps = PlaySchedule();
  const fs::path header = dir_ / "softarm_policy.h";
  const Result exp = Sh(std::string(SOFTARM_BIN) + " export --policy " + (dir_ / "p.pb").string() +
                        " --format c --out " + header.string());
  ASSERT_EQ(exp.code, 0) << exp.out;
  const std::string text = Slurp(header);
  EXPECT_NE(text.find("obs[0] err_x = (target_x - tip_x) * 0.05"), std::string::npos);
  EXPECT_NE(text.find("arm.chamber_radius2_mm = 19.4"), std::string::npos);
  // Ideal actuation: no model, no actuation keys.
  EXPECT_EQ(text.find("actuation"), std::string::npos);
  // Reads "target tip prev_action" rows, prints the observation and the action.
  Spit(dir_ / "main.c", R"(#include <stdio.h>
#include "softarm_policy.h"
int main(void) {
  float target[3], tip[3], prev[6], obs[SOFTARM_POLICY_OBS_DIM], action[SOFTARM_POLICY_ACTION_DIM];
  const float zeros[6] = {0, 0, 0, 0, 0, 0};
  int k;
  for (;;) {
    for (k = 0; k < 3; ++k) if (scanf("%f", &target[k]) != 1) return 0;
    for (k = 0; k < 3; ++k) if (scanf("%f", &tip[k]) != 1) return 1;
    for (k = 0; k < 6; ++k) if (scanf("%f", &prev[k]) != 1) return 1;
    softarm_policy_observation(target, tip, prev, zeros, zeros, obs);
    softarm_policy_act(obs, action);
    for (k = 0; k < SOFTARM_POLICY_OBS_DIM; ++k) printf("%.9g ", obs[k]);
    for (k = 0; k < SOFTARM_POLICY_ACTION_DIM; ++k) printf("%.9g ", action[k]);
    printf("\n");
  }
}
)");
  const Result cc = Sh("cc -std=c99 -Wall -Wextra -pedantic -Werror -O2 -o " +
                       (dir_ / "policy").string() + " " + (dir_ / "main.c").string() + " -lm");
  ASSERT_EQ(cc.code, 0) << cc.out;
  std::string input;
  char buf[64];
  for (const Step& s : steps) {
    for (float v : s.target) input += (std::snprintf(buf, sizeof(buf), "%.9g ", v), buf);
    for (float v : s.tip) input += (std::snprintf(buf, sizeof(buf), "%.9g ", v), buf);
    for (float v : s.prev_action) input += (std::snprintf(buf, sizeof(buf), "%.9g ", v), buf);
    input += "\n";
  }
  Spit(dir_ / "in.txt", input);
  const Result c = Sh((dir_ / "policy").string() + " < " + (dir_ / "in.txt").string());
  ASSERT_EQ(c.code, 0) << c.out;
  std::istringstream lines(c.out);
  std::string line;
  size_t row = 0;
  double worst = 0;
  while (std::getline(lines, line) && row < steps.size()) {
    std::istringstream f(line);
    for (int k = 0; k < 9; ++k) {
      double v;
      f >> v;
      // Float arithmetic in C against double in C++: equal to float precision.
      EXPECT_NEAR(v, steps[row].obs[k], 1e-6 * std::max(1.0, std::abs(v)))
          << "row " << row << " obs " << k;
    }
    for (int k = 0; k < 6; ++k) {
      double v;
      f >> v;
      worst = std::max(worst, std::abs(v - steps[row].action[k]));
    }
    ++row;
  }
  EXPECT_EQ(row, steps.size());
  EXPECT_LE(worst, 1e-5);
  // Not trivially zero: the actions move.
  double moved = 0;
  for (const Step& s : steps) moved += std::abs(s.action[0]);
  EXPECT_GT(moved, 1.0);
  EXPECT_EQ(text.find("softarm_policy_anchor_keep") != std::string::npos, Anchored());
}

TEST_F(ExportTest, CHeaderCompilesAndActsAsTheCppActor) { CheckCHeader(); }
TEST_F(AnchoredExportTest, CHeaderCompilesAndActsAsTheCppActor) { CheckCHeader(); }

constexpr const char* kOnnxCheck = R"(import sys
try:
    import numpy as np
    import onnx
    from onnx import numpy_helper
except ImportError as e:
    print("SKIP", e)
    sys.exit(3)
m = onnx.load(sys.argv[1])
onnx.checker.check_model(m, full_check=True)
assert m.opset_import[0].version == 13
g = m.graph
assert [i.name for i in g.input] == ["observation"] and [o.name for o in g.output] == ["action"]
assert g.input[0].type.tensor_type.elem_type == onnx.TensorProto.FLOAT
v = {t.name: numpy_helper.to_array(t) for t in g.initializer}
for t in v.values():
    assert t.dtype == np.float32
v["observation"] = np.loadtxt(sys.argv[2], dtype=np.float32, ndmin=2)
for n in g.node:
    x = [v[i] for i in n.input]
    if n.op_type == "Gemm":
        y = x[0] @ x[1] + x[2]
    elif n.op_type == "Relu":
        y = np.maximum(x[0], 0)
    elif n.op_type == "Tanh":
        y = np.tanh(x[0])
    elif n.op_type == "Mul":
        y = x[0] * x[1]
    elif n.op_type == "Add":
        y = x[0] + x[1]
    elif n.op_type == "Sub":
        y = x[0] - x[1]
    else:
        raise SystemExit("unexpected op " + n.op_type)
    v[n.output[0]] = y.astype(np.float32)
# The vendored schema's field numbers are the official ones (this onnx's onnx.proto).
import os, re
def numbers(path):
    out, stack = {}, []
    text = re.sub(r"//.*", "", open(path).read())
    pattern = r"(message|enum)\s+(\w+)\s*\{|\}|(?:optional|repeated)?\s*[\w.]+\s+(\w+)\s*=\s*(\d+)|(\w+)\s*=\s*(\d+)\s*;"
    for t in re.finditer(pattern, text):
        if t.group(1):
            stack.append(t.group(2))
        elif t.group(0) == "}":
            stack = stack[:-1]
        elif t.group(3):
            out[".".join(stack + [t.group(3)])] = int(t.group(4))
        elif t.group(5):
            out[".".join(stack + [t.group(5)])] = int(t.group(6))
    return out
official = os.path.join(os.path.dirname(onnx.__file__), "onnx.proto")
if os.path.exists(official):
    mine = numbers(sys.argv[3])
    wrong = [(k, n, numbers(official).get(k)) for k, n in mine.items() if numbers(official).get(k) != n]
    assert len(mine) > 50 and not wrong, wrong
meta = {p.key: p.value for p in m.metadata_props}
assert meta["softarm.observation.error_scale"] == "0.05", meta
np.savetxt(sys.stdout, v["action"], fmt="%.9g")
)";

void ExportTest::CheckOnnx() {
  // Debian's python3 first: a python3 earlier on PATH (pyenv, a venv) may lack the modules.
  std::string python;
  for (const char* candidate : {"/usr/bin/python3", "python3"}) {
    if (Sh(std::string(candidate) + " -c 'import onnx, numpy'").code == 0) {
      python = candidate;
      break;
    }
  }
  if (python.empty()) {
    GTEST_SKIP() << "no python3 with onnx and numpy (Debian: python3-onnx python3-numpy, "
                    "installed by deploy/setup)";
  }
  const std::vector<Step> steps = PlaySchedule();
  const fs::path model = dir_ / "policy.onnx";
  const Result exp = Sh(std::string(SOFTARM_BIN) + " export --policy " + (dir_ / "p.pb").string() +
                        " --format onnx --out " + model.string());
  ASSERT_EQ(exp.code, 0) << exp.out;
  std::string obs;
  char buf[64];
  for (const Step& s : steps) {
    for (float v : s.obs) obs += (std::snprintf(buf, sizeof(buf), "%.9g ", v), buf);
    obs += "\n";
  }
  Spit(dir_ / "obs.txt", obs);
  Spit(dir_ / "check.py", kOnnxCheck);
  const Result py = Sh(python + " " + (dir_ / "check.py").string() + " " + model.string() + " " +
                       (dir_ / "obs.txt").string() + " " + SOFTARM_ONNX_PROTO);
  ASSERT_EQ(py.code, 0) << py.out;
  std::istringstream lines(py.out);
  double worst = 0;
  for (const Step& s : steps) {
    for (int k = 0; k < 6; ++k) {
      double v;
      ASSERT_TRUE(lines >> v) << py.out;
      worst = std::max(worst, std::abs(v - s.action[k]));
    }
  }
  EXPECT_LE(worst, 1e-5);
}

TEST_F(ExportTest, OnnxPassesTheCheckerAndNumpyMatchesTheCppActor) { CheckOnnx(); }
TEST_F(AnchoredExportTest, OnnxPassesTheCheckerAndNumpyMatchesTheCppActor) { CheckOnnx(); }

TEST_F(ExportTest, JsonIsThePolicyFileWithTheLayout) {
  const fs::path out = dir_ / "policy.json";
  const Result exp = Sh(std::string(SOFTARM_BIN) + " export --policy " + (dir_ / "p.pb").string() +
                        " --format json --out " + out.string());
  ASSERT_EQ(exp.code, 0) << exp.out;
  const nlohmann::json j = nlohmann::json::parse(Slurp(out));
  EXPECT_EQ(j["format"], "softarm-policy-json-1");
  ASSERT_EQ(j["observation"].size(), 9u);
  EXPECT_EQ(j["observation"][3]["name"], "prev_a1");
  EXPECT_EQ(j["arm"]["arm.base_position_mm"], "3,-2.5,4");
  proto::PolicyFile back;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(j["policy_file"].dump(), &back).ok());
  EXPECT_EQ(back.SerializeAsString(), file_.SerializeAsString());
  const auto loaded = policy::CheckPolicyFile(back);
  ASSERT_TRUE(loaded.ok()) << loaded.error().message();
  EXPECT_EQ(loaded->env.arm, env_.arm);
}

TEST_F(ExportTest, BadInputIsRefusedAndNothingWritten) {
  const std::string bin = SOFTARM_BIN;
  const fs::path out = dir_ / "x.h";
  EXPECT_EQ(Sh(bin + " export --policy " + (dir_ / "p.pb").string() + " --format rust --out " +
               out.string())
                .code,
            2);
  EXPECT_EQ(Sh(bin + " export --policy " + (dir_ / "p.pb").string() + " --format c").code, 2);
  Spit(dir_ / "bad.pb", "not a policy");
  EXPECT_EQ(Sh(bin + " export --policy " + (dir_ / "bad.pb").string() + " --format c --out " +
               out.string())
                .code,
            1);
  EXPECT_FALSE(fs::exists(out));
  // A policy file whose arm lists are the wrong size is damaged, not half-read.
  proto::PolicyFile damaged = file_;
  damaged.mutable_environment()->mutable_arm()->add_base_position_mm(1.0);
  const auto checked = policy::CheckPolicyFile(damaged);
  ASSERT_FALSE(checked.ok());
  EXPECT_NE(checked.error().message().find("base_position_mm"), std::string::npos)
      << checked.error().message();
}

// Every observation block, in a layout unlike the paper's: the generated
// softarm_policy_observation() must build what env::BuildObservation() builds.
TEST(ExportObservationTest, CHeaderBuildsEveryBlockAsTheCppBuilder) {
  if (Sh("command -v cc").code != 0) GTEST_SKIP() << "no system C compiler (cc) on PATH";
  const fs::path dir =
      fs::temp_directory_path() / ("softarm_export_blocks_" + std::to_string(getpid()));
  fs::create_directories(dir);
  env::EnvSettings env;
  // The actuation blocks too, on an ideal actuation: the estimate is the lengths, the
  // others 0, and the builder needs no actuation state.
  env.observation.blocks = env::ParseObservationBlocks(
      "error_fine,lengths,command_pending,error,chamber_estimate,target_velocity,"
      "hysteresis_state,previous_action,command_direction");
  env.observation.error_fine_mm = 1.5;
  env.observation.velocity_scale = 0.25;
  const int dim = env::ObservationSize(env.observation);
  ASSERT_EQ(dim, 45);
  nn::Mlp actor({.input_size = dim, .hidden = {8}, .output_size = env::kActionDim});
  const proto::PolicyFile file =
      policy::MakePolicyFile(nn::MlpToProto(actor), policy::ToProto(env), policy::PolicyOrigin{});
  const util::Status saved = policy::SavePolicyFile((dir / "p.pb").string(), file);
  ASSERT_TRUE(saved.ok()) << saved.error().message();
  const fs::path header = dir / "softarm_policy.h";
  const Result exp = Sh(std::string(SOFTARM_BIN) + " export --policy " + (dir / "p.pb").string() +
                        " --format c --out " + header.string());
  ASSERT_EQ(exp.code, 0) << exp.out;
  EXPECT_NE(Slurp(header).find("err_fine_x = tanh((target_x - tip_x) / 1.5)"), std::string::npos);
  EXPECT_EQ(Slurp(header).find("softarm_policy_actuation_state"), std::string::npos);
  Spit(dir / "main.c", R"(#include <stdio.h>
#include "softarm_policy.h"
int main(void) {
  const float target[3] = {10.5f, -3.25f, 300.0f}, tip[3] = {9.0f, -2.0f, 290.0f};
  const float prev[6] = {0.5f, -0.25f, 1.0f, 0.0f, -1.0f, 0.125f};
  const float lengths[6] = {120.0f, 200.0f, 160.0f, 140.0f, 180.0f, 155.5f};
  const float velocity[3] = {1.0f, -2.0f, 0.5f};
  float obs[SOFTARM_POLICY_OBS_DIM];
  float action[SOFTARM_POLICY_ACTION_DIM];
  int k;
  softarm_policy_observation(target, tip, prev, lengths, velocity, obs);
  softarm_policy_act(obs, action);
  for (k = 0; k < SOFTARM_POLICY_OBS_DIM; ++k) printf("%.9g\n", obs[k]);
  return 0;
}
)");
  const Result cc = Sh("cc -std=c99 -Wall -Wextra -pedantic -Werror -O2 -o " +
                       (dir / "obs").string() + " " + (dir / "main.c").string() + " -lm");
  ASSERT_EQ(cc.code, 0) << cc.out;
  const Result run = Sh((dir / "obs").string());
  ASSERT_EQ(run.code, 0) << run.out;
  const double err[3] = {1.5, -1.25, 10.0};
  const float prev[6] = {0.5f, -0.25f, 1.0f, 0.0f, -1.0f, 0.125f};
  const double lengths[6] = {120.0, 200.0, 160.0, 140.0, 180.0, 155.5};
  const double velocity[3] = {1.0, -2.0, 0.5};
  float want[env::kMaxObsDim];
  env::BuildObservation(
      env.observation, {err, prev, lengths, velocity, env.arm.min_length_mm, env.arm.max_length_mm},
      want);
  std::istringstream got(run.out);
  for (int k = 0; k < dim; ++k) {
    double v = 0;
    ASSERT_TRUE(got >> v) << "obs " << k << " missing: " << run.out;
    EXPECT_NEAR(v, want[k], 1e-6) << "obs " << k;
  }
  fs::remove_all(dir);
}

// A policy trained on a non-ideal actuation, with the four actuation blocks: the C header
// carries the actuation model, and a control loop that keeps it with the commands it sends
// sees what env::BatchedReachEnv showed the policy (same settings, same actions); the C
// actor acts as the C++ one; ONNX takes the bigger input; JSON lists blocks and actuation.
class ActuationExportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("softarm_export_actuation_" + std::to_string(getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
    env_.arm.chamber_radius2_mm = 19.4;
    env_.arm.length_offset_mm = {0.4, -0.3, 0.5, -0.5, 0.2, -0.1};
    actuation::ActuationParams& a = env_.actuation;
    a.dead_time_steps = {2.5, 1.0, 0.0, 3.25, 2.0, 1.5};
    a.lag_steps = {3.0, 2.0, 4.0, 0.0, 1.5, 2.5};
    a.rate_limit_mm = {1.5, 0.0, 2.0, 1.0, 0.8, 0.0};
    a.hysteresis_mm = {2.0, 3.0, 0.0, 1.5, 2.5, 1.0};
    a.hysteresis_operators = 3;
    a.map_gain = {0.95, 1.05, 1.0, 0.9, 1.1, 1.0};
    a.map_quadratic_per_mm = {1e-3, -5e-4, 0.0, 2e-4, 0.0, -1e-3};
    a.map_cubic_per_mm2 = {1e-6, 0.0, -2e-6, 0.0, 1e-6, 0.0};
    // A float action times 2.5 is exact in double, so the commands agree to the bit even
    // where the C++ build contracts the step to an FMA (-march=native).
    a.max_command_step_mm = 2.5;
    env_.observation.blocks = env::ParseObservationBlocks(
        "error,previous_action,lengths,chamber_estimate,command_pending,hysteresis_state,"
        "command_direction");
    ASSERT_FALSE(env_.Validate()) << *env_.Validate();
    dim_ = env::ObservationSize(env_.observation);
    ASSERT_EQ(dim_, 39);
    nn::MlpSpec spec;
    spec.input_size = dim_;
    spec.hidden = {32, 24};
    spec.output_size = env::kActionDim;
    spec.hidden_activation = nn::Activation::kRelu;
    spec.output_activation = nn::Activation::kTanh;
    actor_ = nn::Mlp(spec);
    std::mt19937_64 rng(11);
    actor_.Initialize(rng, 1.0f);
    policy::PolicyOrigin origin;
    origin.run_id = "export_actuation_test";
    file_ = policy::MakePolicyFile(nn::MlpToProto(actor_), policy::ToProto(env_), origin);
    const util::Status saved = policy::SavePolicyFile((dir_ / "p.pb").string(), file_);
    ASSERT_TRUE(saved.ok()) << saved.error().message();
  }
  void TearDown() override { fs::remove_all(dir_); }

  Result Export(const std::string& format, const fs::path& out) {
    return Sh(std::string(SOFTARM_BIN) + " export --policy " + (dir_ / "p.pb").string() +
              " --format " + format + " --out " + out.string());
  }

  // The C++ side: the env stepped with the C++ actor's actions for kSteps steps.
  struct EnvStep {
    std::array<double, 3> target, tip;        // before the action
    std::vector<float> obs;                   // env.observations() before the action
    std::array<float, 6> action;              // the C++ actor's, applied
    std::array<double, 6> lengths, commands;  // after the step
  };
  static constexpr int kSteps = 50;
  std::vector<EnvStep> RunEnv(std::array<double, 6>* start_commands) {
    env::BatchedReachEnv env(env_, 1, 3);
    const arm::PccModel model(env_.arm);
    arm::Lengths goal;
    goal << 150, 185, 170, 140, 175, 165;
    env.Reset(0, model.Tip(goal));
    for (int k = 0; k < 6; ++k) (*start_commands)[k] = env.commands(0)[k];
    nn::MlpWorkspace ws(actor_, 1);
    std::vector<EnvStep> steps;
    for (int t = 0; t < kSteps; ++t) {
      EnvStep s;
      for (int k = 0; k < 3; ++k) {
        s.target[k] = env.target(0)[k];
        s.tip[k] = env.tip(0)[k];
      }
      s.obs.assign(env.observations().begin(), env.observations().end());
      const nn::ConstMatrixView out =
          actor_.Forward(nn::ConstMatrixView(s.obs.data(), dim_, 1), &ws);
      for (int k = 0; k < 6; ++k) s.action[k] = out(k, 0);
      env.Step(s.action);
      for (int k = 0; k < 6; ++k) {
        s.lengths[k] = env.lengths(0)[k];
        s.commands[k] = env.commands(0)[k];
      }
      steps.push_back(std::move(s));
    }
    return steps;
  }

  fs::path dir_;
  env::EnvSettings env_;
  int dim_ = 0;
  nn::Mlp actor_;
  proto::PolicyFile file_;
};

TEST_F(ActuationExportTest, CHeaderKeepsTheActuationAsTheEnvAndActsAsTheCppActor) {
  if (Sh("command -v cc").code != 0) GTEST_SKIP() << "no system C compiler (cc) on PATH";
  std::array<double, 6> start{};
  const std::vector<EnvStep> steps = RunEnv(&start);
  const fs::path header = dir_ / "softarm_policy.h";
  const Result exp = Export("c", header);
  ASSERT_EQ(exp.code, 0) << exp.out;
  const std::string text = Slurp(header);
  EXPECT_NE(text.find("actuation.hysteresis_operators = 3"), std::string::npos);
  EXPECT_NE(text.find("actuation.dead_time_steps = 2.5,1,0,3.25,2,1.5"), std::string::npos);
  EXPECT_NE(text.find("obs[24] pend_4 = tanh((l_4 - lag_4) / 5)"), std::string::npos);
  EXPECT_NE(text.find("command c_i += action[i] * 2.5 mm"), std::string::npos);
  // The loop of the header's usage comment, the applied action being the C++ actor's so
  // that both sides send the same commands: reads the start commands, then per step
  // "target tip action"; prints the observation, the C actor's action, the chambers'
  // lengths after the step (clamped as the arm stops them) and the commands.
  Spit(dir_ / "main.c", R"(#include <stdio.h>
#include "softarm_policy.h"
int main(void) {
  float target[3], tip[3], applied[6], prev[6] = {0, 0, 0, 0, 0, 0}, lengths[6];
  float obs[SOFTARM_POLICY_OBS_DIM], action[SOFTARM_POLICY_ACTION_DIM];
  const float zeros[3] = {0, 0, 0};
  double commands[6];
  softarm_policy_actuation_state state;
  int k;
  for (k = 0; k < 6; ++k) if (scanf("%lf", &commands[k]) != 1) return 1;
  softarm_policy_actuation_rest(&state, commands);
  for (;;) {
    for (k = 0; k < 3; ++k) if (scanf("%f", &target[k]) != 1) return 0;
    for (k = 0; k < 3; ++k) if (scanf("%f", &tip[k]) != 1) return 1;
    for (k = 0; k < 6; ++k) if (scanf("%f", &applied[k]) != 1) return 1;
    for (k = 0; k < 6; ++k) lengths[k] = (float)commands[k];
    softarm_policy_observation(target, tip, prev, lengths, zeros, &state, obs);
    softarm_policy_act(obs, action);
    softarm_policy_apply_action(applied, prev, commands);
    softarm_policy_actuation_step(&state, commands);
    for (k = 0; k < SOFTARM_POLICY_OBS_DIM; ++k) printf("%.9g ", obs[k]);
    for (k = 0; k < SOFTARM_POLICY_ACTION_DIM; ++k) printf("%.9g ", action[k]);
    for (k = 0; k < 6; ++k) {
      const double l = state.length[k];
      printf("%.17g ", l < SOFTARM_POLICY_MIN_LENGTH_MM ? SOFTARM_POLICY_MIN_LENGTH_MM
                       : l > SOFTARM_POLICY_MAX_LENGTH_MM ? SOFTARM_POLICY_MAX_LENGTH_MM : l);
    }
    for (k = 0; k < 6; ++k) printf("%.17g ", commands[k]);
    printf("\n");
  }
}
)");
  const Result cc = Sh("cc -std=c99 -Wall -Wextra -pedantic -Werror -O2 -o " +
                       (dir_ / "policy").string() + " " + (dir_ / "main.c").string() + " -lm");
  ASSERT_EQ(cc.code, 0) << cc.out;
  std::string input;
  char buf[64];
  for (double c : start) input += (std::snprintf(buf, sizeof(buf), "%.17g ", c), buf);
  input += "\n";
  for (const EnvStep& s : steps) {
    for (double v : s.target) input += (std::snprintf(buf, sizeof(buf), "%.17g ", v), buf);
    for (double v : s.tip) input += (std::snprintf(buf, sizeof(buf), "%.17g ", v), buf);
    for (float v : s.action) input += (std::snprintf(buf, sizeof(buf), "%.9g ", v), buf);
    input += "\n";
  }
  Spit(dir_ / "in.txt", input);
  const Result c = Sh((dir_ / "policy").string() + " < " + (dir_ / "in.txt").string());
  ASSERT_EQ(c.code, 0) << c.out;
  std::istringstream lines(c.out);
  std::string line;
  size_t row = 0;
  double worst_obs = 0, worst_actuation = 0, worst_action = 0, worst_length = 0;
  double moved_direction = 0, moved_pending = 0, moved_band = 0;
  const int est = env::BlockOffset(env_.observation, env::ObsBlock::kChamberEstimate);
  nn::MlpWorkspace ws(actor_, 1);
  while (std::getline(lines, line) && row < steps.size()) {
    const EnvStep& s = steps[row];
    std::istringstream f(line);
    std::vector<float> obs(dim_);
    for (int k = 0; k < dim_; ++k) {
      double v = 0;
      ASSERT_TRUE(f >> v) << "row " << row << " obs " << k;
      obs[k] = static_cast<float>(v);
      // Float arithmetic on float target/tip/commands in C against double in C++.
      worst_obs = std::max(worst_obs, std::abs(v - s.obs[k]));
      // The actuation blocks come from the same double arithmetic (up to the FMA
      // contraction of a -march=native C++ build): equal to far below float precision.
      if (k >= est) worst_actuation = std::max(worst_actuation, std::abs(v - s.obs[k]));
      if (k >= est + 6 && k < est + 12) moved_pending += std::abs(v);
      if (k >= est + 12 && k < est + 18) moved_band += std::abs(v);
      if (k >= est + 18) moved_direction += std::abs(v);
    }
    // The C actor against the C++ actor on the same observation.
    const nn::ConstMatrixView out = actor_.Forward(nn::ConstMatrixView(obs.data(), dim_, 1), &ws);
    for (int k = 0; k < 6; ++k) {
      double v = 0;
      ASSERT_TRUE(f >> v);
      worst_action = std::max(worst_action, std::abs(v - out(k, 0)));
    }
    for (int k = 0; k < 6; ++k) {
      double v = 0;
      ASSERT_TRUE(f >> v);
      worst_length = std::max(worst_length, std::abs(v - s.lengths[k]));
    }
    for (int k = 0; k < 6; ++k) {
      double v = 0;
      ASSERT_TRUE(f >> v);
      EXPECT_EQ(v, s.commands[k]) << "row " << row << " command " << k;
    }
    ++row;
  }
  EXPECT_EQ(row, steps.size());
  RecordProperty("worst_obs", std::to_string(worst_obs));
  std::printf("worst: obs %.3g, actuation blocks %.3g, lengths %.3g mm, action %.3g\n", worst_obs,
              worst_actuation, worst_length, worst_action);
  EXPECT_LE(worst_obs, 1e-5);
  EXPECT_LE(worst_actuation, 1e-7);
  EXPECT_LE(worst_length, 1e-9);
  EXPECT_LE(worst_action, 1e-5);
  // Not trivially at rest: the commands move, the lag lags, the plays turn.
  EXPECT_GT(moved_direction, 10.0);
  EXPECT_GT(moved_pending, 1.0);
  EXPECT_GT(moved_band, 1.0);
}

TEST_F(ActuationExportTest, OnnxPassesTheCheckerWithTheBiggerInput) {
  std::string python;
  for (const char* candidate : {"/usr/bin/python3", "python3"}) {
    if (Sh(std::string(candidate) + " -c 'import onnx, numpy'").code == 0) {
      python = candidate;
      break;
    }
  }
  if (python.empty()) GTEST_SKIP() << "no python3 with onnx and numpy";
  std::array<double, 6> start{};
  const std::vector<EnvStep> steps = RunEnv(&start);
  const fs::path model = dir_ / "policy.onnx";
  const Result exp = Export("onnx", model);
  ASSERT_EQ(exp.code, 0) << exp.out;
  std::string obs;
  char buf[64];
  for (const EnvStep& s : steps) {
    for (float v : s.obs) obs += (std::snprintf(buf, sizeof(buf), "%.9g ", v), buf);
    obs += "\n";
  }
  Spit(dir_ / "obs.txt", obs);
  Spit(dir_ / "check.py", std::string(kOnnxCheck) + R"(
assert meta["softarm.actuation.hysteresis_operators"] == "3", meta
assert meta["softarm.observation.38"].startswith("dir_6 = "), meta
assert g.input[0].type.tensor_type.shape.dim[1].dim_value == 39
)");
  const Result py = Sh(python + " " + (dir_ / "check.py").string() + " " + model.string() + " " +
                       (dir_ / "obs.txt").string() + " " + SOFTARM_ONNX_PROTO);
  ASSERT_EQ(py.code, 0) << py.out;
  std::istringstream lines(py.out);
  double worst = 0;
  for (const EnvStep& s : steps) {
    for (int k = 0; k < 6; ++k) {
      double v;
      ASSERT_TRUE(lines >> v) << py.out;
      worst = std::max(worst, std::abs(v - s.action[k]));
    }
  }
  EXPECT_LE(worst, 1e-5);
}

TEST_F(ActuationExportTest, JsonListsTheBlocksAndTheActuation) {
  const fs::path out = dir_ / "policy.json";
  const Result exp = Export("json", out);
  ASSERT_EQ(exp.code, 0) << exp.out;
  const nlohmann::json j = nlohmann::json::parse(Slurp(out));
  ASSERT_EQ(j["observation"].size(), 39u);
  EXPECT_EQ(j["observation"][15]["name"], "est_1");
  EXPECT_EQ(j["observation"][21]["name"], "pend_1");
  EXPECT_EQ(j["observation"][27]["name"], "hyst_1");
  EXPECT_EQ(j["observation"][33]["name"], "dir_1");
  EXPECT_EQ(j["observation_layout"],
            "error,previous_action,lengths,chamber_estimate,command_pending,hysteresis_state,"
            "command_direction");
  EXPECT_EQ(j["actuation_ideal"], false);
  EXPECT_EQ(j["actuation"]["actuation.lag_steps"], "3,2,4,0,1.5,2.5");
  EXPECT_EQ(j["actuation"]["actuation.max_command_step_mm"], "2.5");
  EXPECT_EQ(j["max_increment_mm"], 2.5);
  EXPECT_NE(j["action_rule"].get<std::string>().find("through the actuation model"),
            std::string::npos);
  proto::PolicyFile back;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(j["policy_file"].dump(), &back).ok());
  const auto loaded = policy::CheckPolicyFile(back);
  ASSERT_TRUE(loaded.ok()) << loaded.error().message();
  EXPECT_EQ(loaded->env.actuation, env_.actuation);
}

TEST(ExportDescriptionTest, OneDescriptionForEveryFormat) {
  env::EnvSettings env;
  env.observation.error_scale = 0.1;
  env.max_increment_mm = 0.5;
  const ObservationDescription d = DescribeObservation(policy::ToProto(env));
  ASSERT_EQ(d.observation.size(), 9u);
  ASSERT_EQ(d.action.size(), 6u);
  EXPECT_EQ(d.observation[2].definition.find("(target_z - tip_z) * 0.1"), 0u);
  EXPECT_NE(d.action_rule.find("action[i] * 0.5 mm"), std::string::npos);
  EXPECT_NE(ObservationTable(d).find("| obs[8] | prev_a6 |"), std::string::npos);
  EXPECT_TRUE(d.actuation_ideal);
  EXPECT_DOUBLE_EQ(d.max_increment_mm, 0.5);
}

}  // namespace
}  // namespace softarm::exporter
