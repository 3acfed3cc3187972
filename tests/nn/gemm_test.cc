#include "libs/nn/gemm.h"

#include <gtest/gtest.h>

#include <random>
#include <vector>

namespace softarm::nn {
namespace {

TEST(GemmTest, AllTransposesMatchNaiveProduct) {
  const int m = 7, n = 5, k = 9;
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<float> u(-1, 1);
  for (Trans ta : {Trans::kNo, Trans::kYes}) {
    for (Trans tb : {Trans::kNo, Trans::kYes}) {
      const int lda = (ta == Trans::kNo ? m : k) + 2;  // padded strides
      const int ldb = (tb == Trans::kNo ? k : n) + 1;
      const int ldc = m + 3;
      std::vector<float> a(static_cast<std::size_t>(lda) * std::max(m, k)),
          b(static_cast<std::size_t>(ldb) * std::max(n, k)), c(static_cast<std::size_t>(ldc) * n);
      for (float& x : a) x = u(rng);
      for (float& x : b) x = u(rng);
      for (float& x : c) x = u(rng);
      std::vector<float> expected = c;
      auto at = [&](int i, int l) { return ta == Trans::kNo ? a[l * lda + i] : a[i * lda + l]; };
      auto bt = [&](int l, int j) { return tb == Trans::kNo ? b[j * ldb + l] : b[l * ldb + j]; };
      for (int j = 0; j < n; ++j) {
        for (int i = 0; i < m; ++i) {
          double sum = 0;
          for (int l = 0; l < k; ++l) sum += static_cast<double>(at(i, l)) * bt(l, j);
          expected[static_cast<std::size_t>(j * ldc + i)] =
              static_cast<float>(0.5 * sum + 0.25 * c[static_cast<std::size_t>(j * ldc + i)]);
        }
      }
      Gemm(ta, tb, m, n, k, 0.5f, a.data(), lda, b.data(), ldb, 0.25f, c.data(), ldc);
      for (int j = 0; j < n; ++j) {
        for (int i = 0; i < m; ++i) {
          EXPECT_NEAR(c[static_cast<std::size_t>(j * ldc + i)],
                      expected[static_cast<std::size_t>(j * ldc + i)], 1e-5);
        }
      }
    }
  }
}

TEST(GemmTest, CountsFlops) {
  std::vector<float> a(6, 1.0f), b(6, 1.0f), c(4, 0.0f);
  const std::uint64_t before = GemmFlopsThisThread();
  Gemm(Trans::kNo, Trans::kNo, 2, 2, 3, 1.0f, a.data(), 2, b.data(), 3, 0.0f, c.data(), 2);
  EXPECT_EQ(GemmFlopsThisThread() - before, 24u);
  EXPECT_FLOAT_EQ(c[0], 3.0f);
}

}  // namespace
}  // namespace softarm::nn
