// Internal to libs/nn: the element-wise epilogue (libs/nn/gemm.h) as the GEMM kernels
// apply it while storing C, in scalar form and as one 8-float AVX2 column chunk.
//
// Contract: EpilogueScalar() returns the epilogue of one element of C at (row, col) of
// the product; StoreEpilogue8() adds beta * dst (beta != 0), applies the epilogue and
// stores 8 floats at dst, rows row..row+7 of column col. kBiasTanh has no vector form:
// callers take the scalar path for it. Nothing here blocks or fails.
#ifndef SOFTARM_LIBS_NN_EPILOGUE_STORE_H_
#define SOFTARM_LIBS_NN_EPILOGUE_STORE_H_

#include <algorithm>
#include <cmath>
#include <cstddef>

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
#endif  // __x86_64__

}  // namespace softarm::nn::internal

#endif  // SOFTARM_LIBS_NN_EPILOGUE_STORE_H_
