// The algorithm seam: the registry, the settings that pick an algorithm, and the
// checkpoint's record of it.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "libs/rl/algorithm_registry.h"
#include "libs/rl/checkpoint.h"
#include "libs/rl/learner.h"
#include "libs/util/atomic_file.h"
#include "proto/checkpoint.pb.h"
#include "tests/rl/learner_test_util.h"
#include "tests/support/result_testing.h"

namespace softarm::rl {
namespace {

using testing::FillReplay;
using testing::SameLearnerWeights;
using testing::SameParams;
using testing::SmallSettings;
using testing_support::Keep;

LearnerSettings DdpgSettings(std::uint64_t seed = 1) {
  LearnerSettings s = SmallSettings(seed);
  s.algorithm = "ddpg";
  s.twin_critics = false;
  s.target_noise_std = 0.0f;
  s.actor_delay = 1;
  return s;
}

TEST(AlgorithmRegistryTest, ListsDdpgAndTd3) {
  EXPECT_EQ(AlgorithmNames(), (std::vector<std::string>{"ddpg", "td3"}));
  EXPECT_EQ(AlgorithmNameList(), "ddpg, td3");
  ASSERT_EQ(Algorithms().size(), 2u);
  for (const AlgorithmRegistration* a : Algorithms()) {
    EXPECT_EQ(FindAlgorithm(a->name), a);
    EXPECT_FALSE(a->summary.empty());
  }
  EXPECT_EQ(FindAlgorithm("sac"), nullptr);
  EXPECT_EQ(Preset("paper")->algorithm, "ddpg");
  EXPECT_EQ(Preset("default")->algorithm, "td3");
  EXPECT_EQ(LearnerSettings{}.algorithm, "ddpg");
  EXPECT_TRUE(Validate(*Preset("paper")).empty());
}

TEST(AlgorithmRegistryTest, UnknownAlgorithmIsAClearError) {
  LearnerSettings s = SmallSettings();
  s.algorithm = "sac";
  const std::string error = Validate(s);
  EXPECT_NE(error.find("unknown algorithm 'sac'"), std::string::npos) << error;
  EXPECT_NE(error.find("ddpg, td3"), std::string::npos) << error;
  try {
    Learner learner(s);
    FAIL() << "an unknown algorithm was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("unknown algorithm 'sac'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(MakeAlgorithm(s), std::invalid_argument);
}

TEST(AlgorithmRegistryTest, DdpgRefusesTd3Settings) {
  EXPECT_TRUE(Validate(DdpgSettings()).empty());
  LearnerSettings s = DdpgSettings();
  s.twin_critics = true;
  EXPECT_NE(Validate(s).find("td3"), std::string::npos);
  s = DdpgSettings();
  s.target_noise_std = 0.2f;
  EXPECT_NE(Validate(s).find("td3"), std::string::npos);
  s = DdpgSettings();
  s.actor_delay = 2;
  EXPECT_NE(Validate(s).find("td3"), std::string::npos);
  EXPECT_THROW(Learner{s}, std::invalid_argument);
}

TEST(AlgorithmTest, BothAlgorithmsUpdateDeterministically) {
  for (const std::string& name : AlgorithmNames()) {
    const LearnerSettings s = name == "ddpg" ? DdpgSettings(5) : SmallSettings(5);
    ASSERT_EQ(s.algorithm, name);
    Learner a(s), b(s);
    EXPECT_EQ(a.algorithm().name(), name);
    FillReplay(&a, 300, 9);
    FillReplay(&b, 300, 9);
    Batch ba = a.MakeBatch(), bb = b.MakeBatch();
    for (int i = 0; i < 20; ++i) {
      ASSERT_TRUE(a.Step(&ba));
      ASSERT_TRUE(b.Step(&bb));
    }
    EXPECT_TRUE(SameLearnerWeights(a, b)) << name;
    EXPECT_EQ(a.stats().updates, 20) << name;
    EXPECT_EQ(a.stats().skipped_updates, 0) << name;
    EXPECT_EQ(a.num_critics(), name == "td3" ? 2 : 1);
    EXPECT_EQ(a.stats().actor_updates, name == "td3" ? 10 : 20);
    EXPECT_FALSE(SameParams(a.actor(), a.target_actor())) << name;
  }
}

// TD3 with its three fixes off is DDPG, bit for bit: one implementation serves both.
TEST(AlgorithmTest, Td3WithoutItsFixesUpdatesExactlyAsDdpg) {
  LearnerSettings td3 = DdpgSettings(3);
  td3.algorithm = "td3";
  Learner a(DdpgSettings(3)), b(td3);
  FillReplay(&a, 300, 2);
  FillReplay(&b, 300, 2);
  Batch ba = a.MakeBatch(), bb = b.MakeBatch();
  for (int i = 0; i < 10; ++i) {
    a.Step(&ba);
    b.Step(&bb);
  }
  EXPECT_TRUE(SameLearnerWeights(a, b));
}

TEST(ImpliedAlgorithmTest, ReadsTheFixesFromSettingsText) {
  LearnerSettings s = DdpgSettings();
  EXPECT_EQ(ImpliedAlgorithm(ToText(s)), "ddpg");
  EXPECT_EQ(ImpliedAlgorithm(ToText(*Preset("default"))), "td3");
  s.actor_delay = 3;
  EXPECT_EQ(ImpliedAlgorithm(ToText(s)), "td3");
  s = DdpgSettings();
  s.target_noise_std = 0.1f;
  EXPECT_EQ(ImpliedAlgorithm(ToText(s)), "td3");
  EXPECT_EQ(ImpliedAlgorithm(""), "");
  EXPECT_EQ(ImpliedAlgorithm("obs_dim=9\n"), "");
}

class AlgorithmCheckpointTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("softarm_algo_ckpt_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
    path_ = (dir_ / "learner.ckpt").string();
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  void SaveTrained(Learner* learner) {
    FillReplay(learner, 200, 4);
    Batch batch = learner->MakeBatch();
    for (int i = 0; i < 5; ++i) learner->Step(&batch);
    std::string error;
    ASSERT_TRUE(Keep(learner->SaveCheckpoint(path_), &error)) << error;
  }

  proto::Checkpoint ReadMessage() {
    const std::string contents = *util::ReadFile(path_);
    const util::Result<util::Unframed> unframed = UnframeCheckpoint(contents);
    EXPECT_TRUE(unframed.ok()) << unframed.error().message();
    if (!unframed.ok()) return {};
    const std::string_view message = unframed->message;
    proto::Checkpoint checkpoint;
    EXPECT_TRUE(checkpoint.ParseFromArray(message.data(), static_cast<int>(message.size())));
    return checkpoint;
  }

  // Rewrites the file as a checkpoint from before the algorithm was recorded.
  void DropRecordedAlgorithm() {
    const std::string contents = *util::ReadFile(path_);
    const util::Result<util::Unframed> unframed = UnframeCheckpoint(contents);
    ASSERT_TRUE(unframed.ok()) << unframed.error().message();
    const std::string_view message = unframed->message, raw = unframed->trailer;
    proto::Checkpoint checkpoint;
    ASSERT_TRUE(checkpoint.ParseFromArray(message.data(), static_cast<int>(message.size())));
    checkpoint.mutable_learner()->clear_algorithm();
    const std::string old = FrameCheckpoint(checkpoint.SerializeAsString(), raw.size(),
                                            [raw](std::string* out) { out->append(raw); });
    const util::Status written = util::WriteFileAtomically(path_, old);
    ASSERT_TRUE(written.ok()) << written.error().message();
  }

  std::filesystem::path dir_;
  std::string path_;
};

TEST_F(AlgorithmCheckpointTest, RecordsTheAlgorithmAndRefusesAnother) {
  Learner td3(SmallSettings(2));
  SaveTrained(&td3);
  EXPECT_EQ(ReadMessage().learner().algorithm(), "td3");

  Learner ddpg(DdpgSettings(2)), reference(DdpgSettings(2));
  std::string error;
  EXPECT_FALSE(Keep(ddpg.LoadCheckpoint(path_), &error));
  EXPECT_NE(error.find("written by algorithm td3"), std::string::npos) << error;
  EXPECT_NE(error.find("runs ddpg"), std::string::npos) << error;
  EXPECT_TRUE(SameLearnerWeights(ddpg, reference));
  EXPECT_EQ(ddpg.replay().size(), 0);

  // Even where the shapes agree (TD3 without its fixes has DDPG's one critic), the
  // recorded algorithm decides.
  LearnerSettings td3_like_ddpg = DdpgSettings(2);
  td3_like_ddpg.algorithm = "td3";
  Learner writer(DdpgSettings(2));
  SaveTrained(&writer);
  EXPECT_EQ(ReadMessage().learner().algorithm(), "ddpg");
  Learner other(td3_like_ddpg);
  EXPECT_FALSE(Keep(other.LoadCheckpoint(path_), &error));
  EXPECT_NE(error.find("written by algorithm ddpg"), std::string::npos) << error;

  Learner same(DdpgSettings(2));
  ASSERT_TRUE(Keep(same.LoadCheckpoint(path_), &error)) << error;
  EXPECT_TRUE(SameLearnerWeights(same, writer));
}

TEST_F(AlgorithmCheckpointTest, CheckpointWithoutAlgorithmLoadsAsItsSettingsImply) {
  for (const bool td3 : {true, false}) {
    const LearnerSettings s = td3 ? SmallSettings(8) : DdpgSettings(8);
    Learner writer(s);
    SaveTrained(&writer);
    DropRecordedAlgorithm();
    ASSERT_TRUE(ReadMessage().learner().algorithm().empty());

    Learner resumed(s);
    std::string error;
    ASSERT_TRUE(Keep(resumed.LoadCheckpoint(path_), &error)) << error;
    EXPECT_TRUE(SameLearnerWeights(resumed, writer));
    EXPECT_EQ(resumed.stats().updates, 5);
    Batch a = writer.MakeBatch(), b = resumed.MakeBatch();
    for (int i = 0; i < 3; ++i) {
      writer.Step(&a);
      resumed.Step(&b);
    }
    EXPECT_TRUE(SameLearnerWeights(resumed, writer));

    LearnerSettings wrong = td3 ? DdpgSettings(8) : SmallSettings(8);
    if (!td3) {  // a TD3 learner with DDPG's shapes, so only the algorithm differs
      wrong.twin_critics = false;
      wrong.target_noise_std = 0.0f;
      wrong.actor_delay = 1;
    }
    Learner other(wrong);
    EXPECT_FALSE(Keep(other.LoadCheckpoint(path_), &error));
    EXPECT_NE(error.find("implied by its settings"), std::string::npos) << error;
  }
}

}  // namespace
}  // namespace softarm::rl
