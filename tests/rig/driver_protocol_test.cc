// The driver protocol's lines: what the rig writes reads back exactly, and every line
// that is not the protocol is refused naming what is wrong.
#include "libs/rig/driver_protocol.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace softarm::rig {
namespace {

TEST(DriverProtocolTest, CommandLineHasSeqAndSixValuesThatReadBackExactly) {
  const Commands c = {160.0, 120.5, 199.999999, 0.1, 1e-7, 160.0 / 3.0};
  const std::string line = FormatCommand(42, c);
  ASSERT_EQ(line.back(), '\n');
  EXPECT_TRUE(line.starts_with("cmd,42,160,120.5,"));
  std::size_t pos = line.find(',', 4) + 1;
  for (int k = 0; k < kChambers; ++k) {
    const std::size_t end = line.find_first_of(",\n", pos);
    EXPECT_EQ(std::stod(line.substr(pos, end - pos)), c[k]) << k;
    pos = end + 1;
  }
}

TEST(DriverProtocolTest, MeasurementWithAndWithoutLengthsParses) {
  auto r = ParseDriverLine("meas,7,1.5,-2,300.25");
  ASSERT_TRUE(r.ok()) << r.error().message();
  const auto& m = std::get<Measurement>(*r);
  EXPECT_EQ(m.seq, 7u);
  EXPECT_EQ(m.tip_mm[0], 1.5);
  EXPECT_EQ(m.tip_mm[1], -2.0);
  EXPECT_EQ(m.tip_mm[2], 300.25);
  EXPECT_FALSE(m.lengths_mm);

  auto l = ParseDriverLine("meas,8,1,2,3,160,161,162,163,164,165\r");
  ASSERT_TRUE(l.ok()) << l.error().message();
  const auto& ml = std::get<Measurement>(*l);
  ASSERT_TRUE(ml.lengths_mm);
  EXPECT_EQ((*ml.lengths_mm)[5], 165.0);
}

TEST(DriverProtocolTest, FormattedMeasurementAndFaultReadBack) {
  Measurement m{3, {1.25, -7.5, 301.0}, Commands{160, 161, 162, 163, 164, 165}};
  std::string line = FormatMeasurement(m);
  line.pop_back();
  auto r = ParseDriverLine(line);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(std::get<Measurement>(*r).tip_mm, m.tip_mm);
  EXPECT_EQ(*std::get<Measurement>(*r).lengths_mm, *m.lengths_mm);

  std::string f = FormatFault({9, "valve 3 stuck, pressure low"});
  f.pop_back();
  auto fr = ParseDriverLine(f);
  ASSERT_TRUE(fr.ok());
  EXPECT_EQ(std::get<DriverFault>(*fr).seq, 9u);
  EXPECT_EQ(std::get<DriverFault>(*fr).text, "valve 3 stuck, pressure low") << "commas kept";
}

TEST(DriverProtocolTest, GarbageIsRefusedNamingTheProblem) {
  const char* bad[] = {
      "",                            // empty
      "hello",                       // unknown verb
      "MEAS,1,1,2,3",                // verbs are lower case
      "meas,1,1,2",                  // two values
      "meas,1,1,2,3,4",              // four
      "meas,1,1,2,3,1,2,3,4,5",      // eight
      "meas,1,1,2,3,1,2,3,4,5,6,7",  // ten
      "meas,-1,1,2,3",               // negative SEQ
      "meas,x,1,2,3",                // SEQ not a number
      "meas,1,1,2,three",            // value not a number
      "meas,1,1,2, 3",               // a space
      "meas,1,1,2,3e",               // trailing junk
      "meas,1,1,,3",                 // empty field
      "meas,1,nan,2,3",              // NaN
      "meas,1,1,inf,3",              // inf
      "meas,1,1,2,-infinity",        // -inf
      "meas,1,1,2,1e400",            // overflow
      "meas,1,1,2,1e5",              // beyond the frame
      "fault,1",                     // fault without text
      "fault,1,",                    // empty text
      "fault,x,text",                // fault SEQ not a number
      "meas,1,1,2,3\x01",            // control byte
  };
  for (const char* line : bad) {
    auto r = ParseDriverLine(line);
    EXPECT_FALSE(r.ok()) << "accepted '" << line << "'";
    if (!r.ok()) {
      EXPECT_EQ(r.error().code(), util::ErrorCode::kBadInput);
      EXPECT_FALSE(r.error().message().empty());
    }
  }
}

TEST(DriverProtocolTest, OverLongLineIsRefusedBeforeParsing) {
  std::string line = "meas,1,1,2,3";
  line += std::string(kMaxDriverLineBytes, '0');
  auto r = ParseDriverLine(line);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message().find("bytes"), std::string::npos) << r.error().message();
}

TEST(DriverProtocolTest, SeqFromTheFutureIsAnErrorAndAnEarlierOneIsLate) {
  auto r = ParseDriverLine("meas,5,1,2,3");
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(CheckSeq(*r, 5).ok());
  EXPECT_TRUE(CheckSeq(*r, 6).ok())
      << "a late answer to 5 while 6 is in flight: the caller drops it";
  EXPECT_FALSE(CheckSeq(*r, 4).ok()) << "an answer to a command not yet sent";
}

}  // namespace
}  // namespace softarm::rig
