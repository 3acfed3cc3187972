#include "libs/rl/learner.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "libs/nn/cpu_features.h"
#include "libs/nn/gemm.h"
#include "tests/rl/learner_test_util.h"

namespace softarm::rl {
namespace {

using testing::FillReplay;
using testing::SameLearnerWeights;
using testing::SameParams;
using testing::SmallSettings;

TEST(LearnerTest, SameSeedGivesBitIdenticalWeights) {
  for (bool td3 : {false, true}) {
    LearnerSettings s = SmallSettings(5);
    s.twin_critics = td3;
    s.target_noise_std = td3 ? 0.2f : 0.0f;
    s.actor_delay = td3 ? 2 : 1;
    s.replay.prioritized = td3;
    Learner a(s), b(s);
    FillReplay(&a, 300, 9);
    FillReplay(&b, 300, 9);
    Batch ba = a.MakeBatch(), bb = b.MakeBatch();
    for (int i = 0; i < 25; ++i) {
      ASSERT_TRUE(a.Step(&ba));
      ASSERT_TRUE(b.Step(&bb));
    }
    EXPECT_TRUE(SameLearnerWeights(a, b)) << "td3=" << td3;
    EXPECT_EQ(a.stats().updates, 25);
    EXPECT_EQ(a.stats().skipped_updates, 0);
    EXPECT_FALSE(SameParams(a.actor(), a.target_actor()));

    s.seed = 6;
    Learner c(s);
    FillReplay(&c, 300, 9);
    Batch bc = c.MakeBatch();
    for (int i = 0; i < 25; ++i) c.Step(&bc);
    EXPECT_FALSE(SameParams(a.actor(), c.actor()));
  }
}

TEST(LearnerTest, TwoGemmThreadsGiveTheWeightsOfOne) {
  // Wide enough that the hidden layers' products are split (nn::kMinSplitFlops).
  LearnerSettings s = SmallSettings(3);
  s.actor_hidden = {128, 128};
  s.critic_hidden = {128, 128};
  s.batch_size = 64;
  Learner one(s);
  s.threads = 2;
  Learner two(s);
  FillReplay(&one, 300, 4);
  FillReplay(&two, 300, 4);
  Batch b1 = one.MakeBatch(), b2 = two.MakeBatch();
  const std::uint64_t splits = nn::GemmSplitsThisThread();
  for (int i = 0; i < 20; ++i) {
    ASSERT_TRUE(one.Step(&b1));
    ASSERT_TRUE(two.Step(&b2));
    EXPECT_EQ(nn::GemmThreads(), 2);  // the last update set this thread's GEMMs up
  }
  EXPECT_GT(nn::GemmSplitsThisThread() - splits, 20u * 4u);  // the hidden layers split
  EXPECT_TRUE(SameLearnerWeights(one, two));
  EXPECT_FALSE(SameParams(one.actor(), one.target_actor()));  // the updates did something
  nn::SetGemmThreads(1);
}

TEST(LearnerTest, TargetsStartEqualAndTrailByTau) {
  LearnerSettings s = SmallSettings();
  s.twin_critics = false;
  s.actor_delay = 1;
  s.target_noise_std = 0.0f;
  s.tau = 0.25f;
  Learner learner(s);
  EXPECT_TRUE(SameParams(learner.actor(), learner.target_actor()));
  EXPECT_TRUE(SameParams(learner.critic(0), learner.target_critic(0)));
  FillReplay(&learner, 100, 1);
  const std::vector<float> old_target(learner.target_actor().params().begin(),
                                      learner.target_actor().params().end());
  Batch batch = learner.MakeBatch();
  ASSERT_TRUE(learner.Step(&batch));
  for (std::size_t i = 0; i < old_target.size(); i += 97) {
    EXPECT_FLOAT_EQ(learner.target_actor().params()[i],
                    0.75f * old_target[i] + 0.25f * learner.actor().params()[i]);
  }
}

// y = r + gamma^n (1 - terminal) Q'(s', mu'(s')), checked through the TD errors the
// update reports (Q(s, a) - y, both from the networks as they were before the step).
TEST(LearnerTest, TargetUsesGammaToTheNAndStopsAtTermination) {
  LearnerSettings s = SmallSettings();
  s.twin_critics = false;
  s.target_noise_std = 0.0f;
  s.actor_delay = 1;
  s.gamma = 0.9f;
  Learner learner(s);
  FillReplay(&learner, 200, 2);
  Batch batch = learner.MakeBatch();
  ASSERT_TRUE(learner.Sample(&batch));
  batch.terminal[0] = 1.0f;
  batch.steps[1] = 3.0f;
  batch.terminal[1] = 0.0f;
  const int b = batch.size;
  nn::MlpWorkspace actor_ws(learner.target_actor(), b), critic_ws(learner.critic(0), b),
      target_ws(learner.critic(0), b);
  const nn::ConstMatrixView next_a = learner.target_actor().Forward(
      nn::ConstMatrixView(batch.next_obs.data(), s.obs_dim, b), &actor_ws);
  Eigen::MatrixXf next_in(s.obs_dim + s.action_dim, b), in(s.obs_dim + s.action_dim, b);
  next_in << batch.next_obs.leftCols(b), next_a;
  in << batch.obs.leftCols(b), batch.action.leftCols(b);
  const Eigen::VectorXf next_q =
      learner.target_critic(0).Forward(nn::View(next_in), &target_ws).row(0).transpose();
  const Eigen::VectorXf q = learner.critic(0).Forward(nn::View(in), &critic_ws).row(0).transpose();
  learner.Update(batch);
  ASSERT_FALSE(learner.stats().skipped);
  for (int j = 0; j < b; ++j) {
    const float y =
        batch.reward[j] + std::pow(0.9f, batch.steps[j]) * (1.0f - batch.terminal[j]) * next_q[j];
    EXPECT_NEAR(learner.td_errors()[static_cast<std::size_t>(j)], q[j] - y, 1e-4f) << j;
  }
  EXPECT_NEAR(learner.td_errors()[0], q[0] - batch.reward[0], 1e-5f);
  EXPECT_NEAR(learner.td_errors()[1], q[1] - batch.reward[1] - 0.729f * next_q[1], 1e-4f);
}

TEST(LearnerTest, DelayedActorUpdatesEveryOtherStep) {
  LearnerSettings s = SmallSettings();
  s.actor_delay = 2;
  Learner learner(s);
  FillReplay(&learner, 100, 1);
  Batch batch = learner.MakeBatch();
  const nn::Mlp initial_target = learner.target_critic(0);
  const nn::Mlp initial_actor = learner.actor();
  learner.Step(&batch);
  EXPECT_FALSE(learner.stats().actor_updated);
  EXPECT_TRUE(SameParams(initial_target, learner.target_critic(0)));
  EXPECT_TRUE(SameParams(initial_actor, learner.actor()));
  EXPECT_FALSE(SameParams(learner.critic(0), learner.target_critic(0)));
  learner.Step(&batch);
  EXPECT_TRUE(learner.stats().actor_updated);
  EXPECT_EQ(learner.stats().actor_updates, 1);
  EXPECT_EQ(learner.num_critics(), 2);
}

TEST(LearnerTest, NonFiniteRewardSkipsUpdateAndChangesNothing) {
  LearnerSettings s = SmallSettings();
  Learner learner(s), reference(s);
  FillReplay(&learner, 100, 1);
  FillReplay(&reference, 100, 1);
  Batch batch = learner.MakeBatch(), ref_batch = reference.MakeBatch();
  learner.Step(&batch);
  reference.Step(&ref_batch);
  ASSERT_TRUE(learner.Sample(&batch));
  batch.reward[3] = std::numeric_limits<float>::quiet_NaN();
  const UpdateStats& stats = learner.Update(batch);
  EXPECT_TRUE(stats.skipped);
  EXPECT_EQ(stats.skipped_updates, 1);
  EXPECT_EQ(stats.updates, 1);
  EXPECT_TRUE(SameLearnerWeights(learner, reference));
  EXPECT_EQ(learner.actor_optimizer().step(), reference.actor_optimizer().step());
  EXPECT_EQ(learner.critic_optimizer(0).m(), reference.critic_optimizer(0).m());

  // A huge finite reward that overflows the squared error also never reaches the weights.
  ASSERT_TRUE(learner.Sample(&batch));
  batch.reward.setConstant(3e38f);
  learner.Update(batch);
  EXPECT_EQ(learner.stats().skipped_updates, 2);
  EXPECT_TRUE(SameLearnerWeights(learner, reference));
  const proto::Network published = learner.ActorProto();
  for (float x : published.layers(0).weights()) ASSERT_TRUE(std::isfinite(x));
}

TEST(LearnerTest, NonFiniteObservationSkipsUpdate) {
  Learner learner(SmallSettings());
  FillReplay(&learner, 100, 1);
  Batch batch = learner.MakeBatch();
  ASSERT_TRUE(learner.Sample(&batch));
  batch.obs(0, 0) = std::numeric_limits<float>::infinity();
  const std::vector<float> before(learner.critic(0).params().begin(),
                                  learner.critic(0).params().end());
  learner.Update(batch);
  EXPECT_TRUE(learner.stats().skipped);
  EXPECT_TRUE(std::equal(before.begin(), before.end(), learner.critic(0).params().begin()));
}

// A one-step bandit: reward -|a - 0.5|^2 summed over dims, every episode terminal. The
// actor must move its output to 0.5 in every dimension.
TEST(LearnerTest, LearnsOneStepBandit) {
  LearnerSettings s = SmallSettings(3);
  s.obs_dim = 2;
  s.action_dim = 2;
  s.replay.capacity = 2000;
  s.batch_size = 64;
  s.actor_optimizer.learning_rate = 3e-3f;
  Learner learner(s);
  Rng rng(1);
  for (int i = 0; i < 2000; ++i) {
    const float obs[2] = {0.0f, 1.0f};
    const float a[2] = {static_cast<float>(2 * rng.Uniform01() - 1),
                        static_cast<float>(2 * rng.Uniform01() - 1)};
    const float r = -((a[0] - 0.5f) * (a[0] - 0.5f) + (a[1] - 0.5f) * (a[1] - 0.5f));
    learner.replay().Add({obs, a, r, obs, true, 1});
  }
  Batch batch = learner.MakeBatch();
  for (int i = 0; i < 1500; ++i) learner.Step(&batch);
  nn::MlpWorkspace ws(learner.actor(), 1);
  const Eigen::MatrixXf obs = (Eigen::MatrixXf(2, 1) << 0.0f, 1.0f).finished();
  const nn::ConstMatrixView action = learner.actor().Forward(nn::View(obs), &ws);
  EXPECT_NEAR(action(0, 0), 0.5f, 0.1f);
  EXPECT_NEAR(action(1, 0), 0.5f, 0.1f);
  EXPECT_LT(learner.stats().critic_loss, 0.05f);
}

// The teacher of the tests below: 0.6 tanh(obs_0) on every chamber.
float TeacherOfObs0(const std::vector<float>& obs, const std::vector<float>&, std::size_t) {
  return 0.6f * std::tanh(obs[0]);
}

// Mean |mu(s) - 0.6 tanh(s_0)| over a fresh batch of states.
double DistanceToTeacher(const Learner& learner) {
  Rng rng(77);
  const int n = 256, od = learner.settings().obs_dim;
  Eigen::MatrixXf obs(od, n);
  for (int j = 0; j < n; ++j) {
    for (int r = 0; r < od; ++r) obs(r, j) = static_cast<float>(rng.Normal());
  }
  nn::MlpWorkspace ws(learner.actor(), n);
  const nn::ConstMatrixView mu = learner.actor().Forward(nn::View(obs), &ws);
  double sum = 0;
  for (int j = 0; j < n; ++j) {
    for (int k = 0; k < mu.rows(); ++k) sum += std::abs(mu(k, j) - 0.6f * std::tanh(obs(0, j)));
  }
  return sum / (n * mu.rows());
}

TEST(LearnerTest, TeacherTermPullsTheActorTowardsTheTeachersActions) {
  LearnerSettings s = SmallSettings(4);
  s.replay.capacity = 2000;
  s.actor_optimizer.learning_rate = 1e-3f;
  auto run = [&](float coeff) {
    LearnerSettings with = s;
    with.teacher_coeff = coeff;
    Learner learner(with);
    FillReplay(&learner, 2000, 9, TeacherOfObs0);
    Batch batch = learner.MakeBatch();
    for (int i = 0; i < 1200; ++i) learner.Step(&batch);
    return std::make_pair(DistanceToTeacher(learner), learner.stats().teacher_loss);
  };
  const auto [taught, taught_loss] = run(10.0f);
  const auto [untaught, untaught_loss] = run(0.0f);
  EXPECT_LT(taught, 0.08) << "the teacher term did not pull the actor";
  EXPECT_GT(untaught, 2 * taught) << "without the term the actor should not find the teacher";
  EXPECT_GT(taught_loss, 0.0f);
  EXPECT_LT(taught_loss, 0.02f);
  EXPECT_EQ(untaught_loss, 0.0f);
}

TEST(LearnerTest, SamplesWithoutATeacherActionUpdateAsWithoutTheTerm) {
  LearnerSettings s = SmallSettings(5);
  LearnerSettings with = s;
  with.teacher_coeff = 3.0f;
  Learner plain(s), taught(with);
  FillReplay(&plain, 300, 9);
  FillReplay(&taught, 300, 9);
  Batch a = plain.MakeBatch(), b = taught.MakeBatch();
  for (int i = 0; i < 20; ++i) {
    plain.Step(&a);
    taught.Step(&b);
  }
  EXPECT_TRUE(SameLearnerWeights(plain, taught));
  EXPECT_EQ(taught.stats().teacher_loss, 0.0f);
}

TEST(LearnerTest, RejectsANegativeOrNonFiniteTeacherCoeff) {
  LearnerSettings s = SmallSettings();
  for (float bad : {-1.0f, std::numeric_limits<float>::quiet_NaN(), 1e7f}) {
    s.teacher_coeff = bad;
    EXPECT_THROW(Learner{s}, std::invalid_argument) << bad;
  }
}

TEST(LearnerTest, GradientClippingBoundsTheStep) {
  LearnerSettings s = SmallSettings();
  s.max_grad_norm = 1e-3f;
  Learner learner(s);
  FillReplay(&learner, 100, 1);
  Batch batch = learner.MakeBatch();
  for (int i = 0; i < 4; ++i) learner.Step(&batch);
  EXPECT_GT(learner.stats().critic_grad_norm, 1e-3f);  // raw norm is reported
  EXPECT_EQ(learner.stats().skipped_updates, 0);
}

TEST(LearnerTest, PaperPresetMatchesThePaper) {
  const LearnerSettings s = *Preset("paper");
  EXPECT_EQ(s.actor_hidden, (std::vector<int>{400, 400, 400, 400}));
  EXPECT_EQ(s.critic_hidden, (std::vector<int>{400, 400}));
  EXPECT_FLOAT_EQ(s.actor_optimizer.learning_rate, 1e-4f);
  EXPECT_FLOAT_EQ(s.critic_optimizer.learning_rate, 1e-3f);
  EXPECT_FLOAT_EQ(s.gamma, 0.99f);
  EXPECT_EQ(s.batch_size, 256);
  EXPECT_FLOAT_EQ(s.tau, 1e-3f);
  EXPECT_EQ(s.replay.capacity, 100'000'000);
  EXPECT_TRUE(s.fit_replay_to_memory);
  EXPECT_FALSE(s.twin_critics);
  EXPECT_EQ(s.obs_dim, 9);
  EXPECT_EQ(s.action_dim, 6);
  EXPECT_FALSE(Preset("nope").has_value());
  EXPECT_TRUE(Validate(*Preset("default")).empty());
}

TEST(LearnerTest, PaperPresetShrinksReplayToFitMemory) {
  LearnerSettings s = *Preset("paper");
  s.replay.max_memory_fraction = 1e-5;  // ~0.2 MB of a ~20 GB machine
  const std::optional<std::uint64_t> available = MemAvailableBytes();
  ASSERT_TRUE(available.has_value());
  Learner learner(s);
  EXPECT_LT(learner.settings().replay.capacity, 100'000'000);
  EXPECT_GT(learner.settings().replay.capacity, 0);
  EXPECT_LE(static_cast<double>(ReplayBytesNeeded(learner.settings().replay)),
            1e-5 * static_cast<double>(*available) * 1.05);
  EXPECT_EQ(learner.replay().capacity(), learner.settings().replay.capacity);
  EXPECT_EQ(learner.actor().num_layers(), 5);
  EXPECT_EQ(learner.critic(0).num_layers(), 3);
  // The same capacity given explicitly, without fitting, is refused with the bytes.
  s.fit_replay_to_memory = false;
  EXPECT_THROW(Learner{s}, std::runtime_error);
}

TEST(LearnerTest, RejectsInvalidSettings) {
  LearnerSettings s = SmallSettings();
  s.tau = 0.0f;
  EXPECT_THROW(Learner{s}, std::invalid_argument);
}

}  // namespace
}  // namespace softarm::rl

namespace softarm::rl {
namespace {

// Configuration checked for what it will do: the learner's memory, from its sizes.
TEST(LearnerMemoryTest, EstimateCountsReplayNetworksAndBatch) {
  LearnerSettings s = *Preset("default");
  s.obs_dim = 9;
  s.action_dim = 6;
  const LearnerMemory m = EstimateLearnerMemory(s);
  EXPECT_EQ(m.replay, 1'000'000u * ((2 * 9 + 6 + 1) * 4 + 2)) << "ReplayBytesNeeded";
  // Actor 9-256-256-6 and two critics 15-256-256-1, five floats per parameter.
  const std::uint64_t actor = 9 * 256 + 256 + 256 * 256 + 256 + 256 * 6 + 6;
  const std::uint64_t critic = 15 * 256 + 256 + 256 * 256 + 256 + 256 + 1;
  EXPECT_EQ(m.networks, 20 * (actor + 2 * critic));
  EXPECT_GT(m.batch, 0u);
  EXPECT_EQ(CheckLearnerMemory(s, std::uint64_t{1} << 30), "");
}

TEST(LearnerMemoryTest, RefusalNamesTheKeyWhosePartIsLargest) {
  LearnerSettings s = *Preset("default");
  s.obs_dim = 9;
  s.action_dim = 6;
  const std::uint64_t gib = std::uint64_t{1} << 30;
  LearnerSettings wide = s;
  wide.actor_hidden = {65536, 65536};
  EXPECT_EQ(CheckLearnerMemory(wide, 64 * gib).rfind("learner.actor_hidden", 0), 0u)
      << CheckLearnerMemory(wide, 64 * gib);
  LearnerSettings big_replay = s;
  big_replay.replay.capacity = 4'000'000'000;
  EXPECT_EQ(CheckLearnerMemory(big_replay, 64 * gib).rfind("learner.replay_capacity", 0), 0u);
  // Sized to memory: the replay is not counted (it is shrunk at start).
  big_replay.fit_replay_to_memory = true;
  EXPECT_EQ(CheckLearnerMemory(big_replay, 64 * gib), "");
  LearnerSettings big_batch = s;
  big_batch.batch_size = 65536;
  big_batch.critic_hidden = {4096, 4096};
  big_batch.replay.capacity = 1000;
  const std::string batch = CheckLearnerMemory(big_batch, gib / 4);
  EXPECT_NE(batch.find("minibatch"), std::string::npos) << batch;
}

}  // namespace
}  // namespace softarm::rl

namespace softarm::rl {
namespace {

double MaxAbsDiff(const nn::Mlp& a, const nn::Mlp& b) {
  double diff = 0.0;
  for (std::size_t i = 0; i < a.num_params(); ++i) {
    diff = std::max(diff, static_cast<double>(std::abs(a.params()[i] - b.params()[i])));
  }
  return diff;
}

// Forward, backward and the Adam steps through the packed kernel (fused epilogues)
// against the reference backend: the same learner after a few updates, with widths that
// are not multiples of the register tile.
TEST(LearnerKernelTest, PackedKernelMatchesReferenceBackendOverUpdates) {
  for (bool td3 : {false, true}) {
    LearnerSettings s = SmallSettings(3);
    s.actor_hidden = {40, 33};
    s.critic_hidden = {37, 20};
    s.batch_size = 45;
    s.twin_critics = td3;
    s.actor_delay = td3 ? 2 : 1;
    auto run = [&](nn::GemmKernel kernel) {
      nn::SetGemmKernel(kernel);
      auto learner = std::make_unique<Learner>(s);
      FillReplay(learner.get(), 300, 4);
      Batch batch = learner->MakeBatch();
      for (int i = 0; i < 4; ++i) EXPECT_TRUE(learner->Step(&batch));
      nn::SetGemmKernel(nn::GemmKernel::kAuto);
      return learner;
    };
    const std::unique_ptr<Learner> ref = run(nn::GemmKernel::kReference);
    const std::unique_ptr<Learner> packed = run(nn::GemmKernel::kPacked);
    // Adam moves each parameter by up to lr = 1e-3 per step whatever the gradient's
    // size, so a kernel that got a gradient wrong would show as ~1e-3 here.
    EXPECT_LT(MaxAbsDiff(packed->actor(), ref->actor()), 2e-5) << "td3=" << td3;
    EXPECT_LT(MaxAbsDiff(packed->target_actor(), ref->target_actor()), 2e-5);
    for (int k = 0; k < ref->num_critics(); ++k) {
      EXPECT_LT(MaxAbsDiff(packed->critic(k), ref->critic(k)), 2e-5) << "td3=" << td3;
    }
    EXPECT_FALSE(SameParams(ref->actor(), ref->target_actor()));
  }
}

// learner.precision bf16 through the portable emulation (what runs on a CPU without
// AVX512_BF16 when a learner is built in code): the update stays finite, moves the
// weights like fp32 does, and is not fp32.
TEST(LearnerKernelTest, Bf16PrecisionTrainsCloseToFp32) {
  LearnerSettings s = SmallSettings(8);
  s.twin_critics = false;
  s.actor_delay = 1;
  Learner fp32(s);
  s.precision = "bf16";
  EXPECT_EQ(Validate(s), "");
  Learner bf16(s);
  FillReplay(&fp32, 300, 5);
  FillReplay(&bf16, 300, 5);
  Batch a = fp32.MakeBatch(), b = bf16.MakeBatch();
  for (int i = 0; i < 20; ++i) {
    ASSERT_TRUE(fp32.Step(&a));
    ASSERT_TRUE(bf16.Step(&b));
  }
  EXPECT_EQ(bf16.stats().skipped_updates, 0);
  EXPECT_FALSE(SameParams(fp32.critic(0), bf16.critic(0)));
  // 20 Adam steps of at most lr = 1e-3 each: the two may drift by some steps, not more.
  EXPECT_LT(MaxAbsDiff(fp32.critic(0), bf16.critic(0)), 2e-2);
  EXPECT_LT(MaxAbsDiff(fp32.actor(), bf16.actor()), 2e-2);
  EXPECT_NEAR(fp32.stats().critic_loss, bf16.stats().critic_loss,
              0.05 * std::abs(fp32.stats().critic_loss) + 1e-3);
}

TEST(LearnerKernelTest, PrecisionKeyAcceptsBf16OnlyWithAvx512Bf16) {
  const config::Keys<LearnerSettings> keys = LearnerSettingsKeys();
  const config::Key<LearnerSettings>* key = keys.Find("precision");
  ASSERT_NE(key, nullptr);
  LearnerSettings s;
  EXPECT_EQ(key->get(s), "fp32");
  key->set(s, "fp32");
  EXPECT_FALSE(key->check(s).has_value());
  key->set(s, "fp16");
  ASSERT_TRUE(key->check(s).has_value());
  EXPECT_NE(key->check(s)->find("fp32 or bf16"), std::string::npos);
  key->set(s, "bf16");
  if (nn::CpuFeatures().avx512bf16) {
    EXPECT_FALSE(key->check(s).has_value());
  } else {
    ASSERT_TRUE(key->check(s).has_value());
    EXPECT_NE(key->check(s)->find("AVX512_BF16"), std::string::npos) << *key->check(s);
  }
  s.precision = "fp16";
  EXPECT_NE(Validate(s).find("precision"), std::string::npos);
}

// auto is accepted everywhere and is bf16 exactly where the CPU has AVX512_BF16.
TEST(LearnerKernelTest, PrecisionAutoIsBf16WhereTheCpuHasIt) {
  const config::Keys<LearnerSettings> keys = LearnerSettingsKeys();
  const config::Key<LearnerSettings>* key = keys.Find("precision");
  ASSERT_NE(key, nullptr);
  LearnerSettings s;
  key->set(s, "auto");
  EXPECT_FALSE(key->check(s).has_value());
  EXPECT_EQ(Validate(s), "");
  EXPECT_EQ(LearnerPrecision(s),
            nn::CpuFeatures().avx512bf16 ? nn::Precision::kBf16 : nn::Precision::kFp32);
  s.precision = "fp32";
  EXPECT_EQ(LearnerPrecision(s), nn::Precision::kFp32);
}

// learner.gemm picks the process's kernel (the learner service and the trainer set it):
// the three names map to their kernels and anything else is refused, naming the choices.
TEST(LearnerKernelTest, GemmKeyMapsTheThreeKernelsAndRefusesOthers) {
  const config::Keys<LearnerSettings> keys = LearnerSettingsKeys();
  const config::Key<LearnerSettings>* key = keys.Find("gemm");
  ASSERT_NE(key, nullptr);
  LearnerSettings s;
  EXPECT_EQ(key->get(s), "auto");
  EXPECT_EQ(LearnerGemmKernel(s), nn::GemmKernel::kAuto);
  const std::pair<const char*, nn::GemmKernel> kernels[] = {
      {"auto", nn::GemmKernel::kAuto},
      {"packed", nn::GemmKernel::kPacked},
      {"reference", nn::GemmKernel::kReference}};
  for (const auto& [name, kernel] : kernels) {
    key->set(s, name);
    EXPECT_FALSE(key->check(s).has_value()) << name;
    EXPECT_EQ(LearnerGemmKernel(s), kernel) << name;
    EXPECT_EQ(Validate(s), "") << name;
  }
  key->set(s, "openblas");
  ASSERT_TRUE(key->check(s).has_value());
  EXPECT_NE(key->check(s)->find("auto, packed, packed_avx2, packed_avx512 or reference"),
            std::string::npos);
  EXPECT_NE(Validate(s).find("gemm"), std::string::npos);
}

// A packed family is accepted where the CPU has it and refused, naming the CPU's
// features, where it does not (never a SIGILL at the first update).
TEST(LearnerKernelTest, GemmKeyRefusesAFamilyTheCpuLacks) {
  const config::Keys<LearnerSettings> keys = LearnerSettingsKeys();
  const config::Key<LearnerSettings>* key = keys.Find("gemm");
  ASSERT_NE(key, nullptr);
  const std::pair<const char*, nn::GemmKernel> families[] = {
      {"packed_avx2", nn::GemmKernel::kPackedAvx2},
      {"packed_avx512", nn::GemmKernel::kPackedAvx512}};
  for (const auto& [name, kernel] : families) {
    LearnerSettings s;
    key->set(s, name);
    if (nn::GemmKernelAvailable(kernel)) {
      EXPECT_FALSE(key->check(s).has_value()) << name;
      EXPECT_EQ(LearnerGemmKernel(s), kernel) << name;
    } else {
      ASSERT_TRUE(key->check(s).has_value()) << name;
      EXPECT_NE(key->check(s)->find("this CPU lacks"), std::string::npos) << *key->check(s);
    }
  }
}

}  // namespace
}  // namespace softarm::rl
