// libs/config: strict value parsing, keys mounted under prefixes, layered loading with
// errors that name the key and where it came from.
#include "libs/config/keys.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "libs/config/loader.h"

namespace softarm::config {
namespace {

struct Inner {
  double rate = 0.5;
  float gain = 1.0f;
  std::vector<int> widths = {4, 4};
};

struct Outer {
  int count = 3;
  std::uint64_t seed = 7;
  bool enabled = false;
  std::string name = "x";
  Inner inner;
};

Keys<Inner> InnerKeys() {
  Keys<Inner> keys;
  keys.Add("rate", &Inner::rate, "a rate", InRange(0.0, 1.0))
      .Add("gain", &Inner::gain, "a gain")
      .Add("widths", &Inner::widths, "widths", Widths(1, 16));
  return keys;
}

Keys<Outer> OuterKeys() {
  Keys<Outer> keys;
  keys.Add("count", &Outer::count, "a count", AtLeast(1))
      .Add("seed", &Outer::seed, "a seed")
      .Add("enabled", &Outer::enabled, "a switch")
      .Add("name", &Outer::name, "a name", Identifier(8))
      .Include("inner.", &Outer::inner, InnerKeys())
      .AddCheck([](const Outer& o) -> std::optional<std::string> {
        if (o.enabled && o.count < 2) return "enabled needs count >= 2";
        return std::nullopt;
      });
  return keys;
}

std::string ErrorOf(const std::vector<Assignment>& values) {
  Outer o;
  try {
    Apply(OuterKeys(), values, o);
    Validate(OuterKeys(), o);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(ValueParsingTest, IntegersParseWholeTextWithinTheFieldsType) {
  EXPECT_EQ(ValueCodec<int>::Parse("42"), 42);
  EXPECT_EQ(ValueCodec<int>::Parse(" -5 "), -5);
  EXPECT_THROW(ValueCodec<int>::Parse("12abc"), std::invalid_argument);
  EXPECT_THROW(ValueCodec<int>::Parse(""), std::invalid_argument);
  EXPECT_THROW(ValueCodec<int>::Parse("1.5"), std::invalid_argument);
  // 2^32 + 256 would wrap to 256 in an int: refused instead.
  EXPECT_THROW(ValueCodec<int>::Parse("4294967552"), std::invalid_argument);
  EXPECT_THROW(ValueCodec<std::uint32_t>::Parse("-1"), std::invalid_argument);
  EXPECT_EQ(ValueCodec<std::uint64_t>::Parse("18446744073709551615"), 18446744073709551615ull);
}

TEST(ValueParsingTest, NumbersMustBeFiniteAndFitTheirType) {
  EXPECT_DOUBLE_EQ(ValueCodec<double>::Parse("1e-3"), 1e-3);
  EXPECT_THROW(ValueCodec<double>::Parse("nan"), std::invalid_argument);
  EXPECT_THROW(ValueCodec<double>::Parse("inf"), std::invalid_argument);
  EXPECT_THROW(ValueCodec<double>::Parse("1e999"), std::invalid_argument);
  // Fits a double but would become inf as a float.
  EXPECT_THROW(ValueCodec<float>::Parse("1e300"), std::invalid_argument);
  EXPECT_FLOAT_EQ(ValueCodec<float>::Parse("5e-5"), 5e-5f);
}

TEST(ValueParsingTest, FormatIsShortestTextThatReadsBack) {
  EXPECT_EQ(ValueCodec<double>::Format(0.1), "0.1");
  EXPECT_EQ(ValueCodec<float>::Format(5e-5f), "5e-05");
  EXPECT_EQ(ValueCodec<double>::Format(20.0), "20");
  const double third = 1.0 / 3.0;
  EXPECT_EQ(ValueCodec<double>::Parse(ValueCodec<double>::Format(third)), third);
  EXPECT_EQ(ValueCodec<std::vector<int>>::Format({400, 400}), "400,400");
  EXPECT_EQ(ValueCodec<bool>::Parse("on"), true);
  EXPECT_THROW(ValueCodec<bool>::Parse("maybe"), std::invalid_argument);
}

TEST(KeysTest, IncludeMountsTheChildsKeysUnderThePrefix) {
  const Keys<Outer> keys = OuterKeys();
  ASSERT_NE(keys.Find("inner.rate"), nullptr);
  EXPECT_EQ(keys.Find("rate"), nullptr);
  Outer o;
  keys.Find("inner.rate")->set(o, "0.25");
  EXPECT_DOUBLE_EQ(o.inner.rate, 0.25);
  EXPECT_EQ(keys.Find("inner.widths")->get(o), "4,4");
}

TEST(LoaderTest, ErrorsNameTheKeyAndTheFileLine) {
  const std::string bad = ErrorOf({{"count", "x", "run.conf:3"}});
  EXPECT_EQ(bad, "run.conf:3: count: not an integer: 'x'");
  EXPECT_EQ(ErrorOf({{"count", "0", "--count"}}), "count: must be >= 1, got 0");
  EXPECT_EQ(ErrorOf({{"inner.rate", "2", "--inner.rate"}}), "inner.rate: must be in [0, 1], got 2");
  EXPECT_EQ(ErrorOf({{"name", "../x", "--name"}}),
            "name: only letters, digits and '_' are allowed, got '../x'");
  EXPECT_EQ(ErrorOf({{"inner.widths", "", "--inner.widths"}}),
            "inner.widths: needs at least one width");
}

TEST(LoaderTest, UnknownKeyIsNamedWithTheNearestKeyThatExists) {
  const std::string e = ErrorOf({{"inner.rat", "1", "--inner.rat"}});
  EXPECT_NE(e.find("unknown config key 'inner.rat'"), std::string::npos) << e;
  EXPECT_NE(e.find("did you mean 'inner.rate'"), std::string::npos) << e;
  // A key without its prefix still finds it.
  EXPECT_NE(ErrorOf({{"gain", "1", "--gain"}}).find("'inner.gain'"), std::string::npos);
}

TEST(LoaderTest, CrossChecksRunAfterEveryValueIsApplied) {
  // enabled=true alone violates the cross check; with count=2 after it, it does not.
  EXPECT_EQ(ErrorOf({{"enabled", "true", "--enabled"}, {"count", "1", "--count"}}),
            "enabled needs count >= 2");
  EXPECT_EQ(ErrorOf({{"enabled", "true", "--enabled"}, {"count", "2", "--count"}}), "");
}

TEST(LoaderTest, DumpLoadsBackToTheSameValues) {
  Outer o;
  Apply(OuterKeys(), {{"inner.rate", "0.125", "-"}, {"seed", "99", "-"}, {"name", "abc", "-"}}, o);
  const std::string dump = Dump(OuterKeys(), o);
  const std::string path = testing::TempDir() + "/dump_" + std::to_string(::getpid()) + ".conf";
  std::ofstream(path) << dump;
  Outer again;
  Apply(OuterKeys(), ReadConfigFile(path), again);
  EXPECT_EQ(Dump(OuterKeys(), again), dump);
  EXPECT_DOUBLE_EQ(again.inner.rate, 0.125);
  std::remove(path.c_str());
}

class ConfigFileTest : public testing::Test {
 protected:
  std::string Write(const std::string& text) {
    std::ofstream(path_) << text;
    return path_;
  }
  void TearDown() override { std::remove(path_.c_str()); }
  std::string path_ = testing::TempDir() + "/cfg_" + std::to_string(::getpid()) + ".conf";
};

TEST_F(ConfigFileTest, ReadsKeyValueLinesWithComments) {
  const auto values = ReadConfigFile(Write("# header\ncount = 4  # trailing\n\nname=y\n"));
  ASSERT_EQ(values.size(), 2u);
  EXPECT_EQ(values[0].key, "count");
  EXPECT_EQ(values[0].value, "4");
  EXPECT_EQ(values[0].origin, path_ + ":2");
  EXPECT_EQ(values[1].value, "y");
}

TEST_F(ConfigFileTest, RefusesMalformedLinesAndRepeatedKeys) {
  EXPECT_THROW(ReadConfigFile(Write("count 4\n")), ConfigError);
  EXPECT_THROW(ReadConfigFile(Write("= 4\n")), ConfigError);
  try {
    ReadConfigFile(Write("count = 1\ncount = 2\n"));
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(":2: count: given twice"), std::string::npos);
  }
}

TEST(ConfigFileErrorsTest, ADirectoryOrAMissingFileIsAnErrorNotAnEmptyConfig) {
  EXPECT_THROW(ReadConfigFile(testing::TempDir()), ConfigError);
  EXPECT_THROW(ReadConfigFile("/nonexistent/softarm.conf"), ConfigError);
}

}  // namespace
}  // namespace softarm::config
