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
  const Status first = WriteFileAtomically(path, "first");
  ASSERT_TRUE(first.ok()) << first.error().message();
  const Status second = WriteFileAtomically(path, std::string(100000, 'x'));
  ASSERT_TRUE(second.ok()) << second.error().message();
  EXPECT_EQ(ReadFile(path).value(), std::string(100000, 'x'));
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
  const Status written = WriteFileAtomically("/nonexistent_dir_softarm/x", "data");
  ASSERT_FALSE(written.ok());
  EXPECT_EQ(written.error().code(), ErrorCode::kIo);
  EXPECT_NE(written.error().message().find("temporary"), std::string::npos);
  const Result<std::string> read = ReadFile("/nonexistent_dir_softarm/x");
  ASSERT_FALSE(read.ok());
  EXPECT_EQ(read.error().code(), ErrorCode::kNotFound);
  EXPECT_NE(read.error().message().find("/nonexistent_dir_softarm/x"), std::string::npos);
}

TEST(AtomicFileTest, ReadFileRefusesAFolderAsBadInput) {
  const Result<std::string> read = ReadFile("/tmp");
  ASSERT_FALSE(read.ok());
  EXPECT_EQ(read.error().code(), ErrorCode::kBadInput);
  EXPECT_EQ(read.error().message(), "/tmp is not a regular file");
}

}  // namespace
}  // namespace softarm::util
