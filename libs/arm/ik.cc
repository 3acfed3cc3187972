#include "libs/arm/ik.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

namespace softarm::arm {
namespace {

struct Attempt {
  Lengths lengths;
  Eigen::Vector3d tip;
  double error;
  int iterations;
};

Attempt Descend(const PccModel& model, const Eigen::Vector3d& target, const Lengths& start,
                const IkSettings& settings) {
  const double lo = model.params().min_length_mm;
  const double hi = model.params().max_length_mm;
  Attempt a{model.Clamp(start), {}, 0.0, 0};
  a.tip = model.Tip(a.lengths);
  a.error = (target - a.tip).norm();
  double lambda = settings.initial_damping;
  while (a.iterations < settings.max_iterations && a.error > settings.tolerance_mm &&
         lambda <= settings.max_damping) {
    ++a.iterations;
    const Eigen::Vector3d e = target - a.tip;
    Jacobian j = model.TipJacobian(a.lengths);
    // A chamber on a bound whose free step would push it further out is frozen: its
    // column is dropped so the remaining chambers take up the motion.
    Lengths free_step = j.transpose() * e;
    for (int i = 0; i < kNumChambers; ++i) {
      if ((a.lengths[i] <= lo && free_step[i] < 0) || (a.lengths[i] >= hi && free_step[i] > 0)) {
        j.col(i).setZero();
      }
    }
    const Eigen::Matrix3d jjt = j * j.transpose() + lambda * lambda * Eigen::Matrix3d::Identity();
    Lengths step = j.transpose() * jjt.ldlt().solve(e);
    const double largest = step.cwiseAbs().maxCoeff();
    if (largest > settings.max_step_mm) step *= settings.max_step_mm / largest;
    const Lengths candidate = model.Clamp(a.lengths + step);
    const Eigen::Vector3d tip = model.Tip(candidate);
    const double error = (target - tip).norm();
    if (error < a.error) {
      a.lengths = candidate;
      a.tip = tip;
      a.error = error;
      lambda = std::max(lambda * 0.5, 1e-9);
    } else {
      lambda *= 4.0;
    }
  }
  return a;
}

}  // namespace

IkResult SolveIk(const PccModel& model, const Eigen::Vector3d& target, const Lengths& start,
                 const IkSettings& settings) {
  IkResult result;
  if (!target.allFinite() || !start.allFinite()) {
    result.lengths = model.InitialLengths();
    result.tip = model.Tip(result.lengths);
    result.error_mm = std::numeric_limits<double>::infinity();
    return result;
  }
  Attempt best = Descend(model, target, start, settings);
  int iterations = best.iterations;
  const double lo = model.params().min_length_mm;
  const double hi = model.params().max_length_mm;
  // Restarts from fixed points of the box (a low-discrepancy pattern), deterministic.
  for (int r = 0; r < settings.restarts && best.error > settings.tolerance_mm; ++r) {
    Lengths seed;
    for (int i = 0; i < kNumChambers; ++i) {
      const double frac = std::fmod(
          0.5 + (r + 1) * 0.6180339887498949 * (i + 1) + 0.31 * i * (r + 1) * (r + 1), 1.0);
      seed[i] = lo + (hi - lo) * (0.15 + 0.7 * frac);
    }
    Attempt a = Descend(model, target, seed, settings);
    iterations += a.iterations;
    if (a.error < best.error) best = a;
  }
  result.reached = best.error <= settings.tolerance_mm;
  result.lengths = best.lengths;
  result.tip = best.tip;
  result.error_mm = best.error;
  result.iterations = iterations;
  return result;
}

IkController::IkController(const PccModel& model, double max_increment_mm, IkSettings settings)
    : model_(model), max_increment_mm_(max_increment_mm), settings_(settings) {}

Lengths IkController::Act(const Lengths& current, const Eigen::Vector3d& target) const {
  const IkResult ik = SolveIk(model_, target, current, settings_);
  return (ik.lengths - model_.Clamp(current))
      .cwiseMax(-max_increment_mm_)
      .cwiseMin(max_increment_mm_);
}

std::vector<Lengths> IkController::Plan(const Lengths& start, const Eigen::Vector3d& target,
                                        double tolerance_mm, int max_steps) const {
  std::vector<Lengths> plan;
  Lengths lengths = model_.Clamp(start);
  for (int step = 0; step < max_steps; ++step) {
    if ((model_.Tip(lengths) - target).norm() <= tolerance_mm) break;
    const Lengths action = Act(lengths, target);
    plan.push_back(action);
    lengths = model_.Clamp(lengths + action);
  }
  return plan;
}

}  // namespace softarm::arm
