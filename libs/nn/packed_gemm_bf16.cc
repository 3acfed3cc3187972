#include "libs/nn/packed_gemm_bf16.h"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "libs/nn/bf16.h"

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace softarm::nn {

#if defined(__x86_64__)
namespace {

// 32 rows (two 16-lane vectors of bf16 pairs) x 8 columns: 16 accumulators.
constexpr int kMr = 32;
constexpr int kNr = 8;
constexpr int kKc = 512;  // k per block (256 pairs)
constexpr int kMc = 128;

#define SOFTARM_BF16 __attribute__((target("avx512f,avx512bw,avx512vl,avx512bf16")))

// op(A) rows [i0, i0 + mc) x k [l0, l0 + kc) as bf16 pairs: panel q, pair p, row r at
// out[(q * kp + p) * 64 + 2 r + h] = bf16(op(A)(i0 + 32 q + r, l0 + 2 p + h)).
void PackA(Trans ta, const float* a, int lda, int i0, int mc, int l0, int kc, std::uint16_t* out) {
  const int kp = (kc + 1) / 2;
  auto at = [&](int i, int l) -> float {
    return ta == Trans::kNo ? a[static_cast<std::ptrdiff_t>(l) * lda + i]
                            : a[static_cast<std::ptrdiff_t>(i) * lda + l];
  };
  for (int ip = 0; ip < mc; ip += kMr) {
    const int rows = std::min(kMr, mc - ip);
    std::uint16_t* dst = out + static_cast<std::ptrdiff_t>(ip / kMr) * kp * 2 * kMr;
    for (int p = 0; p < kp; ++p) {
      for (int r = 0; r < kMr; ++r) {
        for (int h = 0; h < 2; ++h) {
          const int l = 2 * p + h;
          dst[(p * kMr + r) * 2 + h] =
              r < rows && l < kc ? Bf16Bits(at(i0 + ip + r, l0 + l)) : std::uint16_t{0};
        }
      }
    }
  }
}

// op(B) k [l0, l0 + kc) x columns [j0, j0 + nc): panel q, pair p, column c at
// out[(q * kp + p) * 16 + 2 c + h] = bf16(op(B)(l0 + 2 p + h, j0 + 8 q + c)).
void PackB(Trans tb, const float* b, int ldb, int l0, int kc, int j0, int nc, std::uint16_t* out) {
  const int kp = (kc + 1) / 2;
  auto at = [&](int l, int j) -> float {
    return tb == Trans::kNo ? b[static_cast<std::ptrdiff_t>(j) * ldb + l]
                            : b[static_cast<std::ptrdiff_t>(l) * ldb + j];
  };
  for (int jp = 0; jp < nc; jp += kNr) {
    const int cols = std::min(kNr, nc - jp);
    std::uint16_t* dst = out + static_cast<std::ptrdiff_t>(jp / kNr) * kp * 2 * kNr;
    for (int p = 0; p < kp; ++p) {
      for (int cc = 0; cc < kNr; ++cc) {
        for (int h = 0; h < 2; ++h) {
          const int l = 2 * p + h;
          dst[(p * kNr + cc) * 2 + h] =
              cc < cols && l < kc ? Bf16Bits(at(l0 + l, j0 + jp + cc)) : std::uint16_t{0};
        }
      }
    }
  }
}

SOFTARM_BF16 void Kernel(int kp, const std::uint16_t* a, const std::uint16_t* b, float* c, int ldc,
                         int mr, int nr, float alpha, float beta) {
  __m512 acc[kNr][2];
  for (int j = 0; j < kNr; ++j) acc[j][0] = acc[j][1] = _mm512_setzero_ps();
  for (int p = 0; p < kp; ++p) {
    const __m512bh a0 = (__m512bh)_mm512_load_si512(a);
    const __m512bh a1 = (__m512bh)_mm512_load_si512(a + 32);
    const auto* bw = reinterpret_cast<const std::int32_t*>(b);
#pragma GCC unroll 8
    for (int j = 0; j < kNr; ++j) {
      const __m512bh bv = (__m512bh)_mm512_set1_epi32(bw[j]);
      acc[j][0] = _mm512_dpbf16_ps(acc[j][0], a0, bv);
      acc[j][1] = _mm512_dpbf16_ps(acc[j][1], a1, bv);
    }
    a += 2 * kMr;
    b += 2 * kNr;
  }
  alignas(64) float tile[kMr * kNr];
  for (int j = 0; j < kNr; ++j) {
    _mm512_store_ps(tile + j * kMr, acc[j][0]);
    _mm512_store_ps(tile + j * kMr + 16, acc[j][1]);
  }
  for (int j = 0; j < nr; ++j) {
    float* col = c + static_cast<std::ptrdiff_t>(j) * ldc;
    for (int i = 0; i < mr; ++i) {
      float v = alpha * tile[j * kMr + i];
      if (beta != 0.0f) v += beta * col[i];
      col[i] = v;
    }
  }
}

std::uint16_t* Scratch(std::vector<std::uint16_t>& buffer, std::size_t n) {
  constexpr std::size_t kAlign = 64 / sizeof(std::uint16_t);
  if (buffer.size() < n + kAlign) buffer.resize(n + kAlign);
  std::uint16_t* base = buffer.data();
  const auto misalign = (reinterpret_cast<std::uintptr_t>(base) / sizeof(std::uint16_t)) % kAlign;
  return base + (kAlign - misalign) % kAlign;
}

}  // namespace

void PackedGemmBf16Avx512(Trans trans_a, Trans trans_b, int m, int n, int k, float alpha,
                          const float* a, int lda, const float* b, int ldb, float beta, float* c,
                          int ldc, const Epilogue& epilogue) {
  thread_local std::vector<std::uint16_t> a_buffer, b_buffer;
  const int k_blocks = (k + kKc - 1) / kKc;
  int kcb = (k + k_blocks - 1) / k_blocks;
  kcb += kcb % 2;  // whole pairs, except possibly the last block
  const int kpb = kcb / 2;
  std::uint16_t* a_pack = Scratch(a_buffer, static_cast<std::size_t>(kMc) * 2 * kpb);
  std::uint16_t* b_pack =
      Scratch(b_buffer, static_cast<std::size_t>((n + kNr - 1) / kNr * kNr) * 2 * kpb);
  for (int pc = 0; pc < k; pc += kcb) {
    const int kc = std::min(kcb, k - pc);
    const int kp = (kc + 1) / 2;
    PackB(trans_b, b, ldb, pc, kc, 0, n, b_pack);
    const float beta_block = pc == 0 ? beta : 1.0f;
    for (int ic = 0; ic < m; ic += kMc) {
      const int mc = std::min(kMc, m - ic);
      PackA(trans_a, a, lda, ic, mc, pc, kc, a_pack);
      for (int jr = 0; jr < n; jr += kNr) {
        for (int ir = 0; ir < mc; ir += kMr) {
          Kernel(kp, a_pack + static_cast<std::ptrdiff_t>(ir / kMr) * kp * 2 * kMr,
                 b_pack + static_cast<std::ptrdiff_t>(jr / kNr) * kp * 2 * kNr,
                 c + static_cast<std::ptrdiff_t>(jr) * ldc + ic + ir, ldc, std::min(kMr, mc - ir),
                 std::min(kNr, n - jr), alpha, beta_block);
        }
      }
    }
  }
  ApplyEpilogue(epilogue, c, ldc, m, n);
}

#else  // not x86-64: never called (CpuFeatures() reports no AVX512_BF16)

void PackedGemmBf16Avx512(Trans, Trans, int, int, int, float, const float*, int, const float*, int,
                          float, float*, int, const Epilogue&) {}

#endif

}  // namespace softarm::nn
