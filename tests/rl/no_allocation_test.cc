// Checks that Sample() and Update() make no heap allocation once the learner is built,
// by interposing malloc and friends (which also catches operator new, Eigen and OpenBLAS).
// Sanitizer builds replace the allocator themselves, so there the test is skipped.
#include <dlfcn.h>
#include <gtest/gtest.h>
#include <malloc.h>

#include <atomic>
#include <cstdlib>

#include "libs/rl/learner.h"
#include "tests/rl/learner_test_util.h"

#if defined(__SANITIZE_ADDRESS__)
#define SOFTARM_COUNT_MALLOC 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define SOFTARM_COUNT_MALLOC 0
#endif
#endif
#ifndef SOFTARM_COUNT_MALLOC
#define SOFTARM_COUNT_MALLOC 1
#endif

namespace {
std::atomic<long> g_allocations{0};
std::atomic<bool> g_counting{false};
[[maybe_unused]] void Count() {
  if (g_counting.load(std::memory_order_relaxed))
    g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

#if SOFTARM_COUNT_MALLOC
extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void* __libc_memalign(size_t, size_t);
void* malloc(size_t n) {
  Count();
  return __libc_malloc(n);
}
void* calloc(size_t n, size_t size) {
  Count();
  return __libc_calloc(n, size);
}
void* realloc(void* p, size_t n) {
  Count();
  return __libc_realloc(p, n);
}
void* memalign(size_t alignment, size_t n) {
  Count();
  return __libc_memalign(alignment, n);
}
void* aligned_alloc(size_t alignment, size_t n) {
  Count();
  return __libc_memalign(alignment, n);
}
int posix_memalign(void** out, size_t alignment, size_t n) {
  Count();
  *out = __libc_memalign(alignment, n);
  return *out != nullptr ? 0 : 12;  // ENOMEM
}
}
#endif

namespace softarm::rl {
namespace {

TEST(NoAllocationTest, SampleAndUpdateDoNotAllocate) {
  if (!SOFTARM_COUNT_MALLOC) GTEST_SKIP() << "allocator is replaced by a sanitizer";
  // ddpg, td3, td3 with bf16 GEMM inputs (AVX512_BF16 or the emulation), and td3 with
  // 2 GEMM threads (widths whose products are split, so the helper's buffers count too),
  // and td3 with the teacher term on labelled transitions.
  for (int variant = 0; variant < 5; ++variant) {
    const bool td3 = variant > 0;
    LearnerSettings s = testing::SmallSettings();
    if (variant == 2) s.precision = "bf16";
    if (variant == 3) {
      s.threads = 2;
      s.actor_hidden = {128, 128};
      s.critic_hidden = {128, 128};
      s.batch_size = 64;
    }
    if (variant == 4) s.teacher_coeff = 2.0f;
    s.twin_critics = td3;
    s.replay.prioritized = td3;
    s.max_grad_norm = 1.0f;
    Learner learner(s);
    testing::TeacherLabel half_the_action;
    if (variant == 4) {
      half_the_action = [](const std::vector<float>&, const std::vector<float>& action,
                           std::size_t k) { return 0.5f * action[k]; };
    }
    testing::FillReplay(&learner, 200, 1, half_the_action);
    Batch batch = learner.MakeBatch();
    for (int i = 0; i < 3; ++i) learner.Step(&batch);  // warm-up (lazy BLAS buffers)
    g_allocations = 0;
    g_counting = true;
    for (int i = 0; i < 10; ++i) {
      learner.Step(&batch);
      batch.reward[0] = std::nanf("");  // the refusal path too
      learner.Update(batch);
    }
    g_counting = false;
    EXPECT_EQ(g_allocations.load(), 0) << "variant " << variant;
    EXPECT_EQ(learner.stats().skipped_updates, 10);
    if (variant == 4) {
      EXPECT_GT(learner.stats().teacher_loss, 0.0f);
    }
  }
  nn::SetGemmThreads(1);
}

TEST(NoAllocationTest, CounterSeesAllocations) {
  if (!SOFTARM_COUNT_MALLOC) GTEST_SKIP() << "allocator is replaced by a sanitizer";
  g_allocations = 0;
  g_counting = true;
  auto* p = new std::vector<int>(100);
  g_counting = false;
  delete p;
  EXPECT_GE(g_allocations.load(), 1);
}

}  // namespace
}  // namespace softarm::rl
