// The packed GEMM (libs/nn/packed_gemm.h) against a double-precision triple loop, for
// every transpose, edge shapes (m, n, k not multiples of the 16 x 6 and 32 x 12 tiles,
// several k blocks, the transposed path for few rows), alpha/beta, padded strides, each
// fused epilogue, every micro-kernel family (AVX-512 and AVX2 where the CPU has them,
// skipped with the reason where not, and the portable one), and
// the bf16 numerics (inputs rounded to nearest even, fp32 accumulation); and the one-row
// kernel of libs/nn/one_row_gemm.h.
#include "libs/nn/packed_gemm.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "libs/nn/bf16.h"
#include "libs/nn/cpu_features.h"
#include "libs/nn/gemm.h"
#include "libs/nn/one_row_gemm.h"

namespace softarm::nn {
namespace {

struct Problem {
  Trans ta = Trans::kNo, tb = Trans::kNo;
  int m = 0, n = 0, k = 0;
  int lda = 0, ldb = 0, ldc = 0;
  std::vector<float> a, b, c;
};

Problem MakeProblem(Trans ta, Trans tb, int m, int n, int k, std::uint64_t seed) {
  Problem p;
  p.ta = ta;
  p.tb = tb;
  p.m = m;
  p.n = n;
  p.k = k;
  p.lda = (ta == Trans::kNo ? m : k) + 3;
  p.ldb = (tb == Trans::kNo ? k : n) + 1;
  p.ldc = m + 2;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  p.a.resize(static_cast<std::size_t>(p.lda) * (ta == Trans::kNo ? k : m));
  p.b.resize(static_cast<std::size_t>(p.ldb) * (tb == Trans::kNo ? n : k));
  p.c.resize(static_cast<std::size_t>(p.ldc) * n);
  for (float& x : p.a) x = u(rng);
  for (float& x : p.b) x = u(rng);
  for (float& x : p.c) x = u(rng);
  return p;
}

// alpha op(A) op(B) + beta C in double, inputs optionally rounded to bf16 first.
std::vector<double> Reference(const Problem& p, float alpha, float beta, bool bf16) {
  auto r = [bf16](float x) { return static_cast<double>(bf16 ? RoundToBf16(x) : x); };
  auto at = [&](int i, int l) {
    return r(p.ta == Trans::kNo ? p.a[static_cast<std::size_t>(l) * p.lda + i]
                                : p.a[static_cast<std::size_t>(i) * p.lda + l]);
  };
  auto bt = [&](int l, int j) {
    return r(p.tb == Trans::kNo ? p.b[static_cast<std::size_t>(j) * p.ldb + l]
                                : p.b[static_cast<std::size_t>(l) * p.ldb + j]);
  };
  std::vector<double> out(p.c.size());
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = p.c[i];
  for (int j = 0; j < p.n; ++j) {
    for (int i = 0; i < p.m; ++i) {
      double sum = 0.0;
      for (int l = 0; l < p.k; ++l) sum += at(i, l) * bt(l, j);
      double& c = out[static_cast<std::size_t>(j) * p.ldc + i];
      c = alpha * sum + (beta == 0.0f ? 0.0 : beta * c);
    }
  }
  return out;
}

// Tolerance of an fp32 dot product of length k over values in [-1, 1].
double Tolerance(int k) { return 2e-6 * std::max(k, 1) + 1e-6; }

void ExpectNear(const Problem& p, const std::vector<float>& got, const std::vector<double>& want,
                double tol, const char* what) {
  for (int j = 0; j < p.n; ++j) {
    for (int i = 0; i < p.ldc; ++i) {
      const std::size_t idx = static_cast<std::size_t>(j) * p.ldc + i;
      if (i >= p.m) {
        // Padding rows of C are never written.
        ASSERT_EQ(got[idx], p.c[idx]) << what << " wrote outside C at row " << i;
        continue;
      }
      ASSERT_NEAR(got[idx], want[idx], tol)
          << what << " m=" << p.m << " n=" << p.n << " k=" << p.k << " at (" << i << "," << j
          << ") ta=" << (p.ta == Trans::kYes) << " tb=" << (p.tb == Trans::kYes);
    }
  }
}

// An epilogue with random bias and aux for p, and what C should hold after the product
// and that epilogue, from the double reference and the separate pass (ApplyEpilogue).
struct EpilogueCase {
  std::vector<float> bias, aux, want;
  Epilogue ep;
};

EpilogueCase MakeEpilogueCase(const Problem& p, EpilogueOp op, std::uint64_t seed) {
  EpilogueCase e;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  e.bias.resize(static_cast<std::size_t>(p.m));
  e.aux.resize(p.c.size());
  for (float& x : e.bias) x = u(rng);
  for (float& x : e.aux) x = op == EpilogueOp::kReluGrad ? std::max(u(rng), 0.0f) : u(rng);
  e.ep.op = op;
  e.ep.bias = e.bias.data();
  e.ep.aux = e.aux.data();
  e.ep.ld_aux = p.ldc;
  const std::vector<double> product = Reference(p, 1.0f, 0.0f, false);
  e.want.resize(p.c.size());
  for (std::size_t i = 0; i < e.want.size(); ++i) e.want[i] = static_cast<float>(product[i]);
  ApplyEpilogue(e.ep, e.want.data(), p.ldc, p.m, p.n);
  return e;
}

class PackedGemmTest : public ::testing::TestWithParam<PackedIsa> {
 protected:
  void SetUp() override {
    if (!PackedIsaAvailable(GetParam())) {
      GTEST_SKIP() << PackedIsaName(GetParam()) << " needs an instruction set this CPU lacks ("
                   << CpuFeatureList() << ")";
    }
    ForcePackedIsa(GetParam());
  }
  void TearDown() override { ForcePackedIsa(std::nullopt); }
};

TEST_P(PackedGemmTest, MatchesDoubleReferenceOnEdgeShapes) {
  // n % 6 from 0 to 5: the last B panel takes the 2- or 4-column kernel when it holds at
  // most 4 columns, with whole (m % 16 = 0) and partial row tiles.
  const int shapes[][3] = {{1, 1, 1},     {16, 6, 8},   {17, 7, 9},     {33, 13, 15},  {6, 256, 40},
                           {1, 200, 33},  {40, 1, 21},  {129, 31, 300}, {50, 20, 600}, {48, 10, 20},
                           {20, 9, 17},   {64, 4, 32},  {32, 128, 256}, {31, 2, 40},   {16, 3, 600},
                           {400, 25, 33}, {96, 12, 16}, {48, 36, 7}};
  std::uint64_t seed = 1;
  for (const auto& s : shapes) {
    for (Trans ta : {Trans::kNo, Trans::kYes}) {
      for (Trans tb : {Trans::kNo, Trans::kYes}) {
        for (const auto& [alpha, beta] : {std::pair{1.0f, 0.0f}, std::pair{0.5f, 0.25f}}) {
          Problem p = MakeProblem(ta, tb, s[0], s[1], s[2], seed++);
          const std::vector<double> want = Reference(p, alpha, beta, false);
          std::vector<float> c = p.c;
          PackedGemm(ta, tb, p.m, p.n, p.k, alpha, p.a.data(), p.lda, p.b.data(), p.ldb, beta,
                     c.data(), p.ldc, Epilogue{}, Precision::kFp32);
          ExpectNear(p, c, want, Tolerance(p.k), "fp32");
        }
      }
    }
  }
}

// The last panel's narrow kernel runs the same FMAs per element as the 6-column one:
// the first 128 columns of a 132-column product (22 full panels) equal the 128-column
// product (21 full panels and one of 2 columns) bit for bit, with an epilogue.
TEST_P(PackedGemmTest, NarrowLastPanelIsBitIdenticalToTheFullKernel) {
  for (int narrow : {128, 124}) {
    Problem wide = MakeProblem(Trans::kNo, Trans::kNo, 48, 132, 300, 77);
    const EpilogueCase e = MakeEpilogueCase(wide, EpilogueOp::kBiasRelu, 78);
    std::vector<float> full = wide.c, part = wide.c;
    PackedGemm(wide.ta, wide.tb, wide.m, 132, wide.k, 1.0f, wide.a.data(), wide.lda, wide.b.data(),
               wide.ldb, 0.0f, full.data(), wide.ldc, e.ep, Precision::kFp32);
    PackedGemm(wide.ta, wide.tb, wide.m, narrow, wide.k, 1.0f, wide.a.data(), wide.lda,
               wide.b.data(), wide.ldb, 0.0f, part.data(), wide.ldc, e.ep, Precision::kFp32);
    for (int j = 0; j < narrow; ++j) {
      for (int i = 0; i < wide.m; ++i) {
        const std::size_t idx = static_cast<std::size_t>(j) * wide.ldc + i;
        ASSERT_EQ(part[idx], full[idx]) << "n=" << narrow << " at (" << i << "," << j << ")";
      }
    }
  }
}

// A column-major A is read in place (lda an odd number of cache lines, or not whole
// lines) or packed first (lda 256 or 512, whose k steps alias in L1; partial panels).
// Both run the same FMAs per element: the same A stored at each stride gives the same
// bits, and matches the double reference.
TEST_P(PackedGemmTest, ColumnMajorAGivesTheSameBitsAtEveryStride) {
  std::uint64_t seed = 300;
  for (int m : {256, 250, 40}) {
    for (int n : {6, 7, 128}) {
      const int k = 300;  // two k blocks
      Problem p = MakeProblem(Trans::kNo, Trans::kNo, m, n, k, seed++);
      const std::vector<double> want = Reference(p, 1.0f, 0.0f, false);
      std::vector<std::vector<float>> results;
      for (int lda : {256, 272, 263, m, 512}) {
        std::vector<float> a(static_cast<std::size_t>(lda) * k);
        for (int l = 0; l < k; ++l) {
          for (int i = 0; i < m; ++i) {
            a[static_cast<std::size_t>(l) * lda + i] = p.a[static_cast<std::size_t>(l) * p.lda + i];
          }
        }
        std::vector<float> c = p.c;
        PackedGemm(p.ta, p.tb, m, n, k, 1.0f, a.data(), lda, p.b.data(), p.ldb, 0.0f, c.data(),
                   p.ldc, Epilogue{}, Precision::kFp32);
        ExpectNear(p, c, want, Tolerance(k), "column-major A");
        results.push_back(std::move(c));
      }
      for (std::size_t r = 1; r < results.size(); ++r) {
        ASSERT_EQ(results[r], results[0]) << "m=" << m << " n=" << n << " stride #" << r;
      }
    }
  }
}

TEST_P(PackedGemmTest, BetaZeroIgnoresWhatCHeld) {
  Problem p = MakeProblem(Trans::kNo, Trans::kNo, 20, 9, 7, 3);
  std::fill(p.c.begin(), p.c.end(), std::numeric_limits<float>::quiet_NaN());
  PackedGemm(p.ta, p.tb, p.m, p.n, p.k, 1.0f, p.a.data(), p.lda, p.b.data(), p.ldb, 0.0f,
             p.c.data(), p.ldc, Epilogue{}, Precision::kFp32);
  for (int j = 0; j < p.n; ++j) {
    for (int i = 0; i < p.m; ++i) EXPECT_TRUE(std::isfinite(p.c[j * p.ldc + i]));
  }
}

// Each fused epilogue equals the product followed by ApplyEpilogue (the reference path's
// separate pass), on full tiles, edge tiles and the transposed path (m = 6).
TEST_P(PackedGemmTest, FusedEpiloguesEqualTheSeparatePass) {
  const EpilogueOp ops[] = {EpilogueOp::kBias, EpilogueOp::kBiasRelu, EpilogueOp::kBiasTanh,
                            EpilogueOp::kReluGrad, EpilogueOp::kTanhGrad};
  const int shapes[][3] = {{64, 48, 40},   {37, 11, 19},  {6, 96, 30},
                           {400, 36, 400}, {64, 130, 40}, {32, 128, 20}};
  std::uint64_t seed = 100;
  for (const auto& s : shapes) {
    for (EpilogueOp op : ops) {
      Problem p = MakeProblem(Trans::kYes, Trans::kNo, s[0], s[1], s[2], seed++);
      const EpilogueCase e = MakeEpilogueCase(p, op, seed);
      const std::vector<float>& want = e.want;
      std::vector<float> c = p.c;
      PackedGemm(p.ta, p.tb, p.m, p.n, p.k, 1.0f, p.a.data(), p.lda, p.b.data(), p.ldb, 0.0f,
                 c.data(), p.ldc, e.ep, Precision::kFp32);
      for (int j = 0; j < p.n; ++j) {
        for (int i = 0; i < p.m; ++i) {
          const std::size_t idx = static_cast<std::size_t>(j) * p.ldc + i;
          ASSERT_NEAR(c[idx], want[idx], Tolerance(p.k))
              << "op " << static_cast<int>(op) << " m=" << p.m << " at (" << i << "," << j << ")";
        }
      }
    }
  }
}

TEST_P(PackedGemmTest, Bf16RoundsInputsAndAccumulatesInFp32) {
  if (CpuFeatures().avx512bf16 && GetParam() == PackedIsa::kAvx512) {
    GTEST_SKIP() << "covered by Avx512Bf16KernelMatchesTheReferenceNumerics";
  }
  std::uint64_t seed = 7;
  for (const auto& s : {std::array{33, 13, 15}, std::array{64, 256, 400}, std::array{6, 40, 70}}) {
    for (Trans ta : {Trans::kNo, Trans::kYes}) {
      Problem p = MakeProblem(ta, Trans::kYes, s[0], s[1], s[2], seed++);
      const std::vector<double> want = Reference(p, 1.0f, 0.0f, true);
      const std::vector<double> fp32 = Reference(p, 1.0f, 0.0f, false);
      std::vector<float> c = p.c;
      PackedGemm(p.ta, p.tb, p.m, p.n, p.k, 1.0f, p.a.data(), p.lda, p.b.data(), p.ldb, 0.0f,
                 c.data(), p.ldc, Epilogue{}, Precision::kBf16);
      ExpectNear(p, c, want, Tolerance(p.k), "bf16");
      // And it really is not fp32: bf16 rounding moves results by ~2^-9 relative.
      double max_diff = 0.0;
      for (int j = 0; j < p.n; ++j) {
        for (int i = 0; i < p.m; ++i) {
          const std::size_t idx = static_cast<std::size_t>(j) * p.ldc + i;
          max_diff = std::max(max_diff, std::abs(c[idx] - fp32[idx]));
        }
      }
      EXPECT_GT(max_diff, 10 * Tolerance(p.k));
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Kernels, PackedGemmTest,
                         ::testing::Values(PackedIsa::kAvx512, PackedIsa::kAvx2,
                                           PackedIsa::kPortable),
                         [](const ::testing::TestParamInfo<PackedIsa>& info) {
                           switch (info.param) {
                             case PackedIsa::kAvx512:
                               return "Avx512";
                             case PackedIsa::kAvx2:
                               return "Avx2";
                             case PackedIsa::kPortable:
                               break;
                           }
                           return "Portable";
                         });

// The vdpbf16ps kernel may add in a different order and flushes bf16 denormals; on these
// inputs (no denormals) it must agree with the reference to fp32 rounding. Runs only
// where the CPU has AVX512_BF16.
TEST(PackedGemmBf16Test, Avx512Bf16KernelMatchesTheReferenceNumerics) {
  if (!CpuFeatures().avx512bf16) GTEST_SKIP() << "this CPU has no AVX512_BF16";
  EXPECT_STREQ(PackedKernelName(Precision::kBf16), "avx512bf16_32x12");
  std::uint64_t seed = 11;
  for (const auto& s : {std::array{33, 13, 15}, std::array{64, 256, 401}, std::array{6, 40, 70}}) {
    for (Trans ta : {Trans::kNo, Trans::kYes}) {
      for (Trans tb : {Trans::kNo, Trans::kYes}) {
        Problem p = MakeProblem(ta, tb, s[0], s[1], s[2], seed++);
        const std::vector<double> want = Reference(p, 0.5f, 0.25f, true);
        std::vector<float> c = p.c;
        PackedGemm(p.ta, p.tb, p.m, p.n, p.k, 0.5f, p.a.data(), p.lda, p.b.data(), p.ldb, 0.25f,
                   c.data(), p.ldc, Epilogue{}, Precision::kBf16);
        ExpectNear(p, c, want, Tolerance(p.k), "avx512bf16");
      }
    }
  }
}

// The vdpbf16ps kernel fuses each epilogue into its store: the bf16 product followed by
// the separate pass, on full and edge tiles (m = 48: a 16-row last panel; n % 12 = 4, 8)
// and the transposed path for few rows (m = 6).
TEST(PackedGemmBf16Test, Avx512Bf16KernelFusesEveryEpilogue) {
  if (!CpuFeatures().avx512bf16) GTEST_SKIP() << "this CPU has no AVX512_BF16";
  const EpilogueOp ops[] = {EpilogueOp::kBias, EpilogueOp::kBiasRelu, EpilogueOp::kBiasTanh,
                            EpilogueOp::kReluGrad, EpilogueOp::kTanhGrad};
  std::uint64_t seed = 60;
  for (const auto& s : {std::array{64, 48, 40}, std::array{48, 44, 19}, std::array{6, 96, 30},
                        std::array{400, 32, 400}}) {
    for (EpilogueOp op : ops) {
      Problem p = MakeProblem(Trans::kNo, Trans::kNo, s[0], s[1], s[2], seed++);
      EpilogueCase e = MakeEpilogueCase(p, op, seed);
      const std::vector<double> product = Reference(p, 1.0f, 0.0f, true);
      for (std::size_t i = 0; i < e.want.size(); ++i) e.want[i] = static_cast<float>(product[i]);
      ApplyEpilogue(e.ep, e.want.data(), p.ldc, p.m, p.n);
      std::vector<float> c = p.c;
      PackedGemm(p.ta, p.tb, p.m, p.n, p.k, 1.0f, p.a.data(), p.lda, p.b.data(), p.ldb, 0.0f,
                 c.data(), p.ldc, e.ep, Precision::kBf16);
      for (int j = 0; j < p.n; ++j) {
        for (int i = 0; i < p.m; ++i) {
          const std::size_t idx = static_cast<std::size_t>(j) * p.ldc + i;
          ASSERT_NEAR(c[idx], e.want[idx], Tolerance(p.k))
              << "op " << static_cast<int>(op) << " m=" << p.m << " at (" << i << "," << j << ")";
        }
      }
    }
  }
}

TEST(Bf16Test, RoundsToNearestEven) {
  EXPECT_EQ(RoundToBf16(1.0f), 1.0f);
  // 1 + 2^-8 lies halfway between 1 and 1 + 2^-7: ties go to the even mantissa (1).
  EXPECT_EQ(RoundToBf16(1.0f + std::ldexp(1.0f, -8)), 1.0f);
  // 1 + 3 * 2^-8 lies halfway between 1 + 2^-7 (odd) and 1 + 2^-6 (even).
  EXPECT_EQ(RoundToBf16(1.0f + 3 * std::ldexp(1.0f, -8)), 1.0f + std::ldexp(1.0f, -6));
  // Just above the tie rounds up.
  EXPECT_EQ(RoundToBf16(std::nextafter(1.0f + std::ldexp(1.0f, -8), 2.0f)),
            1.0f + std::ldexp(1.0f, -7));
  EXPECT_EQ(RoundToBf16(-1.0f - std::ldexp(1.0f, -8)), -1.0f);
  EXPECT_EQ(RoundToBf16(0.0f), 0.0f);
  EXPECT_TRUE(std::signbit(RoundToBf16(-0.0f)));
  EXPECT_EQ(RoundToBf16(std::numeric_limits<float>::infinity()),
            std::numeric_limits<float>::infinity());
  EXPECT_EQ(RoundToBf16(std::numeric_limits<float>::max()), std::numeric_limits<float>::infinity());
  EXPECT_TRUE(std::isnan(RoundToBf16(std::numeric_limits<float>::quiet_NaN())));
  EXPECT_TRUE(std::isnan(RoundToBf16(std::numeric_limits<float>::signaling_NaN())));
  // Every result has its low 16 bits clear and is within half a bf16 ulp (2^-8 relative).
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<float> u(-1000.0f, 1000.0f);
  for (int i = 0; i < 10000; ++i) {
    const float x = u(rng);
    const float r = RoundToBf16(x);
    EXPECT_EQ(std::bit_cast<std::uint32_t>(r) & 0xffffu, 0u);
    EXPECT_LE(std::abs(r - x), std::abs(x) * std::ldexp(1.0f, -8));
  }
}

// The one-row kernel (libs/nn/one_row_gemm.h), m = 1: every transpose, n around its
// 4-column and 32-column blocks, k around the vector width, alpha/beta, padded and unit
// strides, each epilogue; rows of C past the first are never written.
class OneRowGemmTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!(CpuFeatures().avx2 && CpuFeatures().fma)) {
      GTEST_SKIP() << "the one-row kernel needs AVX2+FMA, which this CPU lacks";
    }
  }
  static void Run(const Problem& p, float alpha, float beta, std::vector<float>& c,
                  const Epilogue& ep = {}) {
    OneRowGemm(p.ta, p.tb, p.n, p.k, alpha, p.a.data(), p.lda, p.b.data(), p.ldb, beta, c.data(),
               p.ldc, ep);
  }
};

TEST_F(OneRowGemmTest, MatchesDoubleReference) {
  std::uint64_t seed = 500;
  for (int n : {1, 3, 4, 5, 8, 9, 31, 32, 33, 77}) {
    for (int k : {0, 1, 7, 8, 9, 33, 256}) {
      for (Trans ta : {Trans::kNo, Trans::kYes}) {
        for (Trans tb : {Trans::kNo, Trans::kYes}) {
          for (const auto& [alpha, beta] : {std::pair{1.0f, 0.0f}, std::pair{0.5f, 0.25f}}) {
            Problem p = MakeProblem(ta, tb, 1, n, k, seed++);
            const std::vector<double> want = Reference(p, alpha, beta, false);
            std::vector<float> c = p.c;
            Run(p, alpha, beta, c);
            ExpectNear(p, c, want, Tolerance(p.k), "one row");
          }
        }
      }
    }
  }
  // Unit strides, as the networks call it (the weight row and C read in place).
  for (Trans tb : {Trans::kNo, Trans::kYes}) {
    Problem p = MakeProblem(Trans::kNo, tb, 1, 40, 64, 7);
    p.lda = 1;
    p.ldc = 1;
    p.c.resize(40);
    const std::vector<double> want = Reference(p, 1.0f, 0.0f, false);
    std::vector<float> c = p.c;
    Run(p, 1.0f, 0.0f, c);
    ExpectNear(p, c, want, Tolerance(p.k), "one row, unit strides");
  }
}

TEST_F(OneRowGemmTest, FusedEpiloguesEqualTheSeparatePass) {
  const EpilogueOp ops[] = {EpilogueOp::kBias, EpilogueOp::kBiasRelu, EpilogueOp::kBiasTanh,
                            EpilogueOp::kReluGrad, EpilogueOp::kTanhGrad};
  std::uint64_t seed = 900;
  for (int n : {45, 128}) {
    for (Trans tb : {Trans::kNo, Trans::kYes}) {
      for (EpilogueOp op : ops) {
        Problem p = MakeProblem(Trans::kNo, tb, 1, n, 100, seed++);
        const EpilogueCase e = MakeEpilogueCase(p, op, seed);
        const std::vector<float>& want = e.want;
        std::vector<float> c = p.c;
        Run(p, 1.0f, 0.0f, c, e.ep);
        for (int j = 0; j < p.n; ++j) {
          const std::size_t idx = static_cast<std::size_t>(j) * p.ldc;
          ASSERT_NEAR(c[idx], want[idx], Tolerance(p.k))
              << "op " << static_cast<int>(op) << " n=" << n << " at column " << j;
        }
      }
    }
  }
}

TEST_F(OneRowGemmTest, BetaZeroIgnoresWhatCHeld) {
  for (Trans tb : {Trans::kNo, Trans::kYes}) {
    Problem p = MakeProblem(Trans::kYes, tb, 1, 40, 100, 3);
    std::fill(p.c.begin(), p.c.end(), std::numeric_limits<float>::quiet_NaN());
    Run(p, 1.0f, 0.0f, p.c);
    for (int j = 0; j < p.n; ++j) EXPECT_TRUE(std::isfinite(p.c[j * p.ldc]));
  }
}

// kAuto sends one-row products to this kernel and agrees with the reference backend on
// the critic's output-layer shapes.
TEST_F(OneRowGemmTest, AutoKernelAgreesWithTheReferenceBackend) {
  const int shapes[][2] = {{128, 256}, {256, 128}, {256, 400}, {400, 256}};
  std::uint64_t seed = 40;
  for (const auto& s : shapes) {
    for (Trans tb : {Trans::kNo, Trans::kYes}) {
      Problem p = MakeProblem(Trans::kNo, tb, 1, s[0], s[1], seed++);
      std::vector<float> one_row = p.c, reference = p.c;
      SetGemmKernel(GemmKernel::kAuto);
      Gemm(p.ta, p.tb, p.m, p.n, p.k, 1.0f, p.a.data(), p.lda, p.b.data(), p.ldb, 0.0f,
           one_row.data(), p.ldc);
      SetGemmKernel(GemmKernel::kReference);
      Gemm(p.ta, p.tb, p.m, p.n, p.k, 1.0f, p.a.data(), p.lda, p.b.data(), p.ldb, 0.0f,
           reference.data(), p.ldc);
      SetGemmKernel(GemmKernel::kAuto);
      for (std::size_t i = 0; i < one_row.size(); ++i) {
        ASSERT_NEAR(one_row[i], reference[i], Tolerance(p.k)) << "n=" << p.n << " k=" << p.k;
      }
    }
  }
}

// Without tuning, kAuto's fixed rule runs the widest packed family the CPU has.
TEST(GemmKernelTest, AutoPicksTheWidestPackedFamilyWhereTheCpuHasAvx2) {
  SetGemmKernel(GemmKernel::kAuto);
  const bool avx2 = CpuFeatures().avx2 && CpuFeatures().fma;
  const std::string widest = PackedIsaAvailable(PackedIsa::kAvx512) ? "packed_avx512_32x12"
                             : avx2                                 ? "packed_avx2_16x6"
                                                                    : "packed_generic_16x6";
  EXPECT_EQ(GemmKernelName().rfind(avx2 ? widest + "+" : BlasBackendName(), 0), 0u)
      << GemmKernelName();
  SetGemmKernel(GemmKernel::kPacked);
  EXPECT_EQ(GemmKernelName(), widest);
  SetGemmKernel(GemmKernel::kReference);
  EXPECT_EQ(GemmKernelName(), BlasBackendName());
  SetGemmKernel(GemmKernel::kAuto);
}

}  // namespace
}  // namespace softarm::nn
