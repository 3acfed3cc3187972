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

// Cache blocking: a packed A panel (mr x kc floats) stays in L1 while the
// B panels of the kc x nc B block (<= 256 KiB at n = 256) stream from L2; the mc x kc A
// block is packed once per k block and reused across all of B. Measured on the shapes
// of the learner's networks (docs/benchmarks.md).
constexpr int kKc = 256;
// The AVX-512 family's k block: the paper's k = 400 in one block (no second pass over
// C). Its 32 x 400 A panel (51 KiB) overflows a 48 KiB L1 a little, yet measured 3-4 %
// more updates/s on the paper preset than 2 x 200 (Zen 5, docs/benchmarks.md).
constexpr int kKcAvx512 = 512;
constexpr int kMc = 128;
constexpr int kNc = 1536;

// -1: the detected widest family; else a forced PackedIsa.
std::atomic<int> forced_isa{-1};

using internal::StoreTile;
using internal::TileStore;
using internal::VectorStore;

// kc, A panel (mr floats per k step, a_stride apart), B panel (nr floats per k step), C
// tile, ldc, valid rows and columns of the tile, how to store it.
using Kernel = void (*)(int, const float*, int, const float*, float*, int, int, int,
                        const TileStore&);

// Portable micro-kernel: the 16 x 6 tile in plain C++ (what a CPU without AVX2 runs).
void KernelPortable(int kc, const float* __restrict a, int a_stride, const float* __restrict b,
                    float* c, int ldc, int mr, int nr, const TileStore& st) {
  constexpr int kMr = 16, kNr = 6;
  alignas(64) float acc[kMr * kNr] = {};
  for (int p = 0; p < kc; ++p) {
    for (int j = 0; j < kNr; ++j) {
      const float bj = b[j];
      for (int i = 0; i < kMr; ++i) acc[j * kMr + i] += a[i] * bj;
    }
    a += a_stride;
    b += kNr;
  }
  StoreTile<kMr>(acc, c, ldc, mr, nr, st);
}

#if SOFTARM_NN_X86
#define SOFTARM_AVX2 __attribute__((target("avx2,fma")))
#define SOFTARM_AVX2_INLINE __attribute__((target("avx2,fma"), always_inline)) inline
#define SOFTARM_AVX512 __attribute__((target("avx512f,avx512vl,avx512dq,avx2,fma")))
#define SOFTARM_AVX512_INLINE \
  __attribute__((target("avx512f,avx512vl,avx512dq,avx2,fma"), always_inline)) inline

// ---- AVX2: 16 x 6 ----

// The first `cols` (<= kCols) columns of a tile with all 16 rows valid, stored in
// place. The loop runs to the constant kCols so that acc stays in registers.
template <int kCols>
SOFTARM_AVX2_INLINE void StoreColumnsAvx2(const __m256 (&acc)[kCols][2], int cols, float* c,
                                          int ldc, const TileStore& st) {
  const bool scale = st.alpha != 1.0f;
  const __m256 alpha = _mm256_set1_ps(st.alpha);
#pragma GCC unroll 6
  for (int j = 0; j < kCols; ++j) {
    if (j >= cols) break;
    float* col = c + static_cast<std::ptrdiff_t>(j) * ldc;
    for (int h = 0; h < 2; ++h) {
      const __m256 v = scale ? _mm256_mul_ps(acc[j][h], alpha) : acc[j][h];
      internal::StoreEpilogue8(v, col + 8 * h, st.row0 + 8 * h, st.col0 + j, st.beta, st.ep);
    }
  }
}

// A 16 x kCols tile over a 6-wide B panel. kCols = 6 is the full tile; 2 and 4 take a
// last, partial B panel (at n = 128, the 22nd panel holds 2 columns: 3 % of the
// product's FMAs) with the same FMAs per element, so the results are bit-identical.
template <int kCols>
SOFTARM_AVX2 void KernelAvx2(int kc, const float* __restrict a, int a_stride,
                             const float* __restrict b, float* c, int ldc, int mr, int nr,
                             const TileStore& st) {
  static_assert(kCols == 2 || kCols == 4 || kCols == 6);
  constexpr int kMr = 16, kNr = 6;
  __m256 acc[kCols][2];
#pragma GCC unroll 6
  for (int j = 0; j < kCols; ++j) acc[j][0] = acc[j][1] = _mm256_setzero_ps();
#pragma GCC unroll 4
  for (int p = 0; p < kc; ++p) {
    const __m256 a0 = _mm256_loadu_ps(a);
    const __m256 a1 = _mm256_loadu_ps(a + 8);
#pragma GCC unroll 6
    for (int j = 0; j < kCols; ++j) {
      const __m256 bv = _mm256_broadcast_ss(b + j);
      acc[j][0] = _mm256_fmadd_ps(a0, bv, acc[j][0]);
      acc[j][1] = _mm256_fmadd_ps(a1, bv, acc[j][1]);
    }
    a += a_stride;
    b += kNr;
  }
  if (mr == kMr && VectorStore(st)) {
    StoreColumnsAvx2(acc, nr, c, ldc, st);
    return;
  }
  alignas(32) float tile[kMr * kNr];
#pragma GCC unroll 6
  for (int j = 0; j < kCols; ++j) {
    _mm256_store_ps(tile + j * kMr, acc[j][0]);
    _mm256_store_ps(tile + j * kMr + 8, acc[j][1]);
  }
  StoreTile<kMr>(tile, c, ldc, mr, nr, st);
}

// ---- AVX-512: 32 x 12 ----

// A (16 kVecs) x kCols tile over a 12-wide B panel: kVecs = 2, kCols = 12 is the full
// tile (24 accumulators, 2 A vectors, 1 broadcast: 27 of the 32 zmm registers; 24
// independent FMA chains cover 2 pipes x 4 cycles with room); kVecs = 1 takes a last A
// panel of at most 16 rows (m = 400 = 12 x 32 + 16), kCols = 4 or 8 a last B panel of
// at most that many columns. Every element sees the same FMAs in every variant.
template <int kVecs, int kCols>
SOFTARM_AVX512 void KernelAvx512(int kc, const float* __restrict a, int a_stride,
                                 const float* __restrict b, float* c, int ldc, int mr, int nr,
                                 const TileStore& st) {
  static_assert(kVecs == 1 || kVecs == 2);
  static_assert(kCols == 4 || kCols == 8 || kCols == 12);
  constexpr int kNr = 12;
  __m512 acc[kCols][kVecs];
#pragma GCC unroll 12
  for (int j = 0; j < kCols; ++j) {
#pragma GCC unroll 2
    for (int v = 0; v < kVecs; ++v) acc[j][v] = _mm512_setzero_ps();
  }
#pragma GCC unroll 2
  for (int p = 0; p < kc; ++p) {
    __m512 av[kVecs];
#pragma GCC unroll 2
    for (int v = 0; v < kVecs; ++v) av[v] = _mm512_loadu_ps(a + 16 * v);
#pragma GCC unroll 12
    for (int j = 0; j < kCols; ++j) {
      const __m512 bv = _mm512_set1_ps(b[j]);
#pragma GCC unroll 2
      for (int v = 0; v < kVecs; ++v) acc[j][v] = _mm512_fmadd_ps(av[v], bv, acc[j][v]);
    }
    a += a_stride;
    b += kNr;
  }
  internal::StoreAvx512Tile<kVecs, kCols>(acc, c, ldc, mr, nr, st);
}

// ---- packing with vector transposes ----

// 8 x 8 transpose of rows r0..r7 (8 floats each) in registers.
SOFTARM_AVX2_INLINE void Transpose8(__m256* r) {
  const __m256 t0 = _mm256_unpacklo_ps(r[0], r[1]), t1 = _mm256_unpackhi_ps(r[0], r[1]);
  const __m256 t2 = _mm256_unpacklo_ps(r[2], r[3]), t3 = _mm256_unpackhi_ps(r[2], r[3]);
  const __m256 t4 = _mm256_unpacklo_ps(r[4], r[5]), t5 = _mm256_unpackhi_ps(r[4], r[5]);
  const __m256 t6 = _mm256_unpacklo_ps(r[6], r[7]), t7 = _mm256_unpackhi_ps(r[6], r[7]);
  const __m256 u0 = _mm256_shuffle_ps(t0, t2, 0x44), u1 = _mm256_shuffle_ps(t0, t2, 0xee);
  const __m256 u2 = _mm256_shuffle_ps(t1, t3, 0x44), u3 = _mm256_shuffle_ps(t1, t3, 0xee);
  const __m256 u4 = _mm256_shuffle_ps(t4, t6, 0x44), u5 = _mm256_shuffle_ps(t4, t6, 0xee);
  const __m256 u6 = _mm256_shuffle_ps(t5, t7, 0x44), u7 = _mm256_shuffle_ps(t5, t7, 0xee);
  r[0] = _mm256_permute2f128_ps(u0, u4, 0x20);
  r[1] = _mm256_permute2f128_ps(u1, u5, 0x20);
  r[2] = _mm256_permute2f128_ps(u2, u6, 0x20);
  r[3] = _mm256_permute2f128_ps(u3, u7, 0x20);
  r[4] = _mm256_permute2f128_ps(u0, u4, 0x31);
  r[5] = _mm256_permute2f128_ps(u1, u5, 0x31);
  r[6] = _mm256_permute2f128_ps(u2, u6, 0x31);
  r[7] = _mm256_permute2f128_ps(u3, u7, 0x31);
}

// Loads 8 values of l from each of `lines` lines (src + line * stride), zero lines past
// that, and transposes: r[q] then holds value l + q of every line.
SOFTARM_AVX2_INLINE void LoadTransposed(const float* src, int stride, int lines, __m256* r) {
  for (int q = 0; q < 8; ++q) {
    r[q] = q < lines ? _mm256_loadu_ps(src + static_cast<std::ptrdiff_t>(q) * stride)
                     : _mm256_setzero_ps();
  }
  Transpose8(r);
}

// A kMr-row panel of op(A) = A^T: rows are contiguous over l in memory (src + r * lda),
// the panel wants kMr rows per l. 8 x 8 register transposes, 8 values of l at a time.
template <int kMr>
SOFTARM_AVX2 void PackAPanelTransAvx2(const float* src, int lda, int kc, float* dst) {
  int l = 0;
  for (; l + 8 <= kc; l += 8) {
    for (int group = 0; group < kMr / 8; ++group) {
      __m256 r[8];
      LoadTransposed(src + static_cast<std::ptrdiff_t>(group * 8) * lda + l, lda, 8, r);
      float* d = dst + l * kMr + group * 8;
      for (int q = 0; q < 8; ++q) _mm256_store_ps(d + q * kMr, r[q]);
    }
  }
  for (; l < kc; ++l) {
    for (int r = 0; r < kMr; ++r) dst[l * kMr + r] = src[static_cast<std::ptrdiff_t>(r) * lda + l];
  }
}

// A kNr-column panel of op(B) = B: columns are contiguous over l (src + c * ldb), the
// panel wants kNr values per l. kNr = 6: transposes 8 l x 8 columns (2 of them zero) and
// stores 8 floats per l at stride 6: each store's last 2 floats are overwritten by the
// next l's, and the caller leaves 2 floats of slack after the buffer for the last one.
// kNr = 12: columns 0-7 and 8-11 (4 zero lines) as two transposes, 8 + 4 floats per l.
template <int kNr>
SOFTARM_AVX2 void PackBPanelAvx2(const float* src, int ldb, int kc, float* dst) {
  static_assert(kNr == 6 || kNr == 12);
  int l = 0;
  for (; l + 8 <= kc; l += 8) {
    __m256 r[8];
    LoadTransposed(src + l, ldb, kNr == 6 ? 6 : 8, r);
    float* d = dst + l * kNr;
    if constexpr (kNr == 6) {
      for (int q = 0; q < 8; ++q) _mm256_storeu_ps(d + q * kNr, r[q]);
    } else {
      __m256 s[8];
      LoadTransposed(src + static_cast<std::ptrdiff_t>(8) * ldb + l, ldb, 4, s);
      for (int q = 0; q < 8; ++q) {
        _mm256_storeu_ps(d + q * kNr, r[q]);
        _mm_storeu_ps(d + q * kNr + 8, _mm256_castps256_ps128(s[q]));
      }
    }
  }
  for (; l < kc; ++l) {
    for (int c = 0; c < kNr; ++c) dst[l * kNr + c] = src[static_cast<std::ptrdiff_t>(c) * ldb + l];
  }
}
#endif  // SOFTARM_NN_X86

template <bool kBf16>
inline float Convert(float x) {
  if constexpr (kBf16) {
    return RoundToBf16(x);
  } else {
    return x;
  }
}

// A micro-kernel family: its tile, its kernel per tile edge, and whether its packing
// may use the AVX2 transposes.
struct Family {
  int mr;
  int nr;
  bool vector_pack;
  int kc_max;
  // The kernel for a tile with mr valid rows and nr valid columns.
  Kernel (*tile_kernel)(int mr, int nr);
};

Kernel PortableTile(int, int) { return &KernelPortable; }

#if SOFTARM_NN_X86
Kernel Avx2Tile(int, int nr) {
  if (nr <= 2) return &KernelAvx2<2>;
  if (nr <= 4) return &KernelAvx2<4>;
  return &KernelAvx2<6>;
}

Kernel Avx512Tile(int mr, int nr) {
  if (mr <= 16) {
    if (nr <= 4) return &KernelAvx512<1, 4>;
    if (nr <= 8) return &KernelAvx512<1, 8>;
    return &KernelAvx512<1, 12>;
  }
  if (nr <= 4) return &KernelAvx512<2, 4>;
  if (nr <= 8) return &KernelAvx512<2, 8>;
  return &KernelAvx512<2, 12>;
}
#endif

Family FamilyOf(PackedIsa isa) {
  switch (isa) {
#if SOFTARM_NN_X86
    case PackedIsa::kAvx512:
      return {32, 12, true, kKcAvx512, &Avx512Tile};
    case PackedIsa::kAvx2:
      return {16, 6, true, kKc, &Avx2Tile};
#else
    case PackedIsa::kAvx512:
    case PackedIsa::kAvx2:
#endif
    case PackedIsa::kPortable:
      break;
  }
  return {16, 6, false, kKc, &PortableTile};
}

// op(A) rows [i0, i0 + mc), k [l0, l0 + kc) into kMr-row panels: panel q holds
// out[q * kc * kMr + l * kMr + r] = op(A)(i0 + kMr q + r, l0 + l), zero past row mc.
template <bool kBf16, int kMr>
void PackA(Trans ta, const float* a, int lda, int i0, int mc, int l0, int kc, float* out,
           [[maybe_unused]] bool vector_pack) {
  for (int ip = 0; ip < mc; ip += kMr) {
    const int rows = std::min(kMr, mc - ip);
    float* dst = out + static_cast<std::ptrdiff_t>(ip) * kc;
    if (!kBf16 && rows == kMr && ta == Trans::kNo) {
      // Whole panel rows: one contiguous copy per l.
      for (int l = 0; l < kc; ++l) {
        std::memcpy(dst + l * kMr, a + static_cast<std::ptrdiff_t>(l0 + l) * lda + i0 + ip,
                    kMr * sizeof(float));
      }
      continue;
    }
#if SOFTARM_NN_X86
    if (!kBf16 && vector_pack && rows == kMr && ta == Trans::kYes) {
      PackAPanelTransAvx2<kMr>(a + static_cast<std::ptrdiff_t>(i0 + ip) * lda + l0, lda, kc, dst);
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

// op(B) k [l0, l0 + kc), columns [j0, j0 + nc) into kNr-column panels: panel q holds
// out[q * kc * kNr + l * kNr + c] = op(B)(l0 + l, j0 + kNr q + c), zero past column nc.
template <bool kBf16, int kNr>
void PackB(Trans tb, const float* b, int ldb, int l0, int kc, int j0, int nc, float* out,
           [[maybe_unused]] bool vector_pack) {
  for (int jp = 0; jp < nc; jp += kNr) {
    const int cols = std::min(kNr, nc - jp);
    float* dst = out + static_cast<std::ptrdiff_t>(jp) * kc;
#if SOFTARM_NN_X86
    if (!kBf16 && vector_pack && cols == kNr && tb == Trans::kNo) {
      PackBPanelAvx2<kNr>(b + static_cast<std::ptrdiff_t>(j0 + jp) * ldb + l0, ldb, kc, dst);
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
// (see Run).
template <bool kBf16, int kMr, int kNr>
void Driver(const Family& f, Trans ta, Trans tb, int m, int n, int k, float alpha, const float* a,
            int lda, const float* b, int ldb, float beta, float* c, int ldc, const Epilogue& ep,
            bool transposed) {
  thread_local std::vector<float> a_buffer, b_buffer;
  // Equal k blocks of at most kc_max (400 -> 2 x 200 rather than 256 + 144).
  const int k_blocks = (k + f.kc_max - 1) / f.kc_max;
  const int kcb = (k + k_blocks - 1) / k_blocks;
  const int ncb = std::min(kNc, n);
  float* a_pack = Scratch(a_buffer, static_cast<std::size_t>(kMc) * kcb);
  // 2 floats of slack: PackBPanelAvx2<6> stores 8 floats per 6-float row.
  float* b_pack =
      Scratch(b_buffer, static_cast<std::size_t>((ncb + kNr - 1) / kNr * kNr) * kcb + 2);
  const Epilogue* last_ep = ep.op == EpilogueOp::kNone ? nullptr : &ep;
  for (int jc = 0; jc < n; jc += kNc) {
    const int nc = std::min(kNc, n - jc);
    for (int pc = 0; pc < k; pc += kcb) {
      const int kc = std::min(kcb, k - pc);
      PackB<kBf16, kNr>(tb, b, ldb, pc, kc, jc, nc, b_pack, f.vector_pack);
      TileStore st;
      st.alpha = alpha;
      st.beta = pc == 0 ? beta : 1.0f;
      st.ep = pc + kc >= k ? last_ep : nullptr;
      st.transposed = transposed;
      for (int ic = 0; ic < m; ic += kMc) {
        const int mc = std::min(kMc, m - ic);
        // A column-major A needs no packing for its whole kMr-row panels: the kernel reads
        // each k step's rows in place (lda apart); only a partial last panel is packed.
        // Not when lda is an even number of 64-byte lines (256, 128, ...): then the k steps
        // of one panel fall into a few L1 sets and evict each other (measured: the
        // 256-wide default networks ran at ~45 GFLOPS in place, packed ~60).
        const bool direct = !kBf16 && ta == Trans::kNo && (lda % 16 != 0 || (lda / 16) % 2 == 1);
        const int direct_rows = direct ? mc / kMr * kMr : 0;
        if (direct_rows < mc) {
          PackA<kBf16, kMr>(ta, a, lda, ic + direct_rows, mc - direct_rows, pc, kc, a_pack,
                            f.vector_pack);
        }
        // One A panel (kMr x kc, vector loads) stays in L1 while the kNr-column B panels
        // (broadcast loads) stream from L2.
        auto tile_at = [&](int ir, int jr) {
          const bool in_place = ir < direct_rows;
          const float* ap = in_place ? a + static_cast<std::ptrdiff_t>(pc) * lda + ic + ir
                                     : a_pack + static_cast<std::ptrdiff_t>(ir - direct_rows) * kc;
          const int a_stride = in_place ? lda : kMr;
          const int mr = std::min(kMr, mc - ir);
          const float* bp = b_pack + static_cast<std::ptrdiff_t>(jr) * kc;
          st.row0 = ic + ir;
          st.col0 = jc + jr;
          float* tile = transposed ? c + static_cast<std::ptrdiff_t>(ic + ir) * ldc + jc + jr
                                   : c + static_cast<std::ptrdiff_t>(jc + jr) * ldc + ic + ir;
          const int nr = std::min(kNr, nc - jr);
          f.tile_kernel(mr, nr)(kc, ap, a_stride, bp, tile, ldc, mr, nr, st);
        };
        for (int ir = 0; ir < mc; ir += kMr) {
          for (int jr = 0; jr < nc; jr += kNr) tile_at(ir, jr);
        }
      }
    }
  }
}

Trans Flip(Trans t) { return t == Trans::kNo ? Trans::kYes : Trans::kNo; }

template <bool kBf16, int kMr, int kNr>
void RunFamily(const Family& f, Trans ta, Trans tb, int m, int n, int k, float alpha,
               const float* a, int lda, const float* b, int ldb, float beta, float* c, int ldc,
               const Epilogue& ep) {
  // A product with few rows (an output layer: m = 1 or 6) would fill 1 or 6 of the
  // 16 rows of every tile; its transpose C^T = op(B)^T op(A)^T fills them all. Decided
  // on 16 rows for every family, so that the AVX-512 family transposes the same shapes.
  if (m <= 8 && n > m) {
    Driver<kBf16, kMr, kNr>(f, Flip(tb), Flip(ta), n, m, k, alpha, b, ldb, a, lda, beta, c, ldc, ep,
                            true);
  } else {
    Driver<kBf16, kMr, kNr>(f, ta, tb, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc, ep, false);
  }
}

template <bool kBf16>
void Run(PackedIsa isa, Trans ta, Trans tb, int m, int n, int k, float alpha, const float* a,
         int lda, const float* b, int ldb, float beta, float* c, int ldc, const Epilogue& ep) {
  const Family f = FamilyOf(isa);
  if (f.mr == 32) {
    RunFamily<kBf16, 32, 12>(f, ta, tb, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc, ep);
  } else {
    RunFamily<kBf16, 16, 6>(f, ta, tb, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc, ep);
  }
}

// k = 0 or alpha = 0: C = beta C, then the epilogue.
void ScaleOnly(int m, int n, float beta, float* c, int ldc, const Epilogue& epilogue) {
  for (int j = 0; j < n; ++j) {
    float* col = c + static_cast<std::ptrdiff_t>(j) * ldc;
    for (int i = 0; i < m; ++i) col[i] = beta == 0.0f ? 0.0f : beta * col[i];
  }
  ApplyEpilogue(epilogue, c, ldc, m, n);
}

bool UseBf16Kernel() {
  const int forced = forced_isa.load(std::memory_order_relaxed);
  return CpuFeatures().avx512bf16 && (forced < 0 || forced == static_cast<int>(PackedIsa::kAvx512));
}

}  // namespace

bool PackedIsaAvailable(PackedIsa isa) {
  switch (isa) {
    case PackedIsa::kPortable:
      return true;
    case PackedIsa::kAvx2:
      return SOFTARM_NN_X86 && CpuFeatures().avx2 && CpuFeatures().fma;
    case PackedIsa::kAvx512:
      return SOFTARM_NN_X86 && CpuFeatures().avx512f && CpuFeatures().avx512dq &&
             CpuFeatures().avx512vl && CpuFeatures().avx2 && CpuFeatures().fma;
  }
  return false;
}

PackedIsa DefaultPackedIsa() {
  const int forced = forced_isa.load(std::memory_order_relaxed);
  if (forced >= 0) return static_cast<PackedIsa>(forced);
  static const PackedIsa widest = PackedIsaAvailable(PackedIsa::kAvx512) ? PackedIsa::kAvx512
                                  : PackedIsaAvailable(PackedIsa::kAvx2) ? PackedIsa::kAvx2
                                                                         : PackedIsa::kPortable;
  return widest;
}

const char* PackedIsaName(PackedIsa isa) {
  switch (isa) {
    case PackedIsa::kAvx512:
      return "packed_avx512_32x12";
    case PackedIsa::kAvx2:
      return "packed_avx2_16x6";
    case PackedIsa::kPortable:
      break;
  }
  return "packed_generic_16x6";
}

int PackedPanelColumns(PackedIsa isa) { return FamilyOf(isa).nr; }

void PackedGemmOn(PackedIsa isa, Trans trans_a, Trans trans_b, int m, int n, int k, float alpha,
                  const float* a, int lda, const float* b, int ldb, float beta, float* c, int ldc,
                  const Epilogue& epilogue) {
  if (m <= 0 || n <= 0) return;
  if (k == 0 || alpha == 0.0f) {
    ScaleOnly(m, n, beta, c, ldc, epilogue);
    return;
  }
  Run<false>(isa, trans_a, trans_b, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc, epilogue);
}

void PackedGemm(Trans trans_a, Trans trans_b, int m, int n, int k, float alpha, const float* a,
                int lda, const float* b, int ldb, float beta, float* c, int ldc,
                const Epilogue& epilogue, Precision precision) {
  if (precision == Precision::kFp32) {
    PackedGemmOn(DefaultPackedIsa(), trans_a, trans_b, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc,
                 epilogue);
    return;
  }
  if (m <= 0 || n <= 0) return;
  if (k == 0 || alpha == 0.0f) {
    ScaleOnly(m, n, beta, c, ldc, epilogue);
    return;
  }
  if (UseBf16Kernel()) {
    PackedGemmBf16Avx512(trans_a, trans_b, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc, epilogue);
    return;
  }
  Run<true>(DefaultPackedIsa(), trans_a, trans_b, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc,
            epilogue);
}

const char* PackedKernelName(Precision precision) {
  const PackedIsa isa = DefaultPackedIsa();
  if (precision == Precision::kBf16) {
    if (UseBf16Kernel()) return PackedBf16KernelName();
    switch (isa) {
      case PackedIsa::kAvx512:
        return "bf16_emulated_packed_avx512_32x12";
      case PackedIsa::kAvx2:
        return "bf16_emulated_packed_avx2_16x6";
      case PackedIsa::kPortable:
        break;
    }
    return "bf16_emulated_packed_generic_16x6";
  }
  return PackedIsaName(isa);
}

void ForcePackedIsa(std::optional<PackedIsa> isa) {
  forced_isa.store(isa ? static_cast<int>(*isa) : -1, std::memory_order_relaxed);
}

}  // namespace softarm::nn
