// kAuto with tuning (libs/nn/gemm.h): the first product of a shape times every kernel
// the CPU can run and the plan keeps one choice per shape; products stay correct while
// being measured and bit-reproducible afterwards; a loaded plan is used and a forged one
// cannot select a kernel the product or the CPU cannot run.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

#include "libs/nn/cpu_features.h"
#include "libs/nn/gemm.h"

namespace softarm::nn {
namespace {

struct Operands {
  int m, n, k;
  std::vector<float> a, b, c;
};

Operands Make(int m, int n, int k, std::uint64_t seed) {
  Operands o{m, n, k, {}, {}, {}};
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  o.a.resize(static_cast<std::size_t>(m) * k);
  o.b.resize(static_cast<std::size_t>(k) * n);
  o.c.resize(static_cast<std::size_t>(m) * n);
  for (float& x : o.a) x = u(rng);
  for (float& x : o.b) x = u(rng);
  for (float& x : o.c) x = u(rng);
  return o;
}

// C = 0.5 A B + 0.25 C, both column-major, unpadded.
std::vector<float> Multiply(const Operands& o) {
  std::vector<float> c = o.c;
  Gemm(Trans::kNo, Trans::kNo, o.m, o.n, o.k, 0.5f, o.a.data(), o.m, o.b.data(), o.k, 0.25f,
       c.data(), o.m);
  return c;
}

std::vector<double> Reference(const Operands& o) {
  std::vector<double> out(o.c.size());
  for (int j = 0; j < o.n; ++j) {
    for (int i = 0; i < o.m; ++i) {
      double sum = 0.0;
      for (int l = 0; l < o.k; ++l) {
        sum += static_cast<double>(o.a[static_cast<std::size_t>(l) * o.m + i]) *
               o.b[static_cast<std::size_t>(j) * o.k + l];
      }
      const std::size_t idx = static_cast<std::size_t>(j) * o.m + i;
      out[idx] = 0.5 * sum + 0.25 * o.c[idx];
    }
  }
  return out;
}

class GemmPlanTest : public ::testing::Test {
 protected:
  void SetUp() override {
    SetGemmKernel(GemmKernel::kAuto);
    ClearGemmPlan();
    GemmTuning tuning;
    tuning.enabled = true;
    SetGemmTuning(tuning);
  }
  void TearDown() override {
    SetGemmTuning(GemmTuning{});
    ClearGemmPlan();
    SetGemmKernel(GemmKernel::kAuto);
  }
};

TEST_F(GemmPlanTest, FirstProductMeasuresEveryAvailableKernelAndKeepsOneChoice) {
  const Operands o = Make(96, 40, 64, 1);
  const std::vector<float> first = Multiply(o);
  const std::vector<GemmPlanEntry> plan = GemmPlan();
  ASSERT_EQ(plan.size(), 1u);
  const GemmPlanEntry& e = plan.front();
  EXPECT_TRUE(e.measured);
  EXPECT_EQ(e.shape, (GemmShape{Trans::kNo, Trans::kNo, 96, 40, 64, 96, 64, 96}));
  EXPECT_TRUE(GemmChoiceAvailable(e.choice, 96));
  // Every kernel this CPU can run for m = 96 was timed, the winner is the fastest.
  int available = 0;
  for (GemmChoice c : {GemmChoice::kReference, GemmChoice::kOneRow, GemmChoice::kPackedAvx2,
                       GemmChoice::kPackedAvx512}) {
    available += GemmChoiceAvailable(c, 96) ? 1 : 0;
  }
  ASSERT_EQ(static_cast<int>(e.seconds.size()), available);
  const auto fastest =
      std::min_element(e.seconds.begin(), e.seconds.end(),
                       [](const auto& x, const auto& y) { return x.second < y.second; });
  EXPECT_EQ(fastest->first, e.choice);
  EXPECT_GT(GemmTuningSeconds(), 0.0);

  // Measuring did not disturb C (beta = 0.25 reads it): the result is the product.
  const std::vector<double> want = Reference(o);
  for (std::size_t i = 0; i < want.size(); ++i) ASSERT_NEAR(first[i], want[i], 2e-4) << i;

  // Later products of the shape: the same choice, the same bits, no new entry.
  for (int r = 0; r < 3; ++r) EXPECT_EQ(Multiply(o), first);
  EXPECT_EQ(GemmPlan().size(), 1u);
  // And those bits are the chosen kernel's own.
  const GemmKernel forced = e.choice == GemmChoice::kReference      ? GemmKernel::kReference
                            : e.choice == GemmChoice::kPackedAvx2   ? GemmKernel::kPackedAvx2
                            : e.choice == GemmChoice::kPackedAvx512 ? GemmKernel::kPackedAvx512
                                                                    : GemmKernel::kAuto;
  if (forced != GemmKernel::kAuto) {
    SetGemmKernel(forced);
    EXPECT_EQ(Multiply(o), first);
  }
}

TEST_F(GemmPlanTest, ShapesAndStridesAreKeptApart) {
  Multiply(Make(64, 32, 48, 2));
  Multiply(Make(64, 33, 48, 3));
  Multiply(Make(64, 32, 48, 4));  // seen
  EXPECT_EQ(GemmPlan().size(), 2u);
}

TEST_F(GemmPlanTest, SpentBudgetFallsBackToTheFixedRuleUnmeasured) {
  GemmTuning tuning;
  tuning.enabled = true;
  tuning.budget_seconds = 0.0;
  SetGemmTuning(tuning);
  const Operands o = Make(80, 30, 40, 5);
  const std::vector<double> want = Reference(o);
  const std::vector<float> got = Multiply(o);
  for (std::size_t i = 0; i < want.size(); ++i) ASSERT_NEAR(got[i], want[i], 2e-4) << i;
  const std::vector<GemmPlanEntry> plan = GemmPlan();
  ASSERT_EQ(plan.size(), 1u);
  EXPECT_FALSE(plan.front().measured);
  EXPECT_TRUE(plan.front().seconds.empty());
  EXPECT_EQ(GemmTuningSeconds(), 0.0);
}

TEST_F(GemmPlanTest, LoadedChoiceIsUsedWithoutMeasuring) {
  const Operands o = Make(64, 24, 32, 6);
  GemmPlanEntry e;
  e.shape = {Trans::kNo, Trans::kNo, 64, 24, 32, 64, 32, 64};
  e.choice = GemmChoice::kReference;
  e.measured = true;
  ASSERT_EQ(LoadGemmPlan({e}), 1);
  const std::vector<float> planned = Multiply(o);
  EXPECT_EQ(GemmTuningSeconds(), 0.0);
  SetGemmKernel(GemmKernel::kReference);
  EXPECT_EQ(Multiply(o), planned);
}

// A forged or stale plan: a one-row kernel for a product of 2 rows, a kernel of an
// instruction set the CPU lacks, a shape that is no product. Each is refused, so the
// shape is measured as if no plan had been loaded.
TEST_F(GemmPlanTest, LoadRefusesChoicesTheProductOrTheCpuCannotRun) {
  GemmPlanEntry one_row;
  one_row.shape = {Trans::kNo, Trans::kNo, 2, 24, 32, 2, 32, 2};
  one_row.choice = GemmChoice::kOneRow;
  GemmPlanEntry empty = one_row;
  empty.shape.m = 0;
  empty.choice = GemmChoice::kReference;
  GemmPlanEntry duplicate = one_row;
  duplicate.choice = GemmChoice::kReference;
  std::vector<GemmPlanEntry> entries = {one_row, empty, duplicate, duplicate};
  int expected = 1;  // the first of the duplicates
  if (!GemmChoiceAvailable(GemmChoice::kPackedAvx512, 64)) {
    GemmPlanEntry wide = duplicate;
    wide.shape.m = 64;
    wide.shape.ldc = wide.shape.lda = 64;
    wide.choice = GemmChoice::kPackedAvx512;
    entries.push_back(wide);
  }
  EXPECT_EQ(LoadGemmPlan(entries), expected);
  ASSERT_EQ(GemmPlan().size(), 1u);
  EXPECT_EQ(GemmPlan().front().choice, GemmChoice::kReference);
}

TEST(GemmChoiceTest, NamesRoundTripAndOneRowIsOnlyForOneRow) {
  for (GemmChoice c : {GemmChoice::kReference, GemmChoice::kOneRow, GemmChoice::kPackedGeneric,
                       GemmChoice::kPackedAvx2, GemmChoice::kPackedAvx512}) {
    EXPECT_EQ(ParseGemmChoice(GemmChoiceName(c)), c) << GemmChoiceName(c);
  }
  EXPECT_FALSE(ParseGemmChoice("mkl").has_value());
  EXPECT_FALSE(GemmChoiceAvailable(GemmChoice::kOneRow, 2));
  EXPECT_TRUE(GemmChoiceAvailable(GemmChoice::kReference, 2));
  EXPECT_EQ(GemmChoiceAvailable(GemmChoice::kPackedAvx512, 8),
            CpuFeatures().avx512f && CpuFeatures().avx512dq && CpuFeatures().avx512vl);
}

}  // namespace
}  // namespace softarm::nn
