#include "libs/rl/checkpoint.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include "libs/rl/learner.h"
#include "libs/util/atomic_file.h"
#include "libs/util/frame.h"
#include "proto/checkpoint.pb.h"
#include "tests/rl/learner_test_util.h"
#include "tests/support/result_testing.h"

namespace softarm::rl {
namespace {

using testing::FillReplay;
using testing::SameLearnerWeights;
using testing::SmallSettings;
using testing_support::Keep;

class CheckpointTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("softarm_ckpt_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
    path_ = (dir_ / "learner.ckpt").string();
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  static LearnerSettings Settings() {
    LearnerSettings s = SmallSettings(21);
    s.replay.prioritized = true;  // the richest state
    return s;
  }

  // A learner with some history and a saved checkpoint of it.
  void SaveTrained(Learner* learner, OuNoise* noise) {
    FillReplay(learner, 700, 4);  // wraps the 512-slot ring
    Batch batch = learner->MakeBatch();
    for (int i = 0; i < 7; ++i) learner->Step(&batch);
    for (int i = 0; i < 3; ++i) noise->Sample();
    std::string error;
    const OuNoise* exploration[1] = {noise};
    ASSERT_TRUE(Keep(learner->SaveCheckpoint(path_, exploration), &error)) << error;
  }

  void ExpectRefusedAndUntouched(const std::string& fragment) {
    Learner fresh(Settings()), reference(Settings());
    OuNoise noise({}, 2, 6, 5);
    std::string error;
    OuNoise* exploration[1] = {&noise};
    EXPECT_FALSE(Keep(fresh.LoadCheckpoint(path_, exploration), &error));
    EXPECT_NE(error.find(fragment), std::string::npos) << error;
    EXPECT_TRUE(SameLearnerWeights(fresh, reference));
    EXPECT_EQ(fresh.replay().size(), 0);
    EXPECT_EQ(noise.samples(), 0);
  }

  std::string ReadAll() { return *util::ReadFile(path_); }
  void WriteAll(const std::string& contents) {
    const util::Status written = util::WriteFileAtomically(path_, contents);
    ASSERT_TRUE(written.ok()) << written.error().message();
  }

  std::filesystem::path dir_;
  std::string path_;
};

TEST_F(CheckpointTest, ResumeGivesBitIdenticalSubsequentUpdates) {
  Learner original(Settings());
  OuNoise noise({}, 2, 6, 5);
  SaveTrained(&original, &noise);

  Learner resumed(Settings());
  OuNoise resumed_noise({}, 2, 6, 999);
  std::string error;
  OuNoise* exploration[1] = {&resumed_noise};
  ASSERT_TRUE(Keep(resumed.LoadCheckpoint(path_, exploration), &error)) << error;
  EXPECT_TRUE(SameLearnerWeights(original, resumed));
  EXPECT_EQ(resumed.stats().updates, 7);
  EXPECT_EQ(resumed.replay().size(), 512);
  EXPECT_EQ(resumed.replay().total_added(), 700);

  Batch a = original.MakeBatch(), b = resumed.MakeBatch();
  for (int i = 0; i < 9; ++i) {
    original.Step(&a);
    resumed.Step(&b);
    ASSERT_EQ(a.index, b.index) << "update " << i;
  }
  EXPECT_TRUE(SameLearnerWeights(original, resumed));
  EXPECT_EQ(original.actor_optimizer().m(), resumed.actor_optimizer().m());
  EXPECT_EQ(original.critic_optimizer(1).v(), resumed.critic_optimizer(1).v());
  for (std::int64_t slot = 0; slot < 512; slot += 31) {
    EXPECT_EQ(original.replay().priority(slot), resumed.replay().priority(slot));
  }
  EXPECT_EQ(noise.Sample(), resumed_noise.Sample());
}

TEST_F(CheckpointTest, RefusesTruncatedCheckpoint) {
  Learner learner(Settings());
  OuNoise noise({}, 2, 6, 5);
  SaveTrained(&learner, &noise);
  const std::string full = ReadAll();
  WriteAll(full.substr(0, full.size() - 100));
  ExpectRefusedAndUntouched("CRC32");
  WriteAll(full.substr(0, 10));
  ExpectRefusedAndUntouched("truncated");
  WriteAll(full.substr(0, kCheckpointHeaderBytes + 5));
  ExpectRefusedAndUntouched("truncated");
}

TEST_F(CheckpointTest, RefusesFlippedByte) {
  Learner learner(Settings());
  OuNoise noise({}, 2, 6, 5);
  SaveTrained(&learner, &noise);
  const std::string full = ReadAll();
  for (std::size_t at : {std::size_t{20}, full.size() / 3, full.size() - 1}) {
    std::string damaged = full;
    damaged[at] = static_cast<char>(damaged[at] ^ 0x10);
    WriteAll(damaged);
    ExpectRefusedAndUntouched("CRC32");
  }
}

TEST_F(CheckpointTest, RefusesWrongVersion) {
  Learner learner(Settings());
  OuNoise noise({}, 2, 6, 5);
  SaveTrained(&learner, &noise);
  std::string full = ReadAll();
  const std::uint32_t version = wire::kCheckpointFormatVersion + 1;
  std::memcpy(full.data() + 8, &version, sizeof(version));
  WriteAll(full);
  ExpectRefusedAndUntouched("version");
  // A valid frame around a message of an unknown layout version is refused too.
  proto::Checkpoint future;
  future.set_format_version(wire::kCheckpointFormatVersion + 1);
  WriteAll(FrameCheckpoint(future.SerializeAsString(), 0, [](std::string*) {}));
  ExpectRefusedAndUntouched("format_version");
}

TEST_F(CheckpointTest, RefusesForeignMagic) {
  Learner learner(Settings());
  OuNoise noise({}, 2, 6, 5);
  SaveTrained(&learner, &noise);
  std::string full = ReadAll();
  std::memcpy(full.data(), "SAPOLI\r\n", 8);  // a policy file's magic
  WriteAll(full);
  ExpectRefusedAndUntouched("not a framed softarm checkpoint");
}

// The layout of checkpoint.h, written out field by field: what the writer writes, and
// what the reader reads (files from before the frame was shared with policy files).
TEST_F(CheckpointTest, AFileOfTheDocumentedLayoutLoadsAndIsWhatTheWriterWrites) {
  Learner learner(Settings());
  OuNoise noise({}, 2, 6, 5);
  SaveTrained(&learner, &noise);
  const std::string written = ReadAll();
  ASSERT_GT(written.size(), kCheckpointHeaderBytes);
  std::uint64_t length = 0;
  std::memcpy(&length, written.data() + 16, sizeof(length));
  ASSERT_LE(length, written.size() - 24);
  std::string rest(reinterpret_cast<const char*>(&length), sizeof(length));
  rest += written.substr(24, length);   // the message
  rest += written.substr(24 + length);  // the raw section
  const std::uint32_t version = 1, crc = util::Crc32(rest);
  std::string by_hand = "SACKPT\r\n";
  by_hand.append(reinterpret_cast<const char*>(&version), sizeof(version));
  by_hand.append(reinterpret_cast<const char*>(&crc), sizeof(crc));
  by_hand += rest;
  EXPECT_EQ(written, by_hand);

  WriteAll(by_hand);
  Learner resumed(Settings());
  OuNoise resumed_noise({}, 2, 6, 999);
  std::string error;
  OuNoise* exploration[1] = {&resumed_noise};
  ASSERT_TRUE(Keep(resumed.LoadCheckpoint(path_, exploration), &error)) << error;
  EXPECT_TRUE(SameLearnerWeights(learner, resumed));
  EXPECT_EQ(resumed.stats().updates, 7);
  EXPECT_EQ(resumed.replay().size(), 512);
}

TEST_F(CheckpointTest, RefusesIncompatibleLearner) {
  Learner learner(Settings());
  OuNoise noise({}, 2, 6, 5);
  SaveTrained(&learner, &noise);
  LearnerSettings other = Settings();
  other.critic_hidden = {16, 16};
  Learner different(other);
  std::string error;
  OuNoise* exploration[1] = {&noise};
  EXPECT_FALSE(Keep(different.LoadCheckpoint(path_, exploration), &error));
  EXPECT_NE(error.find("architecture"), std::string::npos) << error;
  EXPECT_FALSE(Keep(Learner(Settings()).LoadCheckpoint(path_), &error));  // exploration count
  EXPECT_NE(error.find("exploration"), std::string::npos) << error;
}

TEST_F(CheckpointTest, ReplayOfAnotherCapacityKeepsTheNewestTransitions) {
  Learner learner(Settings());  // 512 slots, 700 added: slots hold transitions 188..699
  OuNoise noise({}, 2, 6, 5);
  SaveTrained(&learner, &noise);
  OuNoise* exploration[1] = {&noise};
  // Transition i of FillReplay is terminal iff i % 7 == 0 and spans 1 + i % 3 steps, so
  // the (terminal, steps) sequence identifies where a run of transitions starts.
  auto pattern = [](int first, int count) {
    std::vector<std::pair<bool, int>> out;
    for (int i = first; i < first + count; ++i) out.emplace_back(i % 7 == 0, 1 + i % 3);
    return out;
  };
  for (std::int64_t capacity : {1024, 256}) {
    LearnerSettings s = Settings();
    s.replay.capacity = capacity;
    Learner other(s);
    std::string error;
    ASSERT_TRUE(Keep(other.LoadCheckpoint(path_, exploration), &error)) << error;
    const int kept = static_cast<int>(std::min<std::int64_t>(capacity, 512));
    ASSERT_EQ(other.replay().size(), kept);
    EXPECT_EQ(other.replay().total_added(), 700);
    EXPECT_TRUE(SameLearnerWeights(learner, other));
    Batch batch(1, s.obs_dim, s.action_dim);
    std::vector<std::pair<bool, int>> got;
    // Read the ring back in slot order through single-sample batches: slot j must hold
    // transition 700 - kept + j.
    std::set<std::int64_t> seen;
    std::map<std::int64_t, std::pair<bool, int>> by_slot;
    while (static_cast<int>(seen.size()) < kept) {
      ASSERT_TRUE(other.replay().Sample(1, &batch));
      seen.insert(batch.index[0]);
      by_slot[batch.index[0]] = {batch.terminal[0] > 0.5f, static_cast<int>(batch.steps[0])};
    }
    for (const auto& [slot, value] : by_slot) got.push_back(value);
    EXPECT_EQ(got, pattern(700 - kept, kept)) << "capacity " << capacity;
  }
}

TEST_F(CheckpointTest, RefusesMissingFile) {
  Learner learner(Settings());
  std::string error;
  EXPECT_FALSE(Keep(learner.LoadCheckpoint((dir_ / "absent").string()), &error));
  EXPECT_FALSE(error.empty());
}

}  // namespace
}  // namespace softarm::rl
