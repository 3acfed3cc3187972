#include "tests/nn/gemm_peers.h"

#include <cblas.h>
#include <dlfcn.h>
#include <dnnl.h>

#include <cstdint>

namespace softarm::nn::peers {
namespace {

// BLIS's typed API, as declared in blis.h (trans_t: BLIS_NO_TRANSPOSE = 0,
// BLIS_TRANSPOSE = 8; dim_t and inc_t are int64_t in Debian's build).
using BliSgemm = void (*)(int, int, std::int64_t, std::int64_t, std::int64_t, const float*,
                          const float*, std::int64_t, std::int64_t, const float*, std::int64_t,
                          std::int64_t, const float*, float*, std::int64_t, std::int64_t);
using BliSetThreads = void (*)(std::int64_t);
constexpr int kBliNoTranspose = 0x0;
constexpr int kBliTranspose = 0x8;

struct Blis {
  BliSgemm sgemm = nullptr;
  BliSetThreads set_threads = nullptr;
};

const Blis& LoadBlis() {
  static const Blis blis = [] {
    Blis b;
    void* handle = dlopen("libblis.so.4", RTLD_NOW | RTLD_LOCAL);
    if (handle == nullptr) return b;
    b.sgemm = reinterpret_cast<BliSgemm>(dlsym(handle, "bli_sgemm"));
    b.set_threads = reinterpret_cast<BliSetThreads>(dlsym(handle, "bli_thread_set_num_threads"));
    return b;
  }();
  return blis;
}

}  // namespace

void OpenBlasGemm(Trans ta, Trans tb, int m, int n, int k, float alpha, const float* a, int lda,
                  const float* b, int ldb, float beta, float* c, int ldc) {
  cblas_sgemm(CblasColMajor, ta == Trans::kYes ? CblasTrans : CblasNoTrans,
              tb == Trans::kYes ? CblasTrans : CblasNoTrans, m, n, k, alpha, a, lda, b, ldb, beta,
              c, ldc);
}

bool BlisAvailable() { return LoadBlis().sgemm != nullptr; }

void BlisGemm(Trans ta, Trans tb, int m, int n, int k, float alpha, const float* a, int lda,
              const float* b, int ldb, float beta, float* c, int ldc) {
  // Column-major: row stride 1, column stride ld.
  LoadBlis().sgemm(ta == Trans::kYes ? kBliTranspose : kBliNoTranspose,
                   tb == Trans::kYes ? kBliTranspose : kBliNoTranspose, m, n, k, &alpha, a, 1, lda,
                   b, 1, ldb, &beta, c, 1, ldc);
}

void OneDnnGemm(Trans ta, Trans tb, int m, int n, int k, float alpha, const float* a, int lda,
                const float* b, int ldb, float beta, float* c, int ldc) {
  // Column-major C = op(A) op(B) is row-major C^T = op(B)^T op(A)^T.
  dnnl_sgemm(tb == Trans::kYes ? 'T' : 'N', ta == Trans::kYes ? 'T' : 'N', n, m, k, alpha, b, ldb,
             a, lda, beta, c, ldc);
}

void SetPeerThreads(int threads) {
  openblas_set_num_threads(threads);
  if (LoadBlis().set_threads != nullptr) LoadBlis().set_threads(threads);
  // oneDNN runs on the OpenMP runtime it was built with (libgomp, loaded with it).
  using OmpSetThreads = void (*)(int);
  if (auto set = reinterpret_cast<OmpSetThreads>(dlsym(RTLD_DEFAULT, "omp_set_num_threads"))) {
    set(threads);
  }
}

}  // namespace softarm::nn::peers
