#include "libs/env/tasks.h"

#include <cmath>
#include <stdexcept>

#include "libs/env/reach_env.h"

namespace softarm::env {
namespace {

constexpr double kTwoPi = 6.283185307179586;

void CheckSpeed(double speed) {
  if (!(speed > 0) || !std::isfinite(speed)) {
    throw std::invalid_argument("trajectory speed must be > 0 mm per step");
  }
}

}  // namespace

std::vector<PositionTask> PaperPositionTasks() {
  return {{"paper_a", {162, 72, 307}}, {"paper_b", {-91, 147, 311}}};
}

std::vector<PositionTask> HeldOutPositionTasks(const arm::PccModel& model, const TaskRegion& region,
                                               int count, uint64_t seed) {
  SplitMix64 rng(seed ^ 0x5EEDF00DCAFEULL);
  std::vector<PositionTask> tasks;
  tasks.reserve(count);
  for (int i = 0; i < count; ++i) {
    tasks.push_back({"heldout_" + std::to_string(i), SampleTarget(model, region, rng)});
  }
  return tasks;
}

Trajectory::Trajectory(std::string name, std::vector<Eigen::Vector3d> points, int settle_steps)
    : name_(std::move(name)), points_(std::move(points)), settle_steps_(settle_steps) {
  if (points_.empty()) throw std::invalid_argument("trajectory " + name_ + " has no points");
  if (settle_steps_ < 0 || settle_steps_ > num_steps()) {
    throw std::invalid_argument("trajectory " + name_ + ": settle steps out of range");
  }
}

Trajectory Trajectory::Line(std::string name, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                            double speed, int settle_steps) {
  CheckSpeed(speed);
  const double length = (b - a).norm();
  const int moving = std::max(1, static_cast<int>(std::ceil(length / speed)));
  std::vector<Eigen::Vector3d> points(settle_steps, a);
  for (int i = 1; i <= moving; ++i) {
    points.push_back(a + (b - a) * std::min(1.0, i * speed / std::max(length, 1e-12)));
  }
  return Trajectory(std::move(name), std::move(points), settle_steps);
}

Trajectory Trajectory::Circle(std::string name, const Eigen::Vector3d& center, double radius,
                              double speed, int settle_steps) {
  return Helix(std::move(name), center, radius, 0.0, 1.0, speed, settle_steps);
}

Trajectory Trajectory::Helix(std::string name, const Eigen::Vector3d& center, double radius,
                             double rise_mm, double turns, double speed, int settle_steps) {
  CheckSpeed(speed);
  if (!(radius > 0) || !(turns > 0)) {
    throw std::invalid_argument("trajectory " + name + ": radius and turns must be > 0");
  }
  const double path = std::hypot(kTwoPi * radius * turns, rise_mm);
  const int moving = std::max(1, static_cast<int>(std::ceil(path / speed)));
  auto at = [&](double t) {
    const double angle = kTwoPi * turns * t;
    return Eigen::Vector3d(center.x() + radius * std::cos(angle),
                           center.y() + radius * std::sin(angle), center.z() + rise_mm * t);
  };
  std::vector<Eigen::Vector3d> points(settle_steps, at(0.0));
  for (int i = 1; i <= moving; ++i) points.push_back(at(static_cast<double>(i) / moving));
  return Trajectory(std::move(name), std::move(points), settle_steps);
}

Trajectory Trajectory::FromTimedPoints(std::string name,
                                       const std::vector<std::pair<int, Eigen::Vector3d>>& points,
                                       int settle_steps) {
  if (points.empty()) throw std::invalid_argument("trajectory " + name + " has no points");
  if (points.front().first != 0) {
    throw std::invalid_argument("trajectory " + name + ": the first point must be at step 0");
  }
  std::vector<Eigen::Vector3d> out(settle_steps, points.front().second);
  out.push_back(points.front().second);
  for (size_t i = 1; i < points.size(); ++i) {
    const auto& [s0, p0] = points[i - 1];
    const auto& [s1, p1] = points[i];
    if (s1 <= s0) {
      throw std::invalid_argument("trajectory " + name + ": steps must increase (point " +
                                  std::to_string(i) + ")");
    }
    if (!p1.allFinite()) {
      throw std::invalid_argument("trajectory " + name + ": non-finite point " + std::to_string(i));
    }
    for (int s = s0 + 1; s <= s1; ++s) {
      out.push_back(p0 + (p1 - p0) * (static_cast<double>(s - s0) / (s1 - s0)));
    }
  }
  return Trajectory(std::move(name), std::move(out), settle_steps);
}

const Eigen::Vector3d& Trajectory::TargetAt(int step) const {
  if (step < 0) return points_.front();
  if (step >= num_steps()) return points_.back();
  return points_[step];
}

std::vector<Trajectory> PaperTrajectories(double speed, int settle_steps) {
  return {Trajectory::Line("paper_line_1", {30, 80, 339}, {100, 170, 310}, speed, settle_steps),
          Trajectory::Line("paper_line_2", {90, 30, 340}, {170, 100, 300}, speed, settle_steps)};
}

std::vector<Trajectory> StandardTrajectories(double speed, int settle_steps) {
  std::vector<Trajectory> all = PaperTrajectories(speed, settle_steps);
  all.push_back(Trajectory::Circle("circle", {60, 60, 325}, 40, speed, settle_steps));
  all.push_back(Trajectory::Helix("helix", {40, 90, 315}, 30, 20, 2, speed, settle_steps));
  return all;
}

Trajectory TrajectoryByName(const std::string& name, double speed, int settle_steps) {
  std::string names;
  for (Trajectory& t : StandardTrajectories(speed, settle_steps)) {
    if (t.name() == name) return t;
    names += (names.empty() ? "" : ", ") + t.name();
  }
  throw std::invalid_argument("unknown trajectory '" + name + "' (known: " + names + ")");
}

}  // namespace softarm::env
