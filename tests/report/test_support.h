// Small settings for the studies' tests: a short suite and the exact IK baseline as the
// controller, so that every test runs in well under a second.
#ifndef SOFTARM_TESTS_REPORT_TEST_SUPPORT_H_
#define SOFTARM_TESTS_REPORT_TEST_SUPPORT_H_

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "libs/arm/pcc_model.h"
#include "libs/eval/evaluation.h"

namespace softarm::report {

inline eval::EvalSettings SmallSuite() {
  eval::EvalSettings es;
  es.heldout_count = 3;
  es.include_curves = false;
  return es;
}

inline eval::Controller Ik(const env::EnvSettings& env) {
  return eval::IkBaselineController(arm::PccModel(env.arm), env.max_increment_mm);
}

// The whole file as text ("" when it cannot be read).
inline std::string ReadAll(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A fresh folder per test, removed afterwards.
class TempDirTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = std::filesystem::temp_directory_path() /
           ("softarm_report_" + std::string(info->test_suite_name()) + "_" + info->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
};

}  // namespace softarm::report

#endif  // SOFTARM_TESTS_REPORT_TEST_SUPPORT_H_
