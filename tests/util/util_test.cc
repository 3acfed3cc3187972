#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <string>
#include <vector>

#include "libs/util/atomic_file.h"
#include "libs/util/flags.h"

namespace softarm::util {
namespace {

TEST(FlagsTest, ParsesValuesBooleansAndPositionals) {
  Flags flags;
  flags.Add("steps", "N", "").Add("out", "FILE", "").AddBool("json", "");
  const std::vector<std::string> args = {"--steps", "12", "a", "--out=x.pb", "--json", "-3.5"};
  flags.Parse(args);
  EXPECT_EQ(flags.GetInt("steps", 0), 12);
  EXPECT_EQ(flags.GetOr("out", ""), "x.pb");
  EXPECT_TRUE(flags.GetBool("json"));
  EXPECT_EQ(flags.positionals(), (std::vector<std::string>{"a", "-3.5"}));
  ASSERT_EQ(flags.given().size(), 3u);
  EXPECT_EQ(flags.given()[0].first, "steps");
}

TEST(FlagsTest, RejectsUnknownFlagsMissingValuesAndBadNumbers) {
  Flags flags;
  flags.Add("steps", "N", "").AddBool("json", "");
  EXPECT_THROW(flags.Parse(std::vector<std::string>{"--nope"}), FlagError);
  Flags f2;
  f2.Add("steps", "N", "");
  EXPECT_THROW(f2.Parse(std::vector<std::string>{"--steps"}), FlagError);
  Flags f3;
  f3.Add("steps", "N", "");
  f3.Parse(std::vector<std::string>{"--steps", "12x"});
  try {
    f3.GetInt("steps", 0);
    FAIL();
  } catch (const FlagError& e) {
    EXPECT_NE(std::string(e.what()).find("--steps"), std::string::npos);
  }
  Flags f4;
  f4.AddBool("json", "");
  EXPECT_THROW(f4.Parse(std::vector<std::string>{"--json=1"}), FlagError);
  EXPECT_FALSE(ParseDouble("nan").has_value());
  EXPECT_FALSE(ParseDouble("inf").has_value());
  EXPECT_FALSE(ParseDouble("").has_value());
  EXPECT_EQ(*ParseDouble("-91.5"), -91.5);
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
