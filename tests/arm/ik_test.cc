#include "libs/arm/ik.h"

#include <gtest/gtest.h>

#include <random>

namespace softarm::arm {
namespace {

struct TableRow {
  Eigen::Vector3d target;
  int steps;  // least number of 1 mm steps from the start, per the notes
};

// The reachability table of ../shared/notes/arm-model.md.
const TableRow kTable[] = {
    {{162, 72, 307}, 26},  {{-91, 147, 311}, 24}, {{30, 80, 339}, 11},
    {{100, 170, 310}, 32}, {{90, 30, 340}, 15},   {{170, 100, 300}, 31},
};

TEST(IkTest, ReachesEveryPointOfTheNotesTable) {
  const PccModel model;
  for (const TableRow& row : kTable) {
    const IkResult r = SolveIk(model, row.target, model.InitialLengths());
    EXPECT_TRUE(r.reached) << row.target.transpose();
    EXPECT_LT(r.error_mm, 0.01);
    EXPECT_TRUE(model.WithinBounds(r.lengths));
    EXPECT_LT((model.Tip(r.lengths) - row.target).norm(), 0.01);
    // Least-change solution from the start: the same number of 1 mm steps as the notes.
    const double max_change = (r.lengths - model.InitialLengths()).cwiseAbs().maxCoeff();
    EXPECT_EQ(static_cast<int>(std::ceil(max_change)), row.steps) << row.target.transpose();
  }
}

TEST(IkTest, RoundTripsRandomReachablePoints) {
  const PccModel model;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> len(125, 195);
  int reached = 0;
  for (int trial = 0; trial < 200; ++trial) {
    Lengths truth;
    for (int i = 0; i < 6; ++i) truth[i] = len(rng);
    const Eigen::Vector3d p = model.Tip(truth);
    const IkResult r = SolveIk(model, p, model.InitialLengths());
    reached += r.reached;
    EXPECT_LT((model.Tip(r.lengths) - p).norm(), 1e-3) << p.transpose();
  }
  EXPECT_EQ(reached, 200);
}

TEST(IkTest, ReportsUnreachableWithClosestDistance) {
  const PccModel model;
  // Beyond the fully extended arm (2 * 200 + 20 = 420 mm).
  const IkResult r = SolveIk(model, {0, 0, 500}, model.InitialLengths());
  EXPECT_FALSE(r.reached);
  EXPECT_NEAR(r.error_mm, 80.0, 1e-3);
  EXPECT_TRUE(model.WithinBounds(r.lengths));
}

TEST(IkTest, NonFiniteTargetIsUnreachable) {
  const PccModel model;
  const IkResult r = SolveIk(model, {std::nan(""), 0, 300}, model.InitialLengths());
  EXPECT_FALSE(r.reached);
  EXPECT_TRUE(std::isinf(r.error_mm));
}

TEST(IkControllerTest, PlanUsesBoundedIncrementsAndReachesTarget) {
  const PccModel model;
  const IkController controller(model);
  for (const TableRow& row : kTable) {
    const auto plan = controller.Plan(model.InitialLengths(), row.target, 0.01, 200);
    Lengths l = model.InitialLengths();
    for (const Lengths& a : plan) {
      EXPECT_LE(a.cwiseAbs().maxCoeff(), 1.0 + 1e-12);
      l = model.Clamp(l + a);
    }
    EXPECT_LT((model.Tip(l) - row.target).norm(), 0.01) << row.target.transpose();
    // Re-solving from the current lengths at every step exploits the redundancy (six
    // chambers for three coordinates), so it never needs more steps than moving straight
    // to the start's least-change solution.
    EXPECT_LE(static_cast<int>(plan.size()), row.steps);
    EXPECT_GT(plan.size(), 0u);
  }
}

TEST(IkControllerTest, TracksAMovingTarget) {
  const PccModel model;
  const IkController controller(model);
  Lengths l = model.InitialLengths();
  const Eigen::Vector3d a(30, 80, 339), b(100, 170, 310);
  double worst = 0;
  for (int step = 0; step < 300; ++step) {
    // 40 settle steps at a, then 0.5 mm per step toward b.
    const double t = std::clamp((step - 40) * 0.5 / (b - a).norm(), 0.0, 1.0);
    const Eigen::Vector3d target = a + t * (b - a);
    l = model.Clamp(l + controller.Act(l, target));
    if (step > 40) worst = std::max(worst, (model.Tip(l) - target).norm());
  }
  EXPECT_LT(worst, 1.0);
}

}  // namespace
}  // namespace softarm::arm
