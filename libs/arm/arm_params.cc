#include "libs/arm/arm_params.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "libs/config/loader.h"

namespace softarm::arm {
namespace {

std::string Describe(const char* key, const char* rule, double value) {
  std::ostringstream out;
  out << "arm." << key << " " << rule << " (got " << value << ")";
  return out.str();
}

// Largest magnitude accepted for an offset (mm), a base translation (mm), a rotation (deg):
// a calibration far outside these is a wrong measurement setup, not an arm.
constexpr double kMaxOffsetMm = 20.0;
constexpr double kMaxBasePositionMm = 10000.0;
constexpr double kMaxBaseRotationDeg = 180.0;

// A key of N comma-separated finite numbers.
template <size_t N>
void AddList(config::Keys<ArmParams>& keys, const char* name,
             std::array<double, N> ArmParams::*field, const char* help,
             std::function<std::optional<std::string>(const std::array<double, N>&)> check) {
  const auto set = [field](ArmParams& a, std::string_view text) {
    const std::vector<std::string> parts = config::SplitList(text);
    if (parts.size() != N) {
      throw std::invalid_argument("expected " + std::to_string(N) +
                                  " comma-separated numbers, got " + std::to_string(parts.size()));
    }
    for (size_t i = 0; i < N; ++i) {
      (a.*field)[i] = config::ParseFinite(parts[i], std::numeric_limits<double>::max());
    }
  };
  const auto get = [field](const ArmParams& a) {
    std::string out;
    for (size_t i = 0; i < N; ++i) {
      if (i > 0) out.push_back(',');
      out.append(config::FormatDouble((a.*field)[i]));
    }
    return out;
  };
  keys.AddCustom(name, help, "N,N,..", set, get,
                 [field, check](const ArmParams& a) { return check(a.*field); });
}

// Every element within +-bound (NaN is not).
template <size_t N>
std::function<std::optional<std::string>(const std::array<double, N>&)> EachWithin(double bound) {
  return [bound](const std::array<double, N>& values) -> std::optional<std::string> {
    for (double v : values) {
      if (!(std::abs(v) <= bound)) {
        return "must be within +-" + config::FormatDouble(bound) + ", got " +
               config::FormatDouble(v);
      }
    }
    return std::nullopt;
  };
}

// The one check across the arm's fields (the per-field ranges are on the keys).
std::optional<std::string> CrossFieldProblem(const ArmParams& a) {
  if (a.max_length_mm <= a.min_length_mm) {
    return Describe("max_length_mm", "must be > arm.min_length_mm", a.max_length_mm);
  }
  if (a.initial_length_mm < a.min_length_mm || a.initial_length_mm > a.max_length_mm) {
    return Describe("initial_length_mm", "must lie within [arm.min_length_mm, arm.max_length_mm]",
                    a.initial_length_mm);
  }
  if (a.MaxBendingAngle() > kMaxBendingAngleRad) {
    std::ostringstream out;
    const bool second = a.chamber_radius2_mm > 0 && a.chamber_radius2_mm < a.chamber_radius_mm;
    out << (second ? "arm.chamber_radius2_mm" : "arm.chamber_radius_mm")
        << " too small for the length range: a segment could bend " << a.MaxBendingAngle()
        << " rad, more than the model's " << kMaxBendingAngleRad
        << " rad (need arm.chamber_radius_mm >= "
        << 2.0 * (a.max_length_mm - a.min_length_mm) / (3.0 * kMaxBendingAngleRad) << ")";
    return out.str();
  }
  return std::nullopt;
}

}  // namespace

double ArmParams::MaxBendingAngle() const {
  double worst = 0.0;
  for (int segment = 0; segment < 2; ++segment) {
    const auto first = length_offset_mm.begin() + 3 * segment;
    const double spread = *std::max_element(first, first + 3) - *std::min_element(first, first + 3);
    worst = std::max(
        worst, 2.0 * (max_length_mm - min_length_mm + spread) / (3.0 * SegmentRadius(segment)));
  }
  return worst;
}

std::optional<std::string> ArmParams::Validate() const {
  // The rules live once, in the keys; arms built in code pass the same ones.
  static const config::Keys<ArmParams> keys = ArmParamsKeys();
  return config::FirstProblem(keys, *this, "arm.");
}

config::Keys<ArmParams> ArmParamsKeys() {
  config::Keys<ArmParams> keys;
  keys.Add("chamber_radius_mm", &ArmParams::chamber_radius_mm,
           "chamber distance d from the segment axis, mm", config::Positive<double>())
      .Add("min_length_mm", &ArmParams::min_length_mm, "shortest chamber length, mm",
           config::Positive<double>())
      .Add("max_length_mm", &ArmParams::max_length_mm, "longest chamber length, mm",
           config::Positive<double>())
      .Add("connector_mm", &ArmParams::connector_mm, "connector length between the segments, mm",
           config::AtLeast(0.0))
      .Add("initial_length_mm", &ArmParams::initial_length_mm,
           "length of every chamber at an episode's start, mm", config::Positive<double>())
      .Add("chamber_radius2_mm", &ArmParams::chamber_radius2_mm,
           "chamber distance d of segment 2, mm (0: same as chamber_radius_mm)",
           config::AtLeast(0.0));
  AddList<6>(keys, "length_offset_mm", &ArmParams::length_offset_mm,
             "per-chamber length offsets, actual = commanded + offset, mm (6 numbers)",
             EachWithin<6>(kMaxOffsetMm));
  AddList<3>(keys, "base_position_mm", &ArmParams::base_position_mm,
             "arm base origin in the tracker frame, mm (x,y,z)", EachWithin<3>(kMaxBasePositionMm));
  AddList<3>(keys, "base_rotation_deg", &ArmParams::base_rotation_deg,
             "arm base rotation in the tracker frame, rotation vector (axis*angle), degrees",
             [](const std::array<double, 3>& r) -> std::optional<std::string> {
               const double angle = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
               if (angle <= kMaxBaseRotationDeg) return std::nullopt;
               return "must be a rotation of at most 180 degrees, got " +
                      config::FormatDouble(angle);
             });
  keys.AddCheck(CrossFieldProblem);
  return keys;
}

}  // namespace softarm::arm
