// The one file frame (libs/util/frame.h): its bytes, and the order and wording of every
// refusal.
#include "libs/util/frame.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <string>

namespace softarm::util {
namespace {

constexpr FrameFormat kPlain{.magic = std::string_view("SATEST\r\n", 8),
                             .version = 3,
                             .name = "test file",
                             .foreign_hint = "older files: write them again"};
constexpr FrameFormat kWithTrailer{.magic = std::string_view("SATRLR\r\n", 8),
                                   .version = 1,
                                   .name = "trailer file",
                                   .has_trailer = true};

template <typename T>
void Put(std::string* out, T value) {
  out->append(reinterpret_cast<const char*>(&value), sizeof(T));
}

// The documented layout, written out field by field.
std::string ByHand(std::string_view magic, std::uint32_t version, std::string_view message,
                   std::string_view trailer = {}) {
  std::string rest;
  Put<std::uint64_t>(&rest, message.size());
  rest.append(message);
  rest.append(trailer);
  std::string out(magic);
  Put<std::uint32_t>(&out, version);
  Put<std::uint32_t>(&out, Crc32(rest));
  return out + rest;
}

std::string Refusal(const FrameFormat& format, const std::string& contents) {
  const auto unframed = Unframe(format, contents);
  EXPECT_FALSE(unframed.ok()) << "accepted";
  if (unframed.ok()) return "";
  EXPECT_EQ(unframed.error().code(), ErrorCode::kBadInput);
  return unframed.error().message();
}

TEST(FrameTest, Crc32IsZlibs) {
  EXPECT_EQ(Crc32("123456789"), 0xCBF43926u);  // the CRC-32 check value
  EXPECT_EQ(Crc32(""), 0u);
}

TEST(FrameTest, TheImageIsTheDocumentedLayout) {
  const std::string framed = Frame(kPlain, "hello");
  EXPECT_EQ(framed, ByHand("SATEST\r\n", 3, "hello"));
  ASSERT_EQ(framed.size(), kFrameHeaderBytes + 5);
  std::uint64_t length = 0;
  std::memcpy(&length, framed.data() + 16, sizeof(length));
  EXPECT_EQ(length, 5u);

  const std::string with_trailer =
      Frame(kWithTrailer, "msg", 4, [](std::string* out) { out->append("RAW!"); });
  EXPECT_EQ(with_trailer, ByHand("SATRLR\r\n", 1, "msg", "RAW!"));
}

TEST(FrameTest, UnframeReturnsTheMessageAndTheTrailer) {
  const std::string plain = ByHand("SATEST\r\n", 3, "payload");
  const auto a = Unframe(kPlain, plain);
  ASSERT_TRUE(a.ok()) << a.error().message();
  EXPECT_EQ(a->message, "payload");
  EXPECT_TRUE(a->trailer.empty());

  const std::string trailed = ByHand("SATRLR\r\n", 1, "payload", "tail");
  const auto b = Unframe(kWithTrailer, trailed);
  ASSERT_TRUE(b.ok()) << b.error().message();
  EXPECT_EQ(b->message, "payload");
  EXPECT_EQ(b->trailer, "tail");
  const auto empty = Unframe(kPlain, ByHand("SATEST\r\n", 3, ""));
  ASSERT_TRUE(empty.ok()) << empty.error().message();
  EXPECT_TRUE(empty->message.empty());
}

TEST(FrameTest, TooShortIsTruncatedWhenItStartsLikeTheMagicAndForeignOtherwise) {
  const std::string good = Frame(kPlain, "payload");
  EXPECT_EQ(Refusal(kPlain, good.substr(0, 10)),
            "test file is truncated (10 bytes, shorter than its 24-byte header)");
  EXPECT_EQ(Refusal(kPlain, good.substr(0, 3)),
            "test file is truncated (3 bytes, shorter than its 24-byte header)");
  EXPECT_EQ(Refusal(kPlain, ""),
            "test file is truncated (0 bytes, shorter than its 24-byte header)");
  EXPECT_EQ(Refusal(kPlain, "hello"),
            "not a framed softarm test file (it does not start with the SATEST magic; older "
            "files: write them again)");
}

TEST(FrameTest, ForeignMagicIsRefusedWithTheHint) {
  std::string other = Frame(kPlain, "payload");
  other[0] = 'X';
  EXPECT_EQ(Refusal(kPlain, other),
            "not a framed softarm test file (it does not start with the SATEST magic; older "
            "files: write them again)");
  // The other kind's file, and a frame without a hint.
  EXPECT_EQ(Refusal(kWithTrailer, Frame(kPlain, "payload")),
            "not a framed softarm trailer file (it does not start with the SATRLR magic)");
  // Text-mode mangling of the CR/LF pair.
  std::string mangled = Frame(kPlain, "payload");
  mangled.erase(6, 1);
  EXPECT_NE(Refusal(kPlain, mangled).find("SATEST magic"), std::string::npos);
}

TEST(FrameTest, UnknownVersionIsRefused) {
  EXPECT_EQ(Refusal(kPlain, ByHand("SATEST\r\n", 4, "payload")),
            "test file version 4 is not known (this build reads 3)");
}

TEST(FrameTest, InconsistentLengthSaysWhetherTheCrcMatches) {
  // Truncated: the header announces more than there is, and the CRC no longer matches.
  const std::string good = Frame(kPlain, "payload");
  EXPECT_EQ(Refusal(kPlain, good.substr(0, good.size() - 2)),
            "test file is truncated or damaged (its header announces a message of 7 bytes, 5 "
            "bytes follow the header; CRC32 mismatch)");
  // Trailing bytes where the format has none.
  EXPECT_EQ(Refusal(kPlain, good + "x"),
            "test file is truncated or damaged (its header announces a message of 7 bytes, 8 "
            "bytes follow the header; CRC32 mismatch)");
  // Written so, with a correct CRC over the lie.
  std::string lie = "SATEST\r\n";
  Put<std::uint32_t>(&lie, 3);
  std::string rest;
  Put<std::uint64_t>(&rest, 100);
  rest += "payload";
  Put<std::uint32_t>(&lie, Crc32(rest));
  EXPECT_EQ(Refusal(kPlain, lie + rest),
            "test file is inconsistent (its header announces a message of 100 bytes, 7 bytes "
            "follow the header, though its CRC32 matches)");
  // With a trailer, a message shorter than the rest is fine; a longer one is not.
  const std::string trailed = Frame(kWithTrailer, "msg", 4, [](std::string* o) { *o += "tail"; });
  EXPECT_NE(Refusal(kWithTrailer, trailed.substr(0, kFrameHeaderBytes + 2)).find("truncated"),
            std::string::npos);
}

TEST(FrameTest, FlippedBitsAreACrcMismatch) {
  const std::string good = Frame(kPlain, "payload");
  for (std::size_t at = 12; at < good.size(); ++at) {
    if (at >= 16 && at < kFrameHeaderBytes) continue;  // the length: the test above
    std::string bad = good;
    bad[at] = static_cast<char>(bad[at] ^ 0x04);
    EXPECT_EQ(Refusal(kPlain, bad), "test file is damaged (CRC32 mismatch)") << "byte " << at;
  }
  const std::string trailed = Frame(kWithTrailer, "msg", 4, [](std::string* o) { *o += "tail"; });
  std::string bad = trailed;
  bad.back() = 'X';
  EXPECT_EQ(Refusal(kWithTrailer, bad), "trailer file is damaged or truncated (CRC32 mismatch)");
}

// One order: each check wins over the ones after it.
TEST(FrameTest, ChecksRunInTheDocumentedOrder) {
  std::string wrong_everything = ByHand("SATEST\r\n", 9, "payload");
  wrong_everything[kFrameHeaderBytes] ^= 1;        // CRC mismatch
  wrong_everything[16] = static_cast<char>(0x7f);  // inconsistent length
  EXPECT_NE(Refusal(kPlain, wrong_everything).find("version 9"), std::string::npos);
  std::string length_and_crc = ByHand("SATEST\r\n", 3, "payload");
  length_and_crc[16] = static_cast<char>(0x7f);
  EXPECT_NE(Refusal(kPlain, length_and_crc).find("announces a message of 127 bytes"),
            std::string::npos);
  std::string foreign_and_version = ByHand("XATEST\r\n", 9, "payload");
  EXPECT_NE(Refusal(kPlain, foreign_and_version).find("not a framed"), std::string::npos);
  EXPECT_NE(Refusal(kPlain, "XATEST\r\n").find("not a framed"), std::string::npos);
}

}  // namespace
}  // namespace softarm::util
