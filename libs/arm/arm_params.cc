#include "libs/arm/arm_params.h"

#include <cmath>
#include <sstream>

namespace softarm::arm {
namespace {

std::string Describe(const char* key, const char* rule, double value) {
  std::ostringstream out;
  out << "arm." << key << " " << rule << " (got " << value << ")";
  return out.str();
}

}  // namespace

double ArmParams::MaxBendingAngle() const {
  return 2.0 * (max_length_mm - min_length_mm) / (3.0 * chamber_radius_mm);
}

std::optional<std::string> ArmParams::Validate() const {
  const struct {
    const char* key;
    double value;
  } fields[] = {{"chamber_radius_mm", chamber_radius_mm},
                {"min_length_mm", min_length_mm},
                {"max_length_mm", max_length_mm},
                {"connector_mm", connector_mm},
                {"initial_length_mm", initial_length_mm}};
  for (const auto& field : fields) {
    if (!std::isfinite(field.value)) return Describe(field.key, "must be finite", field.value);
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
    out << "arm.chamber_radius_mm too small for the length range: a segment could bend "
        << MaxBendingAngle() << " rad, more than the model's " << kMaxBendingAngleRad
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
      .AddCheck([](const ArmParams& arm) { return arm.Validate(); });
  return keys;
}

}  // namespace softarm::arm
