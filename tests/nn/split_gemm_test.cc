// The threaded GEMM (nn::SetGemmThreads()) and its pool (libs/nn/split_pool.h): every
// part runs once and the caller waits for all; a product split into column blocks gives
// C bit for bit as one thread does, for every transpose, epilogue, k blocking and the
// few-rows path; small products stay on the caller.
#include <gtest/gtest.h>

#include <atomic>
#include <cstring>
#include <random>
#include <set>
#include <thread>
#include <vector>

#include "libs/nn/gemm.h"
#include "libs/nn/split_pool.h"

namespace softarm::nn {
namespace {

TEST(SplitPoolTest, RunsEveryPartOnceOnItsOwnThreadAndReturnsAfterAll) {
  SplitPool pool(3);
  ASSERT_EQ(pool.threads(), 3);
  struct Ctx {
    std::atomic<int> calls[3] = {0, 0, 0};
    std::thread::id ids[3];
  } ctx;
  for (int round = 0; round < 200; ++round) {
    pool.Run(
        3,
        [](void* c, int part) {
          auto& x = *static_cast<Ctx*>(c);
          // The caller's part finishes first: Run() must still wait for the helpers.
          if (part != 0) std::this_thread::sleep_for(std::chrono::microseconds(50));
          x.ids[part] = std::this_thread::get_id();
          x.calls[part].fetch_add(1);
        },
        &ctx);
    for (int p = 0; p < 3; ++p) ASSERT_EQ(ctx.calls[p].load(), round + 1) << "part " << p;
  }
  EXPECT_EQ(ctx.ids[0], std::this_thread::get_id());
  EXPECT_EQ(std::set<std::thread::id>(ctx.ids, ctx.ids + 3).size(), 3u);
  // Fewer parts than threads: only those run.
  pool.Run(
      1, [](void* c, int part) { static_cast<Ctx*>(c)->calls[part].fetch_add(1); }, &ctx);
  EXPECT_EQ(ctx.calls[0].load(), 201);
  EXPECT_EQ(ctx.calls[1].load(), 200);
}

TEST(SplitPoolTest, HelpersThatBlockedWakeForTheNextJob) {
  SplitPool pool(2);
  std::atomic<int> calls{0};
  for (int round = 0; round < 3; ++round) {
    // Past the spin: the helper is asleep on its futex when the job comes.
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    pool.Run(
        2, [](void* c, int) { static_cast<std::atomic<int>*>(c)->fetch_add(1); }, &calls);
  }
  EXPECT_EQ(calls.load(), 6);
}

struct Shape {
  Trans ta, tb;
  int m, n, k;
  EpilogueOp op;
};

// C of one GemmEx call on this thread with `threads` GEMM threads (bitwise).
std::vector<float> Product(const Shape& s, int threads, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  const int lda = (s.ta == Trans::kNo ? s.m : s.k) + 1;
  const int ldb = (s.tb == Trans::kNo ? s.k : s.n) + 2;
  const int ldc = s.m + 3;
  std::vector<float> a(static_cast<std::size_t>(lda) * (s.ta == Trans::kNo ? s.k : s.m));
  std::vector<float> b(static_cast<std::size_t>(ldb) * (s.tb == Trans::kNo ? s.n : s.k));
  std::vector<float> c(static_cast<std::size_t>(ldc) * s.n);
  std::vector<float> bias(s.m), aux(static_cast<std::size_t>(ldc) * s.n);
  for (auto* v : {&a, &b, &c, &bias, &aux}) {
    for (float& x : *v) x = u(rng);
  }
  Epilogue ep;
  ep.op = s.op;
  if (s.op == EpilogueOp::kBias || s.op == EpilogueOp::kBiasRelu || s.op == EpilogueOp::kBiasTanh) {
    ep.bias = bias.data();
  } else if (s.op != EpilogueOp::kNone) {
    ep.aux = aux.data();
    ep.ld_aux = ldc;
  }
  SetGemmThreads(threads);
  const std::uint64_t splits = GemmSplitsThisThread();
  GemmEx(s.ta, s.tb, s.m, s.n, s.k, 0.75f, a.data(), lda, b.data(), ldb, 0.5f, c.data(), ldc, ep);
  // Every shape of the test is big enough to be split.
  EXPECT_EQ(GemmSplitsThisThread() - splits, threads > 1 ? 1u : 0u) << "m=" << s.m << " n=" << s.n;
  SetGemmThreads(1);
  return c;
}

TEST(SplitGemmTest, ColumnBlocksOnTwoAndThreeThreadsAreBitIdenticalToOneThread) {
  const Shape shapes[] = {
      {Trans::kNo, Trans::kNo, 256, 128, 256, EpilogueOp::kBiasRelu},   // hidden forward
      {Trans::kNo, Trans::kNo, 256, 256, 27, EpilogueOp::kBiasTanh},    // first layer
      {Trans::kNo, Trans::kYes, 256, 256, 128, EpilogueOp::kNone},      // weight gradient
      {Trans::kYes, Trans::kNo, 256, 128, 256, EpilogueOp::kReluGrad},  // input gradient
      {Trans::kYes, Trans::kNo, 300, 131, 400, EpilogueOp::kTanhGrad},  // paper widths
      {Trans::kNo, Trans::kNo, 6, 256, 400, EpilogueOp::kBiasTanh},     // few rows: C^T path
      {Trans::kYes, Trans::kYes, 37, 97, 601, EpilogueOp::kBias},       // 3 k blocks, edges
  };
  for (const Shape& s : shapes) {
    const std::vector<float> one = Product(s, 1, 11);
    for (int threads : {2, 3}) {
      const std::vector<float> many = Product(s, threads, 11);
      ASSERT_EQ(one.size(), many.size());
      EXPECT_EQ(std::memcmp(one.data(), many.data(), one.size() * sizeof(float)), 0)
          << "m=" << s.m << " n=" << s.n << " k=" << s.k << " threads=" << threads;
    }
  }
}

TEST(SplitGemmTest, SmallProductsStayOnTheCaller) {
  SetGemmThreads(2);
  std::vector<float> a(32 * 32, 1.0f), b(32 * 32, 1.0f), c(32 * 32);
  const std::uint64_t splits = GemmSplitsThisThread();
  // 65k flops, below kMinSplitFlops.
  Gemm(Trans::kNo, Trans::kNo, 32, 32, 32, 1.0f, a.data(), 32, b.data(), 32, 0.0f, c.data(), 32);
  EXPECT_EQ(GemmSplitsThisThread(), splits);
  EXPECT_EQ(c[0], 32.0f);
  SetGemmThreads(1);
}

TEST(SplitGemmTest, ThreadsBelongToTheCallingThread) {
  SetGemmThreads(2);
  EXPECT_EQ(GemmThreads(), 2);
  int other = 0;
  std::thread([&] { other = GemmThreads(); }).join();
  EXPECT_EQ(other, 1);
  SetGemmThreads(1);
  EXPECT_EQ(GemmThreads(), 1);
}

}  // namespace
}  // namespace softarm::nn
