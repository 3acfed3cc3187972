// A fixed set of helper threads that run the parts of one job beside the calling thread:
// what lets one GEMM use two cores (nn::SetGemmThreads(), libs/nn/gemm.h).
//
// Contract: Run(parts, fn, ctx) calls fn(ctx, p) once for every p in [0, parts): part 0
// on the caller, part p on helper p - 1, and returns when all have returned. parts must
// be in [1, threads()]. One Run() at a time: the pool belongs to one calling thread (the
// learner's); a second caller is the caller's bug (assert in debug builds). Helpers spin
// briefly for the next job, because an update issues its GEMMs back to back, and then
// block on a futex (std::atomic::wait), so an idle learner (waiting on the rate limiter)
// leaves the cores to the other processes. Nothing allocates after construction and
// nothing here fails; fn must not throw. The destructor joins the helpers.
#ifndef SOFTARM_LIBS_NN_SPLIT_POOL_H_
#define SOFTARM_LIBS_NN_SPLIT_POOL_H_

#include <atomic>
#include <cstdint>
#include <memory>
#include <thread>
#include <vector>

namespace softarm::nn {

class SplitPool {
 public:
  using PartFn = void (*)(void* ctx, int part);

  // threads >= 1: the caller plus threads - 1 helpers.
  explicit SplitPool(int threads);
  ~SplitPool();
  SplitPool(const SplitPool&) = delete;
  SplitPool& operator=(const SplitPool&) = delete;

  int threads() const { return static_cast<int>(helpers_.size()) + 1; }
  void Run(int parts, PartFn fn, void* ctx);

 private:
  struct Helper {
    std::atomic<std::uint32_t> generation{0};  // bumped once per job for this helper
    std::thread thread;
  };
  void HelperLoop(Helper* self, int part);

  std::vector<std::unique_ptr<Helper>> helpers_;
  PartFn fn_ = nullptr;
  void* ctx_ = nullptr;
  std::atomic<int> pending_{0};  // helper parts of the current job not yet done
  std::atomic<bool> stop_{false};
};

}  // namespace softarm::nn

#endif  // SOFTARM_LIBS_NN_SPLIT_POOL_H_
