#include "libs/report/workspace_suite.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "tests/report/test_support.h"

namespace softarm::report {
namespace {

// The key=value line `key` of `kv`, as a number (NaN when missing).
double Value(const std::string& kv, const std::string& key) {
  const size_t at = kv.find(key + "=");
  if (at == std::string::npos) return std::nan("");
  return std::stod(kv.substr(at + key.size() + 1));
}

TEST(WorkspaceSuiteTest, NamesTheTrajectoryAndStepBehindEachControllersTrackingMaximum) {
  const env::EnvSettings env;
  // A controller that never moves: its worst tracking error is far from 0 and known.
  const eval::Controller still = [](const env::BatchedReachEnv&, std::span<float> a) {
    std::fill(a.begin(), a.end(), 0.0f);
  };
  const std::vector<NamedController> cs = {{"still", still, env}, {"IK baseline", Ik(env), env}};
  eval::EvalSettings es = SmallSuite();
  es.tracking_speeds = {1.0};
  es.workspace_curves = 1;
  std::string kv;
  const std::string md = WorkspaceSection(cs, env, es, &kv);
  EXPECT_NE(md.find("The largest tracking errors"), std::string::npos) << md;
  // The named maximum is the one the per-speed table reports.
  const double worst = Value(kv, "still.workspace_worst_tracking_max_mm");
  EXPECT_NEAR(worst, Value(kv, "still.workspace_tracking_1_0_max_mm"), 1e-3) << kv;
  EXPECT_GT(worst, 10.0);
  EXPECT_NE(kv.find("still.workspace_worst_tracking_task="), std::string::npos) << kv;
  EXPECT_GE(Value(kv, "still.workspace_worst_tracking_step"), 0.0) << kv;
  // The exact baseline tracks every reachable trajectory closely.
  EXPECT_LT(Value(kv, "IK_baseline.workspace_worst_tracking_max_mm"), 1.0) << kv;
}

}  // namespace
}  // namespace softarm::report
