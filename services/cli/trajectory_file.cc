#include "services/cli/trajectory_file.h"

#include <Eigen/Core>
#include <algorithm>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

#include "libs/util/numbers.h"

namespace softarm::cli {
namespace {

std::string Trim(std::string_view s) {
  const size_t b = s.find_first_not_of(" \t\r");
  if (b == std::string_view::npos) return "";
  const size_t e = s.find_last_not_of(" \t\r");
  return std::string(s.substr(b, e - b + 1));
}

}  // namespace

util::Result<env::Trajectory> ParseTrajectoryCsv(std::string_view text, const std::string& name,
                                                 int settle_steps) {
  std::vector<std::pair<int, Eigen::Vector3d>> points;
  bool have_header = false;
  std::istringstream in{std::string(text)};
  std::string raw;
  int line_number = 0;
  auto fail = [&](const std::string& what) {
    return util::BadInput(std::to_string(line_number) + ": " + what);
  };
  while (std::getline(in, raw)) {
    ++line_number;
    const std::string line = Trim(raw);
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> fields;
    std::stringstream ls(line);
    std::string field;
    while (std::getline(ls, field, ',')) fields.push_back(Trim(field));
    if (line.back() == ',') fields.push_back("");
    if (!have_header) {
      if (fields != std::vector<std::string>{"step", "x", "y", "z"}) {
        return fail("expected the header 'step,x,y,z', got '" + line + "'");
      }
      have_header = true;
      continue;
    }
    if (fields.size() != 4) {
      return fail("expected 4 comma-separated values (step,x,y,z), got " +
                  std::to_string(fields.size()));
    }
    const std::optional<long long> step = util::ParseInt(fields[0]);
    if (!step) return fail("step '" + fields[0] + "' is not an integer");
    if (*step < 0 || *step > kMaxTrajectoryStep) {
      return fail("step " + fields[0] + " is outside [0, " + std::to_string(kMaxTrajectoryStep) +
                  "]");
    }
    if (points.empty() && *step != 0)
      return fail("the first point must be at step 0, got " + fields[0]);
    if (!points.empty() && *step <= points.back().first) {
      return fail("steps must increase strictly: " + fields[0] + " after " +
                  std::to_string(points.back().first));
    }
    Eigen::Vector3d p;
    for (int k = 0; k < 3; ++k) {
      const std::optional<double> v = util::ParseDouble(fields[1 + k]);
      if (!v) {
        return fail(std::string(1, "xyz"[k]) + " '" + fields[1 + k] + "' is not a finite number");
      }
      p[k] = *v;
    }
    points.emplace_back(static_cast<int>(*step), p);
  }
  if (!have_header) {
    line_number = std::max(line_number, 1);
    return fail("empty file: expected the header 'step,x,y,z' and at least one point");
  }
  if (points.empty()) return fail("no points after the header");
  try {
    return env::Trajectory::FromTimedPoints(name, points, settle_steps);
  } catch (const std::invalid_argument& e) {  // env's own checks (settle steps)
    return util::BadInput(e.what());
  }
}

}  // namespace softarm::cli
