// <run>/gemm_plan.pb (libs/rl/gemm_plan_file.h): a plan saved on this CPU and build
// reads back whole; one from another CPU or build, a damaged or crafted file, or one
// naming a kernel that does not exist is refused with the reason.
#include "libs/rl/gemm_plan_file.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "libs/util/atomic_file.h"
#include "proto/gemm_plan.pb.h"
#include "tests/support/result_testing.h"

namespace softarm::rl {
namespace {

using testing_support::Keep;

class GemmPlanFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("softarm_gemm_plan_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
    path_ = (dir_ / "gemm_plan.pb").string();
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  static std::vector<nn::GemmPlanEntry> Plan() {
    nn::GemmPlanEntry a;
    a.shape = {nn::Trans::kNo, nn::Trans::kYes, 256, 256, 128, 256, 256, 256};
    a.choice = nn::GemmChoice::kReference;
    a.measured = true;
    a.seconds = {{nn::GemmChoice::kReference, 1.5e-4}, {nn::GemmChoice::kPackedGeneric, 9e-4}};
    nn::GemmPlanEntry b;
    b.shape = {nn::Trans::kYes, nn::Trans::kNo, 1, 128, 256, 1, 256, 1};
    b.choice = nn::GemmChoice::kOneRow;
    return {a, b};
  }

  // The saved file with one field changed.
  void Rewrite(const std::function<void(proto::GemmPlan*)>& change) {
    std::string error;
    ASSERT_TRUE(Keep(SaveGemmPlan(path_, Plan()), &error)) << error;
    proto::GemmPlan plan;
    ASSERT_TRUE(plan.ParseFromString(*util::ReadFile(path_)));
    change(&plan);
    const util::Status written = util::WriteFileAtomically(path_, plan.SerializeAsString());
    ASSERT_TRUE(written.ok()) << written.error().message();
  }

  std::filesystem::path dir_;
  std::string path_;
};

TEST_F(GemmPlanFileTest, SavedPlanReadsBackWhole) {
  std::string error;
  ASSERT_TRUE(Keep(SaveGemmPlan(path_, Plan()), &error)) << error;
  std::string why;
  const auto read = Keep(ReadGemmPlan(path_), &why);
  ASSERT_TRUE(read.ok()) << why;
  ASSERT_EQ(read->size(), 2u);
  const std::vector<nn::GemmPlanEntry> want = Plan();
  for (std::size_t i = 0; i < want.size(); ++i) {
    EXPECT_EQ((*read)[i].shape, want[i].shape);
    EXPECT_EQ((*read)[i].choice, want[i].choice);
    EXPECT_EQ((*read)[i].measured, want[i].measured);
    EXPECT_EQ((*read)[i].seconds, want[i].seconds);
  }
  EXPECT_EQ(DescribeGemmPlan(*read),
            "2 shapes: 1 one_row_avx2 1 reference (1 by the fixed rule, unmeasured)");
}

TEST_F(GemmPlanFileTest, PlanOfAnotherCpuOrBuildIsRefused) {
  Rewrite([](proto::GemmPlan* p) { p->set_cpu("Some Other CPU (family 6 model 85 stepping 7)"); });
  std::string why;
  EXPECT_FALSE(Keep(ReadGemmPlan(path_), &why).ok());
  EXPECT_NE(why.find("another CPU"), std::string::npos) << why;
  Rewrite([](proto::GemmPlan* p) { p->set_build("0.0.1 0123456789ab gcc 9"); });
  EXPECT_FALSE(Keep(ReadGemmPlan(path_), &why).ok());
  EXPECT_NE(why.find("another build"), std::string::npos) << why;
}

TEST_F(GemmPlanFileTest, CraftedEntriesAreRefused) {
  Rewrite([](proto::GemmPlan* p) { p->mutable_shapes(1)->set_kernel("packed_avx1024"); });
  std::string why;
  EXPECT_FALSE(Keep(ReadGemmPlan(path_), &why).ok());
  EXPECT_NE(why.find("unknown kernel 'packed_avx1024'"), std::string::npos) << why;
  Rewrite([](proto::GemmPlan* p) { p->mutable_shapes(0)->set_m(-4); });
  EXPECT_FALSE(Keep(ReadGemmPlan(path_), &why).ok());
  EXPECT_NE(why.find("not a valid product"), std::string::npos) << why;
  Rewrite([](proto::GemmPlan* p) { p->mutable_shapes(0)->set_ldc(3); });  // ldc < m
  EXPECT_FALSE(Keep(ReadGemmPlan(path_), &why).ok());
}

TEST_F(GemmPlanFileTest, DamagedMissingOrHugeFilesAreRefused) {
  std::string why;
  EXPECT_FALSE(Keep(ReadGemmPlan(path_), &why).ok());  // none yet
  EXPECT_FALSE(why.empty());
  {
    std::ofstream f(path_, std::ios::binary);
    f << "\xff\xff\xff garbage that is no protobuf";
  }
  EXPECT_FALSE(Keep(ReadGemmPlan(path_), &why).ok());
  EXPECT_NE(why.find("does not parse"), std::string::npos) << why;
  {
    std::ofstream f(path_, std::ios::binary);
    f << std::string(kMaxGemmPlanBytes + 1, '\0');
  }
  EXPECT_FALSE(Keep(ReadGemmPlan(path_), &why).ok());
  std::string error;
  EXPECT_FALSE(
      Keep(SaveGemmPlan((dir_ / "no_such_dir" / "gemm_plan.pb").string(), Plan()), &error));
  EXPECT_FALSE(error.empty());
}

}  // namespace
}  // namespace softarm::rl
