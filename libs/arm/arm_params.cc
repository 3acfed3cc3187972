#include "libs/arm/arm_params.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <vector>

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
             std::array<double, N> ArmParams::*field, const char* help) {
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
  keys.AddCustom(name, help, "N,N,..", set, get);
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
  const struct {
    const char* key;
    double value;
  } fields[] = {
      {"chamber_radius_mm", chamber_radius_mm}, {"min_length_mm", min_length_mm},
      {"max_length_mm", max_length_mm},         {"connector_mm", connector_mm},
      {"initial_length_mm", initial_length_mm}, {"chamber_radius2_mm", chamber_radius2_mm}};
  for (const auto& field : fields) {
    if (!std::isfinite(field.value)) return Describe(field.key, "must be finite", field.value);
  }
  if (chamber_radius2_mm < 0) {
    return Describe("chamber_radius2_mm", "must be >= 0 (0: same as chamber_radius_mm)",
                    chamber_radius2_mm);
  }
  for (double v : length_offset_mm) {
    if (!(std::abs(v) <= kMaxOffsetMm))
      return Describe("length_offset_mm", "must be within +-20", v);
  }
  for (double v : base_position_mm) {
    if (!(std::abs(v) <= kMaxBasePositionMm)) {
      return Describe("base_position_mm", "must be within +-10000", v);
    }
  }
  {
    const double angle = std::sqrt(base_rotation_deg[0] * base_rotation_deg[0] +
                                   base_rotation_deg[1] * base_rotation_deg[1] +
                                   base_rotation_deg[2] * base_rotation_deg[2]);
    if (!(angle <= kMaxBaseRotationDeg)) {
      return Describe("base_rotation_deg", "must be a rotation of at most 180 degrees", angle);
    }
  }
  if (chamber_radius_mm <= 0)
    return Describe("chamber_radius_mm", "must be > 0", chamber_radius_mm);
  if (min_length_mm <= 0) return Describe("min_length_mm", "must be > 0", min_length_mm);
  if (max_length_mm <= min_length_mm) {
    return Describe("max_length_mm", "must be > arm.min_length_mm", max_length_mm);
  }
  if (connector_mm < 0) return Describe("connector_mm", "must be >= 0", connector_mm);
  if (initial_length_mm < min_length_mm || initial_length_mm > max_length_mm) {
    return Describe("initial_length_mm", "must lie within [min_length_mm, max_length_mm]",
                    initial_length_mm);
  }
  if (MaxBendingAngle() > kMaxBendingAngleRad) {
    std::ostringstream out;
    const bool second = chamber_radius2_mm > 0 && chamber_radius2_mm < chamber_radius_mm;
    out << (second ? "arm.chamber_radius2_mm" : "arm.chamber_radius_mm")
        << " too small for the length range: a segment could bend " << MaxBendingAngle()
        << " rad, more than the model's " << kMaxBendingAngleRad
        << " rad (need chamber_radius_mm >= "
        << 2.0 * (max_length_mm - min_length_mm) / (3.0 * kMaxBendingAngleRad) << ")";
    return out.str();
  }
  return std::nullopt;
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
             "per-chamber length offsets, actual = commanded + offset, mm (6 numbers)");
  AddList<3>(keys, "base_position_mm", &ArmParams::base_position_mm,
             "arm base origin in the tracker frame, mm (x,y,z)");
  AddList<3>(keys, "base_rotation_deg", &ArmParams::base_rotation_deg,
             "arm base rotation in the tracker frame, rotation vector (axis*angle), degrees");
  keys.AddCheck([](const ArmParams& arm) { return arm.Validate(); });
  return keys;
}

}  // namespace softarm::arm
