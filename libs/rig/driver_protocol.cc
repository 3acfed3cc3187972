#include "libs/rig/driver_protocol.h"

#include <charconv>
#include <cmath>
#include <vector>

namespace softarm::rig {
namespace {

void AppendNumber(std::string& out, double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  out.append(buf, r.ptr);
}

std::vector<std::string_view> SplitCommas(std::string_view line, std::size_t max_fields) {
  std::vector<std::string_view> fields;
  std::size_t start = 0;
  while (fields.size() < max_fields) {
    const std::size_t comma = line.find(',', start);
    if (comma == std::string_view::npos || fields.size() + 1 == max_fields) {
      fields.push_back(line.substr(start));
      break;
    }
    fields.push_back(line.substr(start, comma - start));
    start = comma + 1;
  }
  return fields;
}

util::Result<std::uint64_t> ParseSeq(std::string_view text) {
  std::uint64_t v = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || r.ec != std::errc() || r.ptr != text.data() + text.size()) {
    return util::BadInput("SEQ '" + std::string(text) + "' is not a whole unsigned number");
  }
  return v;
}

util::Result<double> ParseValue(std::string_view text, const char* what) {
  double v = 0;
  // from_chars reads "nan" and "inf" too; they are refused below.
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || r.ec != std::errc() || r.ptr != text.data() + text.size()) {
    return util::BadInput(std::string(what) + " '" + std::string(text) + "' is not a number");
  }
  if (!std::isfinite(v) || std::fabs(v) > kMaxDriverValueMm) {
    return util::BadInput(std::string(what) + " '" + std::string(text) +
                          "' is not finite or beyond 1e4 mm");
  }
  return v;
}

}  // namespace

std::uint64_t SeqOf(const DriverReply& reply) {
  return std::visit([](const auto& r) { return r.seq; }, reply);
}

std::string FormatCommand(std::uint64_t seq, const Commands& commands_mm) {
  std::string out = "cmd,";
  out += std::to_string(seq);
  for (double c : commands_mm) {
    out.push_back(',');
    AppendNumber(out, c);
  }
  out.push_back('\n');
  return out;
}

std::string FormatMeasurement(const Measurement& m) {
  std::string out = "meas,";
  out += std::to_string(m.seq);
  for (double v : m.tip_mm) {
    out.push_back(',');
    AppendNumber(out, v);
  }
  if (m.lengths_mm) {
    for (double v : *m.lengths_mm) {
      out.push_back(',');
      AppendNumber(out, v);
    }
  }
  out.push_back('\n');
  return out;
}

std::string FormatFault(const DriverFault& f) {
  return "fault," + std::to_string(f.seq) + "," + f.text + "\n";
}

util::Result<DriverReply> ParseDriverLine(std::string_view line) {
  if (line.size() > kMaxDriverLineBytes) {
    return util::BadInput("line of " + std::to_string(line.size()) + " bytes (at most " +
                          std::to_string(kMaxDriverLineBytes) + ")");
  }
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  for (char c : line) {
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) > 0x7e) {
      return util::BadInput("line holds a byte that is not printable ASCII");
    }
  }
  if (line.starts_with("fault,")) {
    const std::vector<std::string_view> f = SplitCommas(line, 3);
    if (f.size() != 3 || f[2].empty()) return util::BadInput("fault line needs SEQ and a text");
    SOFTARM_ASSIGN_OR_RETURN(const std::uint64_t seq, ParseSeq(f[1]));
    return DriverReply(DriverFault{seq, std::string(f[2])});
  }
  if (!line.starts_with("meas,")) {
    std::string head(line.substr(0, 40));
    return util::BadInput("not a driver line (meas or fault): '" + head + "'");
  }
  const std::vector<std::string_view> f = SplitCommas(line, 64);
  if (f.size() != 5 && f.size() != 11) {
    return util::BadInput("meas line has " + std::to_string(f.size() - 2) +
                          " values (3: x,y,z, or 9: x,y,z,l1..l6)");
  }
  Measurement m;
  SOFTARM_ASSIGN_OR_RETURN(m.seq, ParseSeq(f[1]));
  for (int i = 0; i < 3; ++i) {
    SOFTARM_ASSIGN_OR_RETURN(m.tip_mm[i], ParseValue(f[2 + i], "tip"));
  }
  if (f.size() == 11) {
    Commands l{};
    for (int i = 0; i < kChambers; ++i) {
      SOFTARM_ASSIGN_OR_RETURN(l[i], ParseValue(f[5 + i], "length"));
    }
    m.lengths_mm = l;
  }
  return DriverReply(std::move(m));
}

util::Status CheckSeq(const DriverReply& reply, std::uint64_t expected) {
  const std::uint64_t seq = SeqOf(reply);
  if (seq > expected) {
    return util::BadInput("reply for SEQ " + std::to_string(seq) +
                          " while the command in flight "
                          "is " +
                          std::to_string(expected));
  }
  return util::OkStatus();
}

}  // namespace softarm::rig
