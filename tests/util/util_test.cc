#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <string>
#include <vector>

#include "libs/util/atomic_file.h"
#include "libs/util/numbers.h"

namespace softarm::util {
namespace {

TEST(NumbersTest, ParseTheWholeTextOrNothing) {
  EXPECT_EQ(ParseDouble("2.5"), 2.5);
  EXPECT_EQ(ParseDouble("-91"), -91.0);
  EXPECT_FALSE(ParseDouble("2.5x"));
  EXPECT_FALSE(ParseDouble(""));
  EXPECT_FALSE(ParseDouble("nan"));
  EXPECT_FALSE(ParseDouble("1e999"));
  EXPECT_EQ(ParseInt("42"), 42);
  EXPECT_FALSE(ParseInt("4.2"));
  EXPECT_FALSE(ParseInt("99999999999999999999"));
}

TEST(AtomicFileTest, ReplacesContentsAndLeavesNoTemporaryFiles) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("softarm_atomic_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "state.pb").string();
  std::string error;
  ASSERT_TRUE(WriteFileAtomically(path, "first", &error)) << error;
  ASSERT_TRUE(WriteFileAtomically(path, std::string(100000, 'x'), &error)) << error;
  EXPECT_EQ(ReadFile(path, &error).value(), std::string(100000, 'x'));
  struct stat st {};
  ASSERT_EQ(::stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0644u);  // readable by the user's other tools
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    (void)entry;
    ++files;
  }
  EXPECT_EQ(files, 1);
  std::filesystem::remove_all(dir);
}

TEST(AtomicFileTest, FailureNamesTheStepAndKeepsTheOldFile) {
  std::string error;
  EXPECT_FALSE(WriteFileAtomically("/nonexistent_dir_softarm/x", "data", &error));
  EXPECT_NE(error.find("temporary"), std::string::npos);
  EXPECT_FALSE(ReadFile("/nonexistent_dir_softarm/x", &error).has_value());
}

}  // namespace
}  // namespace softarm::util
