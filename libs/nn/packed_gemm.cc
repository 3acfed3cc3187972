#include "libs/nn/packed_gemm.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include "libs/nn/bf16.h"
#include "libs/nn/cpu_features.h"
#include "libs/nn/epilogue_store.h"
#include "libs/nn/packed_gemm_bf16.h"

#if defined(__x86_64__)
#include <immintrin.h>
#define SOFTARM_NN_X86 1
#else
#define SOFTARM_NN_X86 0
#endif

namespace softarm::nn {
namespace {

// Register tile: 16 rows (two 8-float vectors) x 6 columns = 12 accumulators, plus two A
// vectors and one broadcast B value: 15 of the 16 ymm registers. 12 independent FMA
// chains cover 2 FMA pipes x 5 cycles of latency (Zen 2; Haswell..Ice Lake need 8-10).
constexpr int kMr = 16;
constexpr int kNr = 6;
// Cache blocking: a packed A panel (16 x kc floats, <= 16 KiB) stays in L1 while the
// 6-column B panels of the kc x nc B block (<= 256 KiB at n = 256) stream from L2; the
// mc x kc A block is packed once per k block and reused across all of B. Measured on the shapes of
// the learner's networks (docs/benchmarks.md).
constexpr int kKc = 256;
constexpr int kMc = 128;
constexpr int kNc = 1536;

std::atomic<bool> force_portable{false};

// How one tile is written back: C = alpha * acc + beta * C, then the epilogue when this
// is the last k block (ep != nullptr). row0/col0 locate the tile in the product the
// driver computes, for bias and aux. transposed: the driver computes C^T (m small, see
// PackedGemm), so tile element (i, j) is C(j, i), stored at c[i * ldc + j].
struct TileStore {
  float alpha = 1.0f;
  float beta = 0.0f;
  const Epilogue* ep = nullptr;
  int row0 = 0;
  int col0 = 0;
  bool transposed = false;
};

// Writes the valid mr x nr part of a 16 x 6 accumulator tile (column stride kMr).
void StoreTile(const float* acc, float* c, int ldc, int mr, int nr, const TileStore& st) {
  if (st.transposed) {
    for (int i = 0; i < mr; ++i) {
      float* row = c + static_cast<std::ptrdiff_t>(i) * ldc;
      for (int j = 0; j < nr; ++j) {
        float v = st.alpha * acc[j * kMr + i];
        if (st.beta != 0.0f) v += st.beta * row[j];
        if (st.ep != nullptr) v = internal::EpilogueScalar(*st.ep, v, st.col0 + j, st.row0 + i);
        row[j] = v;
      }
    }
    return;
  }
  for (int j = 0; j < nr; ++j) {
    float* col = c + static_cast<std::ptrdiff_t>(j) * ldc;
    for (int i = 0; i < mr; ++i) {
      float v = st.alpha * acc[j * kMr + i];
      if (st.beta != 0.0f) v += st.beta * col[i];
      if (st.ep != nullptr) v = internal::EpilogueScalar(*st.ep, v, st.row0 + i, st.col0 + j);
      col[i] = v;
    }
  }
}

// Portable micro-kernel: the same tile in plain C++ (what a CPU without AVX2 runs).
void KernelPortable(int kc, const float* __restrict a, int a_stride, const float* __restrict b,
                    float* c, int ldc, int mr, int nr, const TileStore& st) {
  alignas(64) float acc[kMr * kNr] = {};
  for (int p = 0; p < kc; ++p) {
    for (int j = 0; j < kNr; ++j) {
      const float bj = b[j];
      for (int i = 0; i < kMr; ++i) acc[j * kMr + i] += a[i] * bj;
    }
    a += a_stride;
    b += kNr;
  }
  StoreTile(acc, c, ldc, mr, nr, st);
}

#if SOFTARM_NN_X86
#define SOFTARM_AVX2 __attribute__((target("avx2,fma")))
#define SOFTARM_AVX2_INLINE __attribute__((target("avx2,fma"), always_inline)) inline

// One 8-row half column of a full tile: scale, add beta * C, epilogue in registers, store.
SOFTARM_AVX2_INLINE void StoreHalf(__m256 acc, float* dst, int row, int col, const TileStore& st,
                                   bool scale) {
  const __m256 v = scale ? _mm256_mul_ps(acc, _mm256_set1_ps(st.alpha)) : acc;
  internal::StoreEpilogue8(v, dst, row, col, st.beta, st.ep);
}

// The first `cols` columns of a tile with all 16 rows valid, stored in place.
SOFTARM_AVX2_INLINE void StoreColumns(const __m256 (*acc)[2], int cols, float* c, int ldc,
                                      const TileStore& st) {
  const bool scale = st.alpha != 1.0f;
  for (int j = 0; j < cols; ++j) {
    float* col = c + static_cast<std::ptrdiff_t>(j) * ldc;
    StoreHalf(acc[j][0], col, st.row0, st.col0 + j, st, scale);
    StoreHalf(acc[j][1], col + 8, st.row0 + 8, st.col0 + j, st, scale);
  }
}

SOFTARM_AVX2 void KernelAvx2(int kc, const float* __restrict a, int a_stride,
                             const float* __restrict b, float* c, int ldc, int mr, int nr,
                             const TileStore& st) {
  __m256 c00 = _mm256_setzero_ps(), c01 = _mm256_setzero_ps();
  __m256 c10 = _mm256_setzero_ps(), c11 = _mm256_setzero_ps();
  __m256 c20 = _mm256_setzero_ps(), c21 = _mm256_setzero_ps();
  __m256 c30 = _mm256_setzero_ps(), c31 = _mm256_setzero_ps();
  __m256 c40 = _mm256_setzero_ps(), c41 = _mm256_setzero_ps();
  __m256 c50 = _mm256_setzero_ps(), c51 = _mm256_setzero_ps();
#pragma GCC unroll 4
  for (int p = 0; p < kc; ++p) {
    const __m256 a0 = _mm256_loadu_ps(a);
    const __m256 a1 = _mm256_loadu_ps(a + 8);
    __m256 bv = _mm256_broadcast_ss(b);
    c00 = _mm256_fmadd_ps(a0, bv, c00);
    c01 = _mm256_fmadd_ps(a1, bv, c01);
    bv = _mm256_broadcast_ss(b + 1);
    c10 = _mm256_fmadd_ps(a0, bv, c10);
    c11 = _mm256_fmadd_ps(a1, bv, c11);
    bv = _mm256_broadcast_ss(b + 2);
    c20 = _mm256_fmadd_ps(a0, bv, c20);
    c21 = _mm256_fmadd_ps(a1, bv, c21);
    bv = _mm256_broadcast_ss(b + 3);
    c30 = _mm256_fmadd_ps(a0, bv, c30);
    c31 = _mm256_fmadd_ps(a1, bv, c31);
    bv = _mm256_broadcast_ss(b + 4);
    c40 = _mm256_fmadd_ps(a0, bv, c40);
    c41 = _mm256_fmadd_ps(a1, bv, c41);
    bv = _mm256_broadcast_ss(b + 5);
    c50 = _mm256_fmadd_ps(a0, bv, c50);
    c51 = _mm256_fmadd_ps(a1, bv, c51);
    a += a_stride;
    b += kNr;
  }
  const bool full = mr == kMr && nr == kNr && !st.transposed &&
                    (st.ep == nullptr || st.ep->op != EpilogueOp::kBiasTanh);
  if (full) {
    const __m256 acc[kNr][2] = {{c00, c01}, {c10, c11}, {c20, c21},
                                {c30, c31}, {c40, c41}, {c50, c51}};
    StoreColumns(acc, kNr, c, ldc, st);
    return;
  }
  alignas(32) float tile[kMr * kNr];
  _mm256_store_ps(tile + 0, c00);
  _mm256_store_ps(tile + 8, c01);
  _mm256_store_ps(tile + 16, c10);
  _mm256_store_ps(tile + 24, c11);
  _mm256_store_ps(tile + 32, c20);
  _mm256_store_ps(tile + 40, c21);
  _mm256_store_ps(tile + 48, c30);
  _mm256_store_ps(tile + 56, c31);
  _mm256_store_ps(tile + 64, c40);
  _mm256_store_ps(tile + 72, c41);
  _mm256_store_ps(tile + 80, c50);
  _mm256_store_ps(tile + 88, c51);
  StoreTile(tile, c, ldc, mr, nr, st);
}

// The same tile for a last, partial B panel of at most kCols (2 or 4) valid columns:
// the 6-column kernel would spend 6 columns of FMAs on it (at n = 128, the 22nd panel
// holds 2 columns: 3 % of the product's FMAs). Reads the same zero-padded 6-wide panel;
// each element of C sees the same sequence of FMAs as in KernelAvx2, so results are
// bit-identical to it.
template <int kCols>
SOFTARM_AVX2 void KernelAvx2Narrow(int kc, const float* __restrict a, int a_stride,
                                   const float* __restrict b, float* c, int ldc, int mr, int nr,
                                   const TileStore& st) {
  static_assert(kCols == 2 || kCols == 4);
  __m256 acc[kCols][2];
  for (int j = 0; j < kCols; ++j) acc[j][0] = acc[j][1] = _mm256_setzero_ps();
#pragma GCC unroll 4
  for (int p = 0; p < kc; ++p) {
    const __m256 a0 = _mm256_loadu_ps(a);
    const __m256 a1 = _mm256_loadu_ps(a + 8);
    for (int j = 0; j < kCols; ++j) {
      const __m256 bv = _mm256_broadcast_ss(b + j);
      acc[j][0] = _mm256_fmadd_ps(a0, bv, acc[j][0]);
      acc[j][1] = _mm256_fmadd_ps(a1, bv, acc[j][1]);
    }
    a += a_stride;
    b += kNr;
  }
  if (mr == kMr && !st.transposed && (st.ep == nullptr || st.ep->op != EpilogueOp::kBiasTanh)) {
    StoreColumns(acc, nr, c, ldc, st);
    return;
  }
  alignas(32) float tile[kMr * kNr];
  for (int j = 0; j < kCols; ++j) {
    _mm256_store_ps(tile + j * kMr, acc[j][0]);
    _mm256_store_ps(tile + j * kMr + 8, acc[j][1]);
  }
  StoreTile(tile, c, ldc, mr, nr, st);
}

// 8 x 8 transpose of rows r0..r7 (8 floats each) in registers.
SOFTARM_AVX2_INLINE void Transpose8(__m256& r0, __m256& r1, __m256& r2, __m256& r3, __m256& r4,
                                    __m256& r5, __m256& r6, __m256& r7) {
  const __m256 t0 = _mm256_unpacklo_ps(r0, r1), t1 = _mm256_unpackhi_ps(r0, r1);
  const __m256 t2 = _mm256_unpacklo_ps(r2, r3), t3 = _mm256_unpackhi_ps(r2, r3);
  const __m256 t4 = _mm256_unpacklo_ps(r4, r5), t5 = _mm256_unpackhi_ps(r4, r5);
  const __m256 t6 = _mm256_unpacklo_ps(r6, r7), t7 = _mm256_unpackhi_ps(r6, r7);
  const __m256 u0 = _mm256_shuffle_ps(t0, t2, 0x44), u1 = _mm256_shuffle_ps(t0, t2, 0xee);
  const __m256 u2 = _mm256_shuffle_ps(t1, t3, 0x44), u3 = _mm256_shuffle_ps(t1, t3, 0xee);
  const __m256 u4 = _mm256_shuffle_ps(t4, t6, 0x44), u5 = _mm256_shuffle_ps(t4, t6, 0xee);
  const __m256 u6 = _mm256_shuffle_ps(t5, t7, 0x44), u7 = _mm256_shuffle_ps(t5, t7, 0xee);
  r0 = _mm256_permute2f128_ps(u0, u4, 0x20);
  r1 = _mm256_permute2f128_ps(u1, u5, 0x20);
  r2 = _mm256_permute2f128_ps(u2, u6, 0x20);
  r3 = _mm256_permute2f128_ps(u3, u7, 0x20);
  r4 = _mm256_permute2f128_ps(u0, u4, 0x31);
  r5 = _mm256_permute2f128_ps(u1, u5, 0x31);
  r6 = _mm256_permute2f128_ps(u2, u6, 0x31);
  r7 = _mm256_permute2f128_ps(u3, u7, 0x31);
}

// A 16-row panel of op(A) = A^T: rows are contiguous over l in memory (src + r * lda),
// the panel wants 16 rows per l. 8 x 8 register transposes, 8 values of l at a time.
SOFTARM_AVX2 void PackAPanelTransAvx2(const float* src, int lda, int kc, float* dst) {
  int l = 0;
  for (; l + 8 <= kc; l += 8) {
    for (int half = 0; half < 2; ++half) {
      const float* s = src + static_cast<std::ptrdiff_t>(half * 8) * lda + l;
      __m256 r0 = _mm256_loadu_ps(s), r1 = _mm256_loadu_ps(s + lda);
      __m256 r2 = _mm256_loadu_ps(s + 2 * lda), r3 = _mm256_loadu_ps(s + 3 * lda);
      __m256 r4 = _mm256_loadu_ps(s + 4 * lda), r5 = _mm256_loadu_ps(s + 5 * lda);
      __m256 r6 = _mm256_loadu_ps(s + 6 * lda), r7 = _mm256_loadu_ps(s + 7 * lda);
      Transpose8(r0, r1, r2, r3, r4, r5, r6, r7);
      float* d = dst + l * kMr + half * 8;
      _mm256_store_ps(d, r0);
      _mm256_store_ps(d + kMr, r1);
      _mm256_store_ps(d + 2 * kMr, r2);
      _mm256_store_ps(d + 3 * kMr, r3);
      _mm256_store_ps(d + 4 * kMr, r4);
      _mm256_store_ps(d + 5 * kMr, r5);
      _mm256_store_ps(d + 6 * kMr, r6);
      _mm256_store_ps(d + 7 * kMr, r7);
    }
  }
  for (; l < kc; ++l) {
    for (int r = 0; r < kMr; ++r) dst[l * kMr + r] = src[static_cast<std::ptrdiff_t>(r) * lda + l];
  }
}

// A 6-column panel of op(B) = B: columns are contiguous over l (src + c * ldb), the panel
// wants 6 values per l. Transposes 8 l x 8 columns (2 of them zero) and stores 8 floats
// per l at stride 6: each store's last 2 floats are overwritten by the next l's, and the
// caller leaves 2 floats of slack after the buffer for the last one.
SOFTARM_AVX2 void PackBPanelAvx2(const float* src, int ldb, int kc, float* dst) {
  int l = 0;
  for (; l + 8 <= kc; l += 8) {
    const float* s = src + l;
    __m256 r0 = _mm256_loadu_ps(s), r1 = _mm256_loadu_ps(s + ldb);
    __m256 r2 = _mm256_loadu_ps(s + 2 * ldb), r3 = _mm256_loadu_ps(s + 3 * ldb);
    __m256 r4 = _mm256_loadu_ps(s + 4 * ldb), r5 = _mm256_loadu_ps(s + 5 * ldb);
    __m256 r6 = _mm256_setzero_ps(), r7 = _mm256_setzero_ps();
    Transpose8(r0, r1, r2, r3, r4, r5, r6, r7);
    float* d = dst + l * kNr;
    _mm256_storeu_ps(d, r0);
    _mm256_storeu_ps(d + kNr, r1);
    _mm256_storeu_ps(d + 2 * kNr, r2);
    _mm256_storeu_ps(d + 3 * kNr, r3);
    _mm256_storeu_ps(d + 4 * kNr, r4);
    _mm256_storeu_ps(d + 5 * kNr, r5);
    _mm256_storeu_ps(d + 6 * kNr, r6);
    _mm256_storeu_ps(d + 7 * kNr, r7);
  }
  for (; l < kc; ++l) {
    for (int c = 0; c < kNr; ++c) dst[l * kNr + c] = src[static_cast<std::ptrdiff_t>(c) * ldb + l];
  }
}
#endif  // SOFTARM_NN_X86

// kc, A panel (16 floats per k step, a_stride apart), B panel, C tile, ldc, valid rows and
// columns of the tile, how to store it.
using Kernel = void (*)(int, const float*, int, const float*, float*, int, int, int,
                        const TileStore&);

Kernel SelectKernel() {
#if SOFTARM_NN_X86
  if (!force_portable.load(std::memory_order_relaxed) && CpuFeatures().avx2 && CpuFeatures().fma) {
    return KernelAvx2;
  }
#endif
  return KernelPortable;
}

template <bool kBf16>
inline float Convert(float x) {
  if constexpr (kBf16) {
    return RoundToBf16(x);
  } else {
    return x;
  }
}

// op(A) rows [i0, i0 + mc), k [l0, l0 + kc) into 16-row panels: panel q holds
// out[q * kc * 16 + l * 16 + r] = op(A)(i0 + 16 q + r, l0 + l), zero past row mc.
template <bool kBf16>
void PackA(Trans ta, const float* a, int lda, int i0, int mc, int l0, int kc, float* out,
           bool avx2) {
  for (int ip = 0; ip < mc; ip += kMr) {
    const int rows = std::min(kMr, mc - ip);
    float* dst = out + static_cast<std::ptrdiff_t>(ip) * kc;
    if (!kBf16 && rows == kMr && ta == Trans::kNo) {
      // Whole panel rows: one 64-byte copy per l.
      for (int l = 0; l < kc; ++l) {
        std::memcpy(dst + l * kMr, a + static_cast<std::ptrdiff_t>(l0 + l) * lda + i0 + ip,
                    kMr * sizeof(float));
      }
      continue;
    }
#if SOFTARM_NN_X86
    if (!kBf16 && avx2 && rows == kMr && ta == Trans::kYes) {
      PackAPanelTransAvx2(a + static_cast<std::ptrdiff_t>(i0 + ip) * lda + l0, lda, kc, dst);
      continue;
    }
#endif
    if (ta == Trans::kNo) {
      for (int l = 0; l < kc; ++l) {
        const float* src = a + static_cast<std::ptrdiff_t>(l0 + l) * lda + i0 + ip;
        float* d = dst + l * kMr;
        for (int r = 0; r < rows; ++r) d[r] = Convert<kBf16>(src[r]);
        for (int r = rows; r < kMr; ++r) d[r] = 0.0f;
      }
    } else {
      for (int r = 0; r < rows; ++r) {
        const float* src = a + static_cast<std::ptrdiff_t>(i0 + ip + r) * lda + l0;
        for (int l = 0; l < kc; ++l) dst[l * kMr + r] = Convert<kBf16>(src[l]);
      }
      for (int r = rows; r < kMr; ++r) {
        for (int l = 0; l < kc; ++l) dst[l * kMr + r] = 0.0f;
      }
    }
  }
}

// op(B) k [l0, l0 + kc), columns [j0, j0 + nc) into 6-column panels: panel q holds
// out[q * kc * 6 + l * 6 + c] = op(B)(l0 + l, j0 + 6 q + c), zero past column nc.
template <bool kBf16>
void PackB(Trans tb, const float* b, int ldb, int l0, int kc, int j0, int nc, float* out,
           bool avx2) {
  for (int jp = 0; jp < nc; jp += kNr) {
    const int cols = std::min(kNr, nc - jp);
    float* dst = out + static_cast<std::ptrdiff_t>(jp) * kc;
#if SOFTARM_NN_X86
    if (!kBf16 && avx2 && cols == kNr && tb == Trans::kNo) {
      PackBPanelAvx2(b + static_cast<std::ptrdiff_t>(j0 + jp) * ldb + l0, ldb, kc, dst);
      continue;
    }
#endif
    if (!kBf16 && cols == kNr && tb == Trans::kYes) {
      for (int l = 0; l < kc; ++l) {
        std::memcpy(dst + l * kNr, b + static_cast<std::ptrdiff_t>(l0 + l) * ldb + j0 + jp,
                    kNr * sizeof(float));
      }
      continue;
    }
    if (tb == Trans::kNo) {
      for (int cc = 0; cc < cols; ++cc) {
        const float* src = b + static_cast<std::ptrdiff_t>(j0 + jp + cc) * ldb + l0;
        for (int l = 0; l < kc; ++l) dst[l * kNr + cc] = Convert<kBf16>(src[l]);
      }
      for (int cc = cols; cc < kNr; ++cc) {
        for (int l = 0; l < kc; ++l) dst[l * kNr + cc] = 0.0f;
      }
    } else {
      for (int l = 0; l < kc; ++l) {
        const float* src = b + static_cast<std::ptrdiff_t>(l0 + l) * ldb + j0 + jp;
        float* d = dst + l * kNr;
        for (int cc = 0; cc < cols; ++cc) d[cc] = Convert<kBf16>(src[cc]);
        for (int cc = cols; cc < kNr; ++cc) d[cc] = 0.0f;
      }
    }
  }
}

// A thread-local float buffer aligned to 64 bytes that only grows.
float* Scratch(std::vector<float>& buffer, std::size_t floats) {
  constexpr std::size_t kAlign = 64 / sizeof(float);
  if (buffer.size() < floats + kAlign) buffer.resize(floats + kAlign);
  float* base = buffer.data();
  const auto misalign = (reinterpret_cast<std::uintptr_t>(base) / sizeof(float)) % kAlign;
  return base + (kAlign - misalign) % kAlign;
}

// transposed: computes C^T = op(A) op(B) where the caller's C is stored row-major in c
// (see PackedGemm).
template <bool kBf16>
void Driver(Kernel kernel, Trans ta, Trans tb, int m, int n, int k, float alpha, const float* a,
            int lda, const float* b, int ldb, float beta, float* c, int ldc, const Epilogue& ep,
            bool transposed) {
  thread_local std::vector<float> a_buffer, b_buffer;
  // Equal k blocks of at most kKc (400 -> 2 x 200 rather than 256 + 144).
  const int k_blocks = (k + kKc - 1) / kKc;
  const int kcb = (k + k_blocks - 1) / k_blocks;
  const int ncb = std::min(kNc, n);
  float* a_pack = Scratch(a_buffer, static_cast<std::size_t>(kMc) * kcb);
  // 2 floats of slack: PackBPanelAvx2 stores 8 floats per 6-float row.
  float* b_pack =
      Scratch(b_buffer, static_cast<std::size_t>((ncb + kNr - 1) / kNr * kNr) * kcb + 2);
  const bool avx2 = kernel != &KernelPortable;
  const Epilogue* last_ep = ep.op == EpilogueOp::kNone ? nullptr : &ep;
  for (int jc = 0; jc < n; jc += kNc) {
    const int nc = std::min(kNc, n - jc);
    for (int pc = 0; pc < k; pc += kcb) {
      const int kc = std::min(kcb, k - pc);
      PackB<kBf16>(tb, b, ldb, pc, kc, jc, nc, b_pack, avx2);
      TileStore st;
      st.alpha = alpha;
      st.beta = pc == 0 ? beta : 1.0f;
      st.ep = pc + kc >= k ? last_ep : nullptr;
      st.transposed = transposed;
      for (int ic = 0; ic < m; ic += kMc) {
        const int mc = std::min(kMc, m - ic);
        // A column-major A needs no packing for its whole 16-row panels: the kernel reads
        // each k step's 16 rows in place (lda apart); only a partial last panel is packed.
        // Not when lda is an even number of 64-byte lines (256, 128, ...): then the k steps
        // of one panel fall into a few L1 sets and evict each other (measured: the
        // 256-wide default networks ran at ~45 GFLOPS in place, packed ~60).
        const bool direct = !kBf16 && ta == Trans::kNo && (lda % 16 != 0 || (lda / 16) % 2 == 1);
        const int direct_rows = direct ? mc / kMr * kMr : 0;
        if (direct_rows < mc) {
          PackA<kBf16>(ta, a, lda, ic + direct_rows, mc - direct_rows, pc, kc, a_pack, avx2);
        }
        // One A panel (16 x kc, vector loads) stays in L1 while the 6-column B panels
        // (broadcast loads: 24 instead of 64 bytes per k step) stream from L2.
        for (int ir = 0; ir < mc; ir += kMr) {
          const bool in_place = ir < direct_rows;
          const float* ap = in_place ? a + static_cast<std::ptrdiff_t>(pc) * lda + ic + ir
                                     : a_pack + static_cast<std::ptrdiff_t>(ir - direct_rows) * kc;
          const int a_stride = in_place ? lda : kMr;
          for (int jr = 0; jr < nc; jr += kNr) {
            const float* bp = b_pack + static_cast<std::ptrdiff_t>(jr) * kc;
            st.row0 = ic + ir;
            st.col0 = jc + jr;
            float* tile = transposed ? c + static_cast<std::ptrdiff_t>(ic + ir) * ldc + jc + jr
                                     : c + static_cast<std::ptrdiff_t>(jc + jr) * ldc + ic + ir;
            const int nr = std::min(kNr, nc - jr);
            Kernel tile_kernel = kernel;
#if SOFTARM_NN_X86
            if (avx2 && nr <= 4)
              tile_kernel = nr <= 2 ? &KernelAvx2Narrow<2> : &KernelAvx2Narrow<4>;
#endif
            tile_kernel(kc, ap, a_stride, bp, tile, ldc, std::min(kMr, mc - ir), nr, st);
          }
        }
      }
    }
  }
}

Trans Flip(Trans t) { return t == Trans::kNo ? Trans::kYes : Trans::kNo; }

// A product with few rows (an output layer: m = 1 or 6) would fill 1 or 6 of the 16
// rows of every tile; its transpose C^T = op(B)^T op(A)^T fills them all.
template <bool kBf16>
void Run(Trans ta, Trans tb, int m, int n, int k, float alpha, const float* a, int lda,
         const float* b, int ldb, float beta, float* c, int ldc, const Epilogue& ep) {
  if (m <= kMr / 2 && n > m) {
    Driver<kBf16>(SelectKernel(), Flip(tb), Flip(ta), n, m, k, alpha, b, ldb, a, lda, beta, c, ldc,
                  ep, true);
  } else {
    Driver<kBf16>(SelectKernel(), ta, tb, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc, ep, false);
  }
}

}  // namespace

void PackedGemm(Trans trans_a, Trans trans_b, int m, int n, int k, float alpha, const float* a,
                int lda, const float* b, int ldb, float beta, float* c, int ldc,
                const Epilogue& epilogue, Precision precision) {
  if (m <= 0 || n <= 0) return;
  if (k == 0 || alpha == 0.0f) {
    for (int j = 0; j < n; ++j) {
      float* col = c + static_cast<std::ptrdiff_t>(j) * ldc;
      for (int i = 0; i < m; ++i) col[i] = beta == 0.0f ? 0.0f : beta * col[i];
    }
    ApplyEpilogue(epilogue, c, ldc, m, n);
    return;
  }
  if (precision == Precision::kBf16) {
    if (CpuFeatures().avx512bf16 && !force_portable.load(std::memory_order_relaxed)) {
      PackedGemmBf16Avx512(trans_a, trans_b, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc,
                           epilogue);
      return;
    }
    Run<true>(trans_a, trans_b, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc, epilogue);
    return;
  }
  Run<false>(trans_a, trans_b, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc, epilogue);
}

const char* PackedKernelName(Precision precision) {
  const bool avx2 = SelectKernel() != &KernelPortable;
  if (precision == Precision::kBf16) {
    if (CpuFeatures().avx512bf16 && !force_portable.load(std::memory_order_relaxed)) {
      return "avx512bf16_32x8";
    }
    return avx2 ? "bf16_emulated_packed_avx2_16x6" : "bf16_emulated_packed_generic_16x6";
  }
  return avx2 ? "packed_avx2_16x6" : "packed_generic_16x6";
}

void ForcePortablePackedKernel(bool portable) {
  force_portable.store(portable, std::memory_order_relaxed);
}

}  // namespace softarm::nn
