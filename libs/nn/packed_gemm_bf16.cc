#include "libs/nn/packed_gemm_bf16.h"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include "libs/nn/epilogue_store.h"

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace softarm::nn {

#if defined(__x86_64__)
namespace {

using internal::FirstLanes;
using internal::StoreTile;
using internal::TileStore;
using internal::VectorStore;

// 32 rows (two 16-lane vectors of bf16 pairs) x 12 columns: 24 accumulators, 2 A
// vectors, 1 broadcast: 27 of the 32 zmm registers. Packed panels hold one 32-bit word
// per bf16 pair (k = 2p, 2p + 1): A as 32 rows per pair, B as 12 columns per pair.
constexpr int kMr = 32;
constexpr int kNr = 12;
constexpr int kKc = 512;  // k per block (256 pairs: a 32 KiB A panel)
constexpr int kMc = 128;

#define SOFTARM_BF16 \
  __attribute__((target("avx512f,avx512bw,avx512vl,avx512dq,avx512bf16,avx2,fma")))
#define SOFTARM_BF16_INLINE                                                        \
  __attribute__((target("avx512f,avx512bw,avx512vl,avx512dq,avx512bf16,avx2,fma"), \
                 always_inline)) inline

// 16 pairs (lo[i], hi[i]) as 16 words, each rounded to bf16 (nearest even).
SOFTARM_BF16_INLINE __m512i Pairs16(__m512 lo, __m512 hi) {
  const __m512i l = _mm512_cvtepu16_epi32(reinterpret_cast<__m256i>(_mm512_cvtneps_pbh(lo)));
  const __m512i h = _mm512_cvtepu16_epi32(reinterpret_cast<__m256i>(_mm512_cvtneps_pbh(hi)));
  return _mm512_or_si512(l, _mm512_slli_epi32(h, 16));
}

// 32 consecutive floats x[0..n) (zero past n) as 16 words: pair t = (x[2t], x[2t + 1]).
SOFTARM_BF16_INLINE __m512i RunOfPairs(const float* x, int n) {
  const __m512 lo = _mm512_maskz_loadu_ps(FirstLanes(n), x);
  const __m512 hi = _mm512_maskz_loadu_ps(FirstLanes(n - 16), x + 16);
  return reinterpret_cast<__m512i>(_mm512_cvtne2ps_pbh(hi, lo));
}

// Words laid out pair by pair, `lanes` words per pair (32 for A, 12 for B): the `count`
// values of one row of A (or one column of B) that runs along k, contiguous in memory,
// go to word `lane` of pairs 0..(count+1)/2. Scatters 16 pairs at a time.
SOFTARM_BF16 void ScatterRun(const float* src, int count, int lanes, int lane, std::uint32_t* out) {
  const __m512i index =
      _mm512_mullo_epi32(_mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15),
                         _mm512_set1_epi32(lanes));
  const int pairs = (count + 1) / 2;
  for (int p = 0; p < pairs; p += 16) {
    const __m512i words = RunOfPairs(src + 2 * p, count - 2 * p);
    _mm512_mask_i32scatter_epi32(out + static_cast<std::ptrdiff_t>(p) * lanes + lane,
                                 FirstLanes(pairs - p), index, words, 4);
  }
}

// op(A) rows [i0, i0 + mc) x k [l0, l0 + kc): panel q, pair p, row r at
// out[(q * kp + p) * 32 + r], zero past row mc and past k.
SOFTARM_BF16 void PackA(Trans ta, const float* a, int lda, int i0, int mc, int l0, int kc,
                        std::uint32_t* out) {
  const int kp = (kc + 1) / 2;
  for (int ip = 0; ip < mc; ip += kMr) {
    const int rows = std::min(kMr, mc - ip);
    std::uint32_t* dst = out + static_cast<std::ptrdiff_t>(ip / kMr) * kp * kMr;
    if (ta == Trans::kNo) {
      // Columns of A run along the rows: two columns (one pair) give 16 words at once.
      for (int p = 0; p < kp; ++p) {
        const float* lo = a + static_cast<std::ptrdiff_t>(l0 + 2 * p) * lda + i0 + ip;
        const bool has_hi = 2 * p + 1 < kc;
        for (int v = 0; v < kMr / 16; ++v) {
          const __mmask16 mask = FirstLanes(rows - 16 * v);
          const __m512 x0 = _mm512_maskz_loadu_ps(mask, lo + 16 * v);
          const __m512 x1 =
              has_hi ? _mm512_maskz_loadu_ps(mask, lo + lda + 16 * v) : _mm512_setzero_ps();
          _mm512_store_si512(dst + p * kMr + 16 * v, Pairs16(x0, x1));
        }
      }
      continue;
    }
    // Rows of op(A) run along k.
    if (rows < kMr) std::memset(dst, 0, static_cast<std::size_t>(kp) * kMr * sizeof(*dst));
    for (int r = 0; r < rows; ++r) {
      ScatterRun(a + static_cast<std::ptrdiff_t>(i0 + ip + r) * lda + l0, kc, kMr, r, dst);
    }
  }
}

// op(B) k [l0, l0 + kc) x columns [0, n): panel q, pair p, column c at
// out[(q * kp + p) * 12 + c], zero past column n and past k.
SOFTARM_BF16 void PackB(Trans tb, const float* b, int ldb, int l0, int kc, int n,
                        std::uint32_t* out) {
  const int kp = (kc + 1) / 2;
  for (int jp = 0; jp < n; jp += kNr) {
    const int cols = std::min(kNr, n - jp);
    std::uint32_t* dst = out + static_cast<std::ptrdiff_t>(jp / kNr) * kp * kNr;
    if (tb == Trans::kYes) {
      // Rows of B run along the columns: two rows (one pair) give 12 words at once.
      const __mmask16 mask = FirstLanes(cols);
      for (int p = 0; p < kp; ++p) {
        const float* lo = b + static_cast<std::ptrdiff_t>(l0 + 2 * p) * ldb + jp;
        const __m512 x0 = _mm512_maskz_loadu_ps(mask, lo);
        const __m512 x1 =
            2 * p + 1 < kc ? _mm512_maskz_loadu_ps(mask, lo + ldb) : _mm512_setzero_ps();
        _mm512_mask_storeu_epi32(dst + p * kNr, FirstLanes(kNr), Pairs16(x0, x1));
      }
      continue;
    }
    // Columns of op(B) run along k.
    if (cols < kNr) std::memset(dst, 0, static_cast<std::size_t>(kp) * kNr * sizeof(*dst));
    for (int cc = 0; cc < cols; ++cc) {
      ScatterRun(b + static_cast<std::ptrdiff_t>(jp + cc) * ldb + l0, kc, kNr, cc, dst);
    }
  }
}

// A (16 kVecs) x kCols tile over kp pairs; kVecs = 1 takes a last A panel of at most 16
// rows, kCols = 4 or 8 a last B panel of at most that many columns.
template <int kVecs, int kCols>
SOFTARM_BF16 void Kernel(int kp, const std::uint32_t* __restrict a,
                         const std::uint32_t* __restrict b, float* c, int ldc, int mr, int nr,
                         const TileStore& st) {
  __m512 acc[kCols][kVecs];
#pragma GCC unroll 12
  for (int j = 0; j < kCols; ++j) {
#pragma GCC unroll 2
    for (int v = 0; v < kVecs; ++v) acc[j][v] = _mm512_setzero_ps();
  }
#pragma GCC unroll 2
  for (int p = 0; p < kp; ++p) {
    __m512bh av[kVecs];
#pragma GCC unroll 2
    for (int v = 0; v < kVecs; ++v) {
      av[v] = reinterpret_cast<__m512bh>(_mm512_load_si512(a + 16 * v));
    }
#pragma GCC unroll 12
    for (int j = 0; j < kCols; ++j) {
      const auto bv = reinterpret_cast<__m512bh>(_mm512_set1_epi32(static_cast<int>(b[j])));
#pragma GCC unroll 2
      for (int v = 0; v < kVecs; ++v) acc[j][v] = _mm512_dpbf16_ps(acc[j][v], av[v], bv);
    }
    a += kMr;
    b += kNr;
  }
  internal::StoreAvx512Tile<kVecs, kCols>(acc, c, ldc, mr, nr, st);
}

using TileKernel = void (*)(int, const std::uint32_t*, const std::uint32_t*, float*, int, int, int,
                            const TileStore&);

TileKernel KernelFor(int mr, int nr) {
  if (mr <= 16) {
    if (nr <= 4) return &Kernel<1, 4>;
    if (nr <= 8) return &Kernel<1, 8>;
    return &Kernel<1, 12>;
  }
  if (nr <= 4) return &Kernel<2, 4>;
  if (nr <= 8) return &Kernel<2, 8>;
  return &Kernel<2, 12>;
}

std::uint32_t* Scratch(std::vector<std::uint32_t>& buffer, std::size_t n) {
  constexpr std::size_t kAlign = 64 / sizeof(std::uint32_t);
  if (buffer.size() < n + kAlign) buffer.resize(n + kAlign);
  std::uint32_t* base = buffer.data();
  const auto misalign = (reinterpret_cast<std::uintptr_t>(base) / sizeof(std::uint32_t)) % kAlign;
  return base + (kAlign - misalign) % kAlign;
}

// transposed: computes C^T = op(A) op(B) where the caller's C is stored row-major in c.
void Driver(Trans ta, Trans tb, int m, int n, int k, float alpha, const float* a, int lda,
            const float* b, int ldb, float beta, float* c, int ldc, const Epilogue& ep,
            bool transposed) {
  thread_local std::vector<std::uint32_t> a_buffer, b_buffer;
  const int k_blocks = (k + kKc - 1) / kKc;
  int kcb = (k + k_blocks - 1) / k_blocks;
  kcb += kcb % 2;  // whole pairs, except possibly in the last block
  const int kpb = kcb / 2;
  std::uint32_t* a_pack = Scratch(a_buffer, static_cast<std::size_t>(kMc) * kpb);
  std::uint32_t* b_pack =
      Scratch(b_buffer, static_cast<std::size_t>((n + kNr - 1) / kNr * kNr) * kpb);
  const Epilogue* last_ep = ep.op == EpilogueOp::kNone ? nullptr : &ep;
  for (int pc = 0; pc < k; pc += kcb) {
    const int kc = std::min(kcb, k - pc);
    const int kp = (kc + 1) / 2;
    PackB(tb, b, ldb, pc, kc, n, b_pack);
    TileStore st;
    st.alpha = alpha;
    st.beta = pc == 0 ? beta : 1.0f;
    st.ep = pc + kc >= k ? last_ep : nullptr;
    st.transposed = transposed;
    for (int ic = 0; ic < m; ic += kMc) {
      const int mc = std::min(kMc, m - ic);
      PackA(ta, a, lda, ic, mc, pc, kc, a_pack);
      for (int ir = 0; ir < mc; ir += kMr) {
        const int mr = std::min(kMr, mc - ir);
        const std::uint32_t* ap = a_pack + static_cast<std::ptrdiff_t>(ir / kMr) * kp * kMr;
        for (int jr = 0; jr < n; jr += kNr) {
          const int nr = std::min(kNr, n - jr);
          st.row0 = ic + ir;
          st.col0 = jr;
          float* tile = transposed ? c + static_cast<std::ptrdiff_t>(ic + ir) * ldc + jr
                                   : c + static_cast<std::ptrdiff_t>(jr) * ldc + ic + ir;
          KernelFor(mr, nr)(kp, ap, b_pack + static_cast<std::ptrdiff_t>(jr / kNr) * kp * kNr, tile,
                            ldc, mr, nr, st);
        }
      }
    }
  }
}

Trans Flip(Trans t) { return t == Trans::kNo ? Trans::kYes : Trans::kNo; }

}  // namespace

void PackedGemmBf16Avx512(Trans trans_a, Trans trans_b, int m, int n, int k, float alpha,
                          const float* a, int lda, const float* b, int ldb, float beta, float* c,
                          int ldc, const Epilogue& epilogue) {
  // Few rows (an output layer) would fill few of the tile's 32 rows: run the transpose.
  if (m <= 8 && n > m) {
    Driver(Flip(trans_b), Flip(trans_a), n, m, k, alpha, b, ldb, a, lda, beta, c, ldc, epilogue,
           true);
  } else {
    Driver(trans_a, trans_b, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc, epilogue, false);
  }
}

#else  // not x86-64: never called (CpuFeatures() reports no AVX512_BF16)

void PackedGemmBf16Avx512(Trans, Trans, int, int, int, float, const float*, int, const float*, int,
                          float, float*, int, const Epilogue&) {}

#endif

const char* PackedBf16KernelName() { return "avx512bf16_32x12"; }

}  // namespace softarm::nn
