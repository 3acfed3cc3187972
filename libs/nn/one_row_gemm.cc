#include "libs/nn/one_row_gemm.h"

#include <cstddef>
#include <vector>

#include "libs/nn/epilogue_store.h"

namespace softarm::nn {
namespace {

using internal::EpilogueScalar;

// alpha * sum + beta * old, then the epilogue of element (row, col).
inline float Finish(float sum, float* dst, int row, int col, float alpha, float beta,
                    const Epilogue& ep) {
  float v = alpha * sum;
  if (beta != 0.0f) v += beta * *dst;
  return EpilogueScalar(ep, v, row, col);
}

}  // namespace

#if defined(__x86_64__)
namespace {

// A thread-local buffer of at least `floats` floats that only grows.
float* Scratch(std::size_t floats) {
  thread_local std::vector<float> buffer;
  if (buffer.size() < floats) buffer.resize(floats);
  return buffer.data();
}

SOFTARM_NN_AVX2_INLINE float HorizontalSum(__m256 v) {
  const __m128 s = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
  const __m128 h = _mm_add_ps(s, _mm_movehl_ps(s, s));
  return _mm_cvtss_f32(_mm_add_ss(h, _mm_shuffle_ps(h, h, 1)));
}

// m = 1: C (1 x n) = w^T op(B) with w the k values of op(A)'s only row.
SOFTARM_NN_AVX2 void OneRow(Trans ta, Trans tb, int n, int k, float alpha, const float* a, int lda,
                            const float* b, int ldb, float beta, float* c, int ldc,
                            const Epilogue& ep) {
  const float* w = a;
  if (ta == Trans::kNo && lda != 1) {
    float* packed = Scratch(static_cast<std::size_t>(k));
    for (int l = 0; l < k; ++l) packed[l] = a[static_cast<std::ptrdiff_t>(l) * lda];
    w = packed;
  }
  if (tb == Trans::kNo) {
    // Column j of op(B) is contiguous: a dot product per column, 4 columns per pass so
    // that each load of w feeds 4 FMAs.
    int j = 0;
    for (; j + 4 <= n; j += 4) {
      const float* b0 = b + static_cast<std::ptrdiff_t>(j) * ldb;
      const float* b1 = b0 + ldb;
      const float* b2 = b1 + ldb;
      const float* b3 = b2 + ldb;
      __m256 s0 = _mm256_setzero_ps(), s1 = _mm256_setzero_ps();
      __m256 s2 = _mm256_setzero_ps(), s3 = _mm256_setzero_ps();
      int l = 0;
      for (; l + 8 <= k; l += 8) {
        const __m256 wv = _mm256_loadu_ps(w + l);
        s0 = _mm256_fmadd_ps(wv, _mm256_loadu_ps(b0 + l), s0);
        s1 = _mm256_fmadd_ps(wv, _mm256_loadu_ps(b1 + l), s1);
        s2 = _mm256_fmadd_ps(wv, _mm256_loadu_ps(b2 + l), s2);
        s3 = _mm256_fmadd_ps(wv, _mm256_loadu_ps(b3 + l), s3);
      }
      float sum[4] = {HorizontalSum(s0), HorizontalSum(s1), HorizontalSum(s2), HorizontalSum(s3)};
      for (; l < k; ++l) {
        sum[0] += w[l] * b0[l];
        sum[1] += w[l] * b1[l];
        sum[2] += w[l] * b2[l];
        sum[3] += w[l] * b3[l];
      }
      for (int jj = 0; jj < 4; ++jj) {
        float* dst = c + static_cast<std::ptrdiff_t>(j + jj) * ldc;
        *dst = Finish(sum[jj], dst, 0, j + jj, alpha, beta, ep);
      }
    }
    for (; j < n; ++j) {
      const float* bj = b + static_cast<std::ptrdiff_t>(j) * ldb;
      __m256 s = _mm256_setzero_ps();
      int l = 0;
      for (; l + 8 <= k; l += 8) {
        s = _mm256_fmadd_ps(_mm256_loadu_ps(w + l), _mm256_loadu_ps(bj + l), s);
      }
      float sum = HorizontalSum(s);
      for (; l < k; ++l) sum += w[l] * bj[l];
      float* dst = c + static_cast<std::ptrdiff_t>(j) * ldc;
      *dst = Finish(sum, dst, 0, j, alpha, beta, ep);
    }
    return;
  }
  // Row l of op(B) is contiguous over j: accumulate 32 columns of C in registers over l.
  int j = 0;
  for (; j + 32 <= n; j += 32) {
    __m256 s0 = _mm256_setzero_ps(), s1 = _mm256_setzero_ps();
    __m256 s2 = _mm256_setzero_ps(), s3 = _mm256_setzero_ps();
    for (int l = 0; l < k; ++l) {
      const float* row = b + static_cast<std::ptrdiff_t>(l) * ldb + j;
      const __m256 wl = _mm256_set1_ps(w[l]);
      s0 = _mm256_fmadd_ps(wl, _mm256_loadu_ps(row), s0);
      s1 = _mm256_fmadd_ps(wl, _mm256_loadu_ps(row + 8), s1);
      s2 = _mm256_fmadd_ps(wl, _mm256_loadu_ps(row + 16), s2);
      s3 = _mm256_fmadd_ps(wl, _mm256_loadu_ps(row + 24), s3);
    }
    alignas(32) float sum[32];
    _mm256_store_ps(sum, s0);
    _mm256_store_ps(sum + 8, s1);
    _mm256_store_ps(sum + 16, s2);
    _mm256_store_ps(sum + 24, s3);
    for (int jj = 0; jj < 32; ++jj) {
      float* dst = c + static_cast<std::ptrdiff_t>(j + jj) * ldc;
      *dst = Finish(sum[jj], dst, 0, j + jj, alpha, beta, ep);
    }
  }
  for (; j + 8 <= n; j += 8) {
    __m256 s = _mm256_setzero_ps();
    for (int l = 0; l < k; ++l) {
      s = _mm256_fmadd_ps(_mm256_set1_ps(w[l]),
                          _mm256_loadu_ps(b + static_cast<std::ptrdiff_t>(l) * ldb + j), s);
    }
    alignas(32) float sum[8];
    _mm256_store_ps(sum, s);
    for (int jj = 0; jj < 8; ++jj) {
      float* dst = c + static_cast<std::ptrdiff_t>(j + jj) * ldc;
      *dst = Finish(sum[jj], dst, 0, j + jj, alpha, beta, ep);
    }
  }
  for (; j < n; ++j) {
    float sum = 0.0f;
    for (int l = 0; l < k; ++l) sum += w[l] * b[static_cast<std::ptrdiff_t>(l) * ldb + j];
    float* dst = c + static_cast<std::ptrdiff_t>(j) * ldc;
    *dst = Finish(sum, dst, 0, j, alpha, beta, ep);
  }
}

}  // namespace

void OneRowGemm(Trans trans_a, Trans trans_b, int n, int k, float alpha, const float* a, int lda,
                const float* b, int ldb, float beta, float* c, int ldc, const Epilogue& epilogue) {
  OneRow(trans_a, trans_b, n, k, alpha, a, lda, b, ldb, beta, c, ldc, epilogue);
}

#else  // !__x86_64__: callers only come here on x86 with AVX2; a plain loop elsewhere.

void OneRowGemm(Trans trans_a, Trans trans_b, int n, int k, float alpha, const float* a, int lda,
                const float* b, int ldb, float beta, float* c, int ldc, const Epilogue& epilogue) {
  for (int j = 0; j < n; ++j) {
    float sum = 0.0f;
    for (int l = 0; l < k; ++l) {
      const float x = trans_a == Trans::kNo ? a[static_cast<std::ptrdiff_t>(l) * lda] : a[l];
      const float y = trans_b == Trans::kNo ? b[static_cast<std::ptrdiff_t>(j) * ldb + l]
                                            : b[static_cast<std::ptrdiff_t>(l) * ldb + j];
      sum += x * y;
    }
    float* dst = c + static_cast<std::ptrdiff_t>(j) * ldc;
    *dst = Finish(sum, dst, 0, j, alpha, beta, epilogue);
  }
}

#endif

}  // namespace softarm::nn
