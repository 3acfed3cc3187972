#include "libs/rl/checkpoint_rotation.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>

namespace softarm::rl {
namespace {

namespace fs = std::filesystem;

class CheckpointRotationTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // Built piecewise: GCC 12 warns (-Wrestrict, falsely) on "..." + std::to_string(...).
    std::string name = "softarm_rotation_";
    name += std::to_string(::getpid());
    name += '_';
    name += ::testing::UnitTest::GetInstance()->current_test_info()->name();
    dir_ = fs::temp_directory_path() / name;
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  void Touch(const std::string& name) { std::ofstream(dir_ / name) << "x"; }
  fs::path dir_;
};

TEST_F(CheckpointRotationTest, NamesSortNumericallyNewestFirst) {
  EXPECT_EQ(CheckpointRotation::FileName(12345), "learner-000000012345.ckpt");
  CheckpointRotation rotation(dir_, 2);
  for (std::int64_t u : {900, 10000, 5}) Touch(CheckpointRotation::FileName(u));
  Touch("notes.txt");
  Touch("learner-x.tmp");
  const auto files = rotation.NewestFirst();
  ASSERT_EQ(files.size(), 3u);
  EXPECT_EQ(files[0], rotation.PathFor(10000));
  EXPECT_EQ(files[1], rotation.PathFor(900));
  EXPECT_EQ(files[2], rotation.PathFor(5));
}

TEST_F(CheckpointRotationTest, PruneKeepsTheNewestAndTouchesNothingElse) {
  CheckpointRotation rotation(dir_, 2);
  for (std::int64_t u : {1, 2, 3, 4}) Touch(CheckpointRotation::FileName(u));
  Touch("notes.txt");
  EXPECT_EQ(rotation.Prune(), 2);
  const auto files = rotation.NewestFirst();
  ASSERT_EQ(files.size(), 2u);
  EXPECT_EQ(files[0], rotation.PathFor(4));
  EXPECT_EQ(files[1], rotation.PathFor(3));
  EXPECT_TRUE(fs::exists(dir_ / "notes.txt"));
  EXPECT_EQ(rotation.Prune(), 0);
}

TEST_F(CheckpointRotationTest, MissingFolderListsNothing) {
  CheckpointRotation rotation(dir_ / "absent", 1);
  EXPECT_TRUE(rotation.NewestFirst().empty());
  EXPECT_EQ(rotation.Prune(), 0);
}

}  // namespace
}  // namespace softarm::rl
