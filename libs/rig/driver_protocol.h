// The driver protocol (docs/rig.md "Driver protocol"): lines of ASCII between softarm-rig
// and the program that moves the arm.
//   rig -> driver, one per control step:  cmd,SEQ,c1,c2,c3,c4,c5,c6   (chamber commands, mm)
//   driver -> rig, one per command:       meas,SEQ,x,y,z[,l1,...,l6]  (tip in the tracker
//                                         frame, mm; optionally the measured lengths)
//                                     or  fault,SEQ,TEXT
// SEQ counts from 0. Fields are separated by single commas, no spaces; a trailing "\r"
// is tolerated (a Windows driver).
//
// Contract: pure functions, nothing blocks. ParseDriverLine() is strict: an unknown
// verb, a wrong field count, a field that is not a whole decimal number, NaN or inf, a
// line over kMaxDriverLineBytes, or an empty fault text is BadInput naming what was
// wrong. CheckSeq() says whether a reply answers the command in flight (BadInput for one
// from the future; stale ones are the caller's to drop).
#ifndef SOFTARM_LIBS_RIG_DRIVER_PROTOCOL_H_
#define SOFTARM_LIBS_RIG_DRIVER_PROTOCOL_H_

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>

#include "libs/rig/rig_settings.h"
#include "libs/util/result.h"

namespace softarm::rig {

// Longest line either side may write, bytes, without its newline.
inline constexpr std::size_t kMaxDriverLineBytes = 512;
// Largest magnitude of any number on the wire, mm (a tracker frame 10 m across).
inline constexpr double kMaxDriverValueMm = 1e4;

struct Measurement {
  std::uint64_t seq = 0;
  std::array<double, 3> tip_mm{};
  std::optional<Commands> lengths_mm;
};

struct DriverFault {
  std::uint64_t seq = 0;
  std::string text;
};

using DriverReply = std::variant<Measurement, DriverFault>;

std::uint64_t SeqOf(const DriverReply& reply);

// "cmd,SEQ,c1,...,c6\n" with each command in the shortest form that reads back exactly.
std::string FormatCommand(std::uint64_t seq, const Commands& commands_mm);

// One line without its newline.
util::Result<DriverReply> ParseDriverLine(std::string_view line);

// OK when `reply` answers `expected`; BadInput for a SEQ ahead of it.
util::Status CheckSeq(const DriverReply& reply, std::uint64_t expected);

// The lines a driver writes (for sample drivers and tests).
std::string FormatMeasurement(const Measurement& m);
std::string FormatFault(const DriverFault& f);

}  // namespace softarm::rig

#endif  // SOFTARM_LIBS_RIG_DRIVER_PROTOCOL_H_
