// Internal to libs/nn: the element-wise epilogue (libs/nn/gemm.h) as the GEMM kernels
// apply it while storing C, in scalar form, as one 8-float AVX2 column chunk and as one
// masked 16-float AVX-512 column chunk.
//
// Contract: EpilogueScalar() returns the epilogue of one element of C at (row, col) of
// the product; StoreEpilogue8() adds beta * dst (beta != 0), applies the epilogue and
// stores 8 floats at dst, rows row..row+7 of column col. StoreEpilogue16() scales by
// alpha first and stores only the rows of `mask` (masked loads never touch the rows
// outside C); it must only run where the CPU has AVX-512F. kBiasTanh has no vector
// form: callers take the scalar path for it (VectorStore() says when), StoreTile() is
// that path for a whole tile. Nothing here blocks or fails.
#ifndef SOFTARM_LIBS_NN_EPILOGUE_STORE_H_
#define SOFTARM_LIBS_NN_EPILOGUE_STORE_H_

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "libs/nn/gemm.h"

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace softarm::nn::internal {

inline float EpilogueScalar(const Epilogue& ep, float v, int row, int col) {
  switch (ep.op) {
    case EpilogueOp::kNone:
      return v;
    case EpilogueOp::kBias:
      return v + ep.bias[row];
    case EpilogueOp::kBiasRelu:
      return std::max(v + ep.bias[row], 0.0f);
    case EpilogueOp::kBiasTanh:
      return std::tanh(v + ep.bias[row]);
    case EpilogueOp::kReluGrad:
      return ep.aux[static_cast<std::ptrdiff_t>(col) * ep.ld_aux + row] > 0.0f ? v : 0.0f;
    case EpilogueOp::kTanhGrad: {
      const float a = ep.aux[static_cast<std::ptrdiff_t>(col) * ep.ld_aux + row];
      return v * (1.0f - a * a);
    }
  }
  return v;
}

// How one tile is written back: C = alpha * acc + beta * C, then the epilogue when this
// is the last k block (ep != nullptr). row0/col0 locate the tile in the product the
// driver computes, for bias and aux. transposed: the driver computes C^T (m small, see
// the drivers), so tile element (i, j) is C(j, i), stored at c[i * ldc + j].
struct TileStore {
  float alpha = 1.0f;
  float beta = 0.0f;
  const Epilogue* ep = nullptr;
  int row0 = 0;
  int col0 = 0;
  bool transposed = false;
};

// Writes the valid mr x nr part of an accumulator tile of kMr rows per column.
template <int kMr>
void StoreTile(const float* acc, float* c, int ldc, int mr, int nr, const TileStore& st) {
  if (st.transposed) {
    for (int i = 0; i < mr; ++i) {
      float* row = c + static_cast<std::ptrdiff_t>(i) * ldc;
      for (int j = 0; j < nr; ++j) {
        float v = st.alpha * acc[j * kMr + i];
        if (st.beta != 0.0f) v += st.beta * row[j];
        if (st.ep != nullptr) v = EpilogueScalar(*st.ep, v, st.col0 + j, st.row0 + i);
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
      if (st.ep != nullptr) v = EpilogueScalar(*st.ep, v, st.row0 + i, st.col0 + j);
      col[i] = v;
    }
  }
}

// Whether a tile can be stored in place by the vector store (no transposed store, no
// tanh, which has no vector form).
inline bool VectorStore(const TileStore& st) {
  return !st.transposed && (st.ep == nullptr || st.ep->op != EpilogueOp::kBiasTanh);
}

#if defined(__x86_64__)
#define SOFTARM_NN_AVX2 __attribute__((target("avx2,fma")))
#define SOFTARM_NN_AVX2_INLINE __attribute__((target("avx2,fma"), always_inline)) inline

SOFTARM_NN_AVX2_INLINE void StoreEpilogue8(__m256 v, float* dst, int row, int col, float beta,
                                           const Epilogue* ep) {
  if (beta != 0.0f) v = _mm256_fmadd_ps(_mm256_set1_ps(beta), _mm256_loadu_ps(dst), v);
  if (ep != nullptr) {
    switch (ep->op) {
      case EpilogueOp::kNone:
        break;
      case EpilogueOp::kBias:
        v = _mm256_add_ps(v, _mm256_loadu_ps(ep->bias + row));
        break;
      case EpilogueOp::kBiasRelu:
        v = _mm256_max_ps(_mm256_add_ps(v, _mm256_loadu_ps(ep->bias + row)), _mm256_setzero_ps());
        break;
      case EpilogueOp::kReluGrad: {
        const __m256 a =
            _mm256_loadu_ps(ep->aux + static_cast<std::ptrdiff_t>(col) * ep->ld_aux + row);
        v = _mm256_and_ps(v, _mm256_cmp_ps(a, _mm256_setzero_ps(), _CMP_GT_OQ));
        break;
      }
      case EpilogueOp::kTanhGrad: {
        const __m256 a =
            _mm256_loadu_ps(ep->aux + static_cast<std::ptrdiff_t>(col) * ep->ld_aux + row);
        v = _mm256_mul_ps(v, _mm256_sub_ps(_mm256_set1_ps(1.0f), _mm256_mul_ps(a, a)));
        break;
      }
      case EpilogueOp::kBiasTanh:
        break;  // never here: such tiles take the scalar store
    }
  }
  _mm256_storeu_ps(dst, v);
}

#define SOFTARM_NN_AVX512_INLINE \
  __attribute__((target("avx512f,avx512vl,avx512dq,avx2,fma"), always_inline)) inline

// The mask of the first n of 16 lanes (none for n <= 0, all for n >= 16).
inline __mmask16 FirstLanes(int n) {
  return static_cast<__mmask16>(n >= 16 ? 0xffffu : (1u << std::max(n, 0)) - 1u);
}

SOFTARM_NN_AVX512_INLINE void StoreEpilogue16(__m512 v, float* dst, int row, int col, float alpha,
                                              float beta, const Epilogue* ep, __mmask16 mask) {
  if (alpha != 1.0f) v = _mm512_mul_ps(v, _mm512_set1_ps(alpha));
  if (beta != 0.0f) v = _mm512_fmadd_ps(_mm512_set1_ps(beta), _mm512_maskz_loadu_ps(mask, dst), v);
  if (ep != nullptr) {
    const float* aux = ep->aux == nullptr
                           ? nullptr
                           : ep->aux + static_cast<std::ptrdiff_t>(col) * ep->ld_aux + row;
    switch (ep->op) {
      case EpilogueOp::kNone:
        break;
      case EpilogueOp::kBias:
        v = _mm512_add_ps(v, _mm512_maskz_loadu_ps(mask, ep->bias + row));
        break;
      case EpilogueOp::kBiasRelu:
        v = _mm512_max_ps(_mm512_add_ps(v, _mm512_maskz_loadu_ps(mask, ep->bias + row)),
                          _mm512_setzero_ps());
        break;
      case EpilogueOp::kReluGrad: {
        const __mmask16 positive =
            _mm512_cmp_ps_mask(_mm512_maskz_loadu_ps(mask, aux), _mm512_setzero_ps(), _CMP_GT_OQ);
        v = _mm512_maskz_mov_ps(positive, v);
        break;
      }
      case EpilogueOp::kTanhGrad: {
        const __m512 x = _mm512_maskz_loadu_ps(mask, aux);
        v = _mm512_mul_ps(v, _mm512_sub_ps(_mm512_set1_ps(1.0f), _mm512_mul_ps(x, x)));
        break;
      }
      case EpilogueOp::kBiasTanh:
        break;  // never here: such tiles take the scalar store
    }
  }
  _mm512_mask_storeu_ps(dst, mask, v);
}

// The store of a (16 kVecs) x kCols AVX-512 accumulator tile (both 32-row kernels, fp32
// and bf16): in place through StoreEpilogue16 with row masks, or, for the transposed and
// tanh stores, spilled and written by StoreTile<32>. The loops run to the constant
// kCols, so that acc stays in registers.
template <int kVecs, int kCols>
SOFTARM_NN_AVX512_INLINE void StoreAvx512Tile(const __m512 (&acc)[kCols][kVecs], float* c, int ldc,
                                              int mr, int nr, const TileStore& st) {
  if (VectorStore(st)) {
#pragma GCC unroll 2
    for (int v = 0; v < kVecs; ++v) {
      const __mmask16 mask = FirstLanes(mr - 16 * v);
#pragma GCC unroll 12
      for (int j = 0; j < kCols; ++j) {
        if (j >= nr) break;
        StoreEpilogue16(acc[j][v], c + static_cast<std::ptrdiff_t>(j) * ldc + 16 * v,
                        st.row0 + 16 * v, st.col0 + j, st.alpha, st.beta, st.ep, mask);
      }
    }
    return;
  }
  alignas(64) float tile[32 * 12];
#pragma GCC unroll 12
  for (int j = 0; j < kCols; ++j) {
#pragma GCC unroll 2
    for (int v = 0; v < kVecs; ++v) _mm512_store_ps(tile + j * 32 + 16 * v, acc[j][v]);
  }
  StoreTile<32>(tile, c, ldc, mr, nr, st);
}
#endif  // __x86_64__

}  // namespace softarm::nn::internal

#endif  // SOFTARM_LIBS_NN_EPILOGUE_STORE_H_
