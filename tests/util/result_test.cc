#include "libs/util/result.h"

#include <gtest/gtest.h>

#include <memory>
#include <string>

namespace softarm::util {
namespace {

Result<int> ParsePositive(int v) {
  if (v <= 0) return BadInput("value " + std::to_string(v) + " must be > 0");
  return v;
}

Result<int> Doubled(int v) {
  SOFTARM_ASSIGN_OR_RETURN(int parsed, ParsePositive(v));
  return 2 * parsed;
}

Status CheckBoth(int a, int b) {
  SOFTARM_RETURN_IF_ERROR(ParsePositive(a));
  SOFTARM_RETURN_IF_ERROR(ParsePositive(b));
  return OkStatus();
}

TEST(ResultTest, HoldsTheValueOrTheError) {
  Result<int> good = ParsePositive(3);
  ASSERT_TRUE(good.ok());
  EXPECT_EQ(*good, 3);
  Result<int> bad = ParsePositive(-1);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().code(), ErrorCode::kBadInput);
  EXPECT_EQ(bad.error().message(), "value -1 must be > 0");
  EXPECT_EQ(bad.value_or(7), 7);
}

TEST(ResultTest, MacrosPassTheFirstErrorUp) {
  EXPECT_EQ(*Doubled(4), 8);
  EXPECT_EQ(Doubled(0).error().message(), "value 0 must be > 0");
  EXPECT_TRUE(CheckBoth(1, 2).ok());
  Status s = CheckBoth(1, -2);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().message(), "value -2 must be > 0");
}

TEST(ResultTest, MoveOnlyValuesAndContext) {
  Result<std::unique_ptr<int>> r = std::make_unique<int>(5);
  std::unique_ptr<int> p = std::move(r).value();
  EXPECT_EQ(*p, 5);
  Error e = IoError("disk full").WithContext("run/config.txt");
  EXPECT_EQ(e.message(), "run/config.txt: disk full");
  EXPECT_EQ(e.code(), ErrorCode::kIo);
}

TEST(ResultTest, ExitCodesFollowTheConvention) {
  EXPECT_EQ(BadInput("x").exit_code(), 2);
  EXPECT_EQ(NotFound("x").exit_code(), 2);
  EXPECT_EQ(Busy("x").exit_code(), 3);
  EXPECT_EQ(IoError("x").exit_code(), 1);
  EXPECT_EQ(Unavailable("x").exit_code(), 1);
  EXPECT_EQ(Internal("x").exit_code(), 1);
  EXPECT_EQ(ErrorCodeName(ErrorCode::kBusy), "busy");
}

}  // namespace
}  // namespace softarm::util
