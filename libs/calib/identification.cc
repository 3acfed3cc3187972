#include "libs/calib/identification.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <utility>

#include "libs/actuation/actuator.h"
#include "libs/config/keys.h"

namespace softarm::calib {
namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr int kP = kNumDynamicParams;
// The per-chamber parameters, in their order within a chamber's block.
enum ChamberParam {
  kDead = 0,
  kLag = 1,
  kHysteresis = 2,
  kGain = 3,
  kQuadratic = 4,
  kCubic = 5,
  kRate = 6
};
const char* const kChamberKeys[kChamberParams] = {
    "dead_time_steps",      "lag_steps",         "hysteresis_mm", "map_gain",
    "map_quadratic_per_mm", "map_cubic_per_mm2", "rate_limit_mm"};
const char* const kChamberUnits[kChamberParams] = {"steps", "steps",  "mm", "1",
                                                   "1/mm",  "1/mm^2", "mm"};
// The keys' ranges (actuation_params.cc), which projected steps keep; a fitted rate limit
// stays above 0, which would mean none (a jump no derivative sees).
constexpr double kLower[kChamberParams] = {0, 0, 0, 0.2, -0.1, -0.01, 0.01};
constexpr double kUpper[kChamberParams] = {
    actuation::kMaxDeadTimeSteps, 1000, 50, 5, 0.1, 0.01, 1000};
// Finite-difference steps, small against each parameter's scale and large against the
// simulation's rounding.
constexpr double kDelta[kChamberParams] = {1e-4, 1e-4, 1e-5, 1e-6, 1e-8, 1e-10, 1e-4};

using Normal = Eigen::Matrix<double, kP, kP>;
using ParamVec = Eigen::Matrix<double, kP, 1>;

struct Model {
  arm::ArmParams arm;
  actuation::ActuationParams act;
};

// Parameter j of chamber k; `Params` is ActuationParams or its const.
template <typename Params>
auto& At(Params& a, int k, int j) {
  switch (j) {
    case kDead:
      return a.dead_time_steps[k];
    case kLag:
      return a.lag_steps[k];
    case kHysteresis:
      return a.hysteresis_mm[k];
    case kGain:
      return a.map_gain[k];
    case kQuadratic:
      return a.map_quadratic_per_mm[k];
    case kCubic:
      return a.map_cubic_per_mm2[k];
    default:
      return a.rate_limit_mm[k];
  }
}
double Get(const actuation::ActuationParams& a, int k, int j) { return At(a, k, j); }

std::string Fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", digits, v);
  return buf;
}

// The log, arranged for simulation: commands per chamber, the fitted rows.
struct Problem {
  int rows = 0;
  int first = 0;  // first fitted row
  std::array<std::vector<double>, 6> command;
  std::vector<Eigen::Vector3d> position;
  std::vector<arm::Lengths> lengths;  // empty without l1..l6
  std::vector<int> line;
  double reference = 0, lo = 0, hi = 0;
  std::array<bool, kP> fitted{};  // the parameters the fit moves
};

// Chamber k's lengths (the actuation's output; the geometry adds its offset) for the
// whole log, from rest at the first command, as excitation.h's rows are defined.
void RunChamber(const Problem& p, const actuation::ActuationParams& a, int k,
                std::vector<double>& out) {
  const actuation::ChamberModel m = actuation::MakeChamberModel(a, k, p.reference);
  actuation::ChamberState s;
  actuation::Rest(m, p.command[k][0], s);
  out.resize(p.rows);
  for (int t = 0; t < p.rows; ++t) out[t] = actuation::Step(m, p.command[k][t], s);
}

bool Usable(const Problem& p, const Model& m) {
  if (m.arm.Validate() || m.act.Validate()) return false;
  for (int k = 0; k < 6; ++k) {
    if (actuation::MapNotRisingAt(m.act, k, p.reference, p.lo, p.hi)) return false;
  }
  return true;
}

// |r|^2 over the fitted rows (every `stride`-th), tip and measured lengths.
double Cost(const Problem& p, const Model& m, int stride = 1) {
  std::array<std::vector<double>, 6> a;
  for (int k = 0; k < 6; ++k) RunChamber(p, m.act, k, a[k]);
  const arm::PccModel model(m.arm);
  double cost = 0;
  arm::Lengths l;
  for (int t = p.first; t < p.rows; t += stride) {
    for (int k = 0; k < 6; ++k) l[k] = a[k][t];
    cost += (p.position[t] - model.Tip(l)).squaredNorm();
    if (!p.lengths.empty()) {
      for (int k = 0; k < 6; ++k) {
        const double e = p.lengths[t][k] - l[k] - m.arm.length_offset_mm[k];
        cost += e * e;
      }
    }
  }
  return cost;
}

struct Linearisation {
  Normal a = Normal::Zero();
  ParamVec g = ParamVec::Zero();
  double cost = 0;
  int residuals = 0;
};

Linearisation Linearise(const Problem& p, const Model& m) {
  std::array<std::vector<double>, 6> a;
  for (int k = 0; k < 6; ++k) RunChamber(p, m.act, k, a[k]);
  // d length_k(t) / d theta_kj: each actuation parameter moves only its own chamber, so
  // a central difference costs one chamber's simulation, not the arm's.
  std::array<std::vector<double>, 6 * kChamberParams> sens;
  std::vector<double> plus_run, minus_run;
  for (int k = 0; k < 6; ++k) {
    for (int j = 0; j < kChamberParams; ++j) {
      std::vector<double>& s = sens[k * kChamberParams + j];
      if (!p.fitted[kNumParams + k * kChamberParams + j]) {
        s.assign(p.rows, 0.0);
        continue;
      }
      const double v = Get(m.act, k, j);
      const double h = kDelta[j] * std::max(1.0, std::abs(v));
      actuation::ActuationParams plus = m.act, minus = m.act;
      At(plus, k, j) = std::min(v + h, kUpper[j]);
      At(minus, k, j) = std::max(v - h, kLower[j]);
      const double span = Get(plus, k, j) - Get(minus, k, j);
      RunChamber(p, plus, k, plus_run);
      RunChamber(p, minus, k, minus_run);
      s.resize(p.rows);
      for (int t = 0; t < p.rows; ++t) s[t] = (plus_run[t] - minus_run[t]) / span;
    }
  }
  Linearisation lin;
  const arm::PccModel model(m.arm);
  arm::Lengths l;
  Eigen::Matrix<double, 3, kP> j;
  Eigen::Matrix<double, 1, kP> row;
  for (int t = p.first; t < p.rows; ++t) {
    for (int k = 0; k < 6; ++k) l[k] = a[k][t];
    const Eigen::Vector3d r = p.position[t] - model.Tip(l);
    // The offset columns are d tip / d chamber length (actual = length + offset).
    const Eigen::Matrix<double, 3, kNumParams> jg = ParamJacobian(m.arm, l);
    j.leftCols<kNumParams>() = jg;
    for (int k = 0; k < 6; ++k) {
      for (int q = 0; q < kChamberParams; ++q) {
        j.col(kNumParams + k * kChamberParams + q) =
            jg.col(3 + k) * sens[k * kChamberParams + q][t];
      }
    }
    lin.a.noalias() += j.transpose() * j;
    lin.g.noalias() += j.transpose() * r;
    lin.cost += r.squaredNorm();
    lin.residuals += 3;
    if (!p.lengths.empty()) {
      for (int k = 0; k < 6; ++k) {
        const double e = p.lengths[t][k] - l[k] - m.arm.length_offset_mm[k];
        row.setZero();
        row[3 + k] = 1;
        for (int q = 0; q < kChamberParams; ++q) {
          row[kNumParams + k * kChamberParams + q] = sens[k * kChamberParams + q][t];
        }
        lin.a.noalias() += row.transpose() * row;
        lin.g.noalias() += row.transpose() * e;
        lin.cost += e * e;
        ++lin.residuals;
      }
    }
  }
  // A parameter that is not fitted: its equation says delta = 0.
  for (int i = 0; i < kP; ++i) {
    if (p.fitted[i]) continue;
    lin.a.row(i).setZero();
    lin.a.col(i).setZero();
    lin.a(i, i) = 1;
    lin.g[i] = 0;
  }
  return lin;
}

Eigen::Matrix3d RotationFromVectorDeg(const std::array<double, 3>& w_deg) {
  const Eigen::Vector3d w = Eigen::Vector3d(w_deg[0], w_deg[1], w_deg[2]) * kDeg;
  if (w.norm() == 0) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
}

// A parameter step: the geometry as calibration.cc steps it (the rotation a small
// rotation in the tracker frame, degrees), the actuation projected onto its keys' ranges.
Model Apply(const Problem& p, const Model& m, const ParamVec& delta) {
  Model out = m;
  std::array<double, kNumParams> v = ParamVector(m.arm);
  for (int i = 0; i < 12; ++i) v[i] += delta[i];
  const Eigen::Vector3d w = delta.segment<3>(12) * kDeg;
  Eigen::Matrix3d r = RotationFromVectorDeg(m.arm.base_rotation_deg);
  if (w.norm() > 0) r = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix() * r;
  const Eigen::AngleAxisd aa(r);
  const Eigen::Vector3d rv = aa.axis() * aa.angle() / kDeg;
  for (int i = 0; i < 3; ++i) v[12 + i] = rv[i];
  out.arm = WithParams(m.arm, v);
  for (int k = 0; k < 6; ++k) {
    for (int j = 0; j < kChamberParams; ++j) {
      if (!p.fitted[kNumParams + k * kChamberParams + j]) continue;
      At(out.act, k, j) = std::clamp(Get(m.act, k, j) + delta[kNumParams + k * kChamberParams + j],
                                     kLower[j], kUpper[j]);
    }
  }
  return out;
}

// The first row from which the arm's state is known: after every chamber has been at
// its lowest command of the log (the plays then sit on their falling branch, whatever
// they remembered), plus the settling of a hold; 0 when the log has no such return early.
int FirstKnownRow(const Problem& p) {
  int reached = 0;
  for (int k = 0; k < 6; ++k) {
    const auto& c = p.command[k];
    const double lowest = *std::min_element(c.begin(), c.end());
    int t = 0;
    while (c[t] > lowest) ++t;
    reached = std::max(reached, t);
  }
  const int first = reached + kHoldSteps / 2;
  return first < p.rows / 4 ? first : 0;
}

// The RMS tip residual in the rows just after step inputs (dead time and lag at work) and
// elsewhere: a model that lacks a rate limit (or gets the lag wrong) misses there first.
std::pair<double, double> StepResponseResiduals(const Problem& p, const Residuals& r) {
  std::vector<bool> after(p.rows, false);
  for (int t = 1; t < p.rows; ++t) {
    double change = 0;
    for (int k = 0; k < 6; ++k)
      change = std::max(change, std::abs(p.command[k][t] - p.command[k][t - 1]));
    if (change > kMaxRampMmPerStep + 1e-9) {
      for (int i = t; i < std::min(p.rows, t + 30); ++i) after[i] = true;
    }
  }
  double in = 0, out = 0;
  int n_in = 0, n_out = 0;
  for (int t = p.first; t < p.rows; ++t) {
    const double e = r.per_measurement_mm[t - p.first];
    (after[t] ? in : out) += e * e;
    ++(after[t] ? n_in : n_out);
  }
  return {n_in > 0 ? std::sqrt(in / n_in) : 0, n_out > 0 ? std::sqrt(out / n_out) : 0};
}

}  // namespace

std::string DynamicParamName(int index) {
  if (index < kNumParams) return ParamName(index);
  const int k = (index - kNumParams) / kChamberParams;
  const int j = (index - kNumParams) % kChamberParams;
  return std::string("actuation.") + kChamberKeys[j] + "[" + std::to_string(k + 1) + "]";
}

const char* DynamicParamUnit(int index) {
  if (index < kNumParams) return ParamUnit(index);
  return kChamberUnits[(index - kNumParams) % kChamberParams];
}

std::array<double, kNumDynamicParams> DynamicParamVector(const arm::ArmParams& arm,
                                                         const actuation::ActuationParams& act) {
  std::array<double, kNumDynamicParams> v{};
  const auto g = ParamVector(arm);
  std::copy(g.begin(), g.end(), v.begin());
  for (int k = 0; k < 6; ++k) {
    for (int j = 0; j < kChamberParams; ++j)
      v[kNumParams + k * kChamberParams + j] = Get(act, k, j);
  }
  return v;
}

IdentifyResult Identify(const DynamicLog& log, const arm::ArmParams& start_arm,
                        const actuation::ActuationParams& start_act,
                        const IdentifySettings& settings) {
  if (!log.has_position) {
    throw InputError("the log has no x,y,z columns: the header must be " +
                     std::string(kPlanHeader) + ",x,y,z (and optionally l1..l6)");
  }
  if (auto invalid = start_arm.Validate()) throw InputError("start arm: " + *invalid);
  if (auto invalid = start_act.Validate()) throw InputError("start actuation: " + *invalid);
  Problem p;
  p.rows = static_cast<int>(log.rows.size());
  p.reference = start_arm.initial_length_mm;
  p.lo = start_arm.min_length_mm;
  p.hi = start_arm.max_length_mm;
  for (int k = 0; k < 6; ++k) p.command[k].resize(p.rows);
  // Everything but a rate limit the start does not have: 0 (none) is not a point a fit
  // can move from, so a user who suspects one starts it with --actuation.rate_limit_mm.
  int fitted = 0;
  for (int i = 0; i < kP; ++i) {
    const bool rate = i >= kNumParams && (i - kNumParams) % kChamberParams == kRate;
    p.fitted[i] = !rate || start_act.rate_limit_mm[(i - kNumParams) / kChamberParams] > 0;
    fitted += p.fitted[i];
  }
  if (p.rows < 10 * fitted) {
    throw InputError("too few rows: " + std::to_string(p.rows) + " (a dynamic fit needs at least " +
                     std::to_string(10 * fitted) +
                     "; `softarm calibrate --dynamic --plan` plans them)");
  }
  for (int t = 0; t < p.rows; ++t) {
    const DynamicRow& r = log.rows[t];
    for (int k = 0; k < 6; ++k) p.command[k][t] = r.command[k];
    p.position.push_back(r.position);
    if (log.has_lengths) p.lengths.push_back(r.lengths);
    p.line.push_back(r.line);
  }
  IdentifyResult result;
  result.fitted = p.fitted;
  result.fitted_count = fitted;
  p.first = FirstKnownRow(p);
  result.first_fitted_row = p.first;
  if (p.first == 0) {
    result.warnings.push_back(
        "the log does not start with a return to a known state (every chamber to its lowest "
        "command): fitted from the first row, as if the arm rested at its first command with "
        "the hysteresis centred");
  }

  // 1. Geometry from the hold points: the static calibration, on the tip averaged over the
  // second half of each hold (the lag has settled by then).
  std::vector<Measurement> holds;
  {
    int run_start = p.first;
    for (int t = p.first + 1; t <= p.rows; ++t) {
      const bool same = t < p.rows && log.rows[t].command == log.rows[t - 1].command;
      if (same) continue;
      const int length = t - run_start;
      if (length >= kHoldSteps) {
        Measurement m;
        m.lengths = log.rows[t - 1].command;
        m.position.setZero();
        const int from = run_start + length / 2;
        for (int i = from; i < t; ++i) m.position += log.rows[i].position;
        m.position /= (t - from);
        m.line = log.rows[t - 1].line;
        holds.push_back(m);
      }
      run_start = t;
    }
  }
  result.holds = static_cast<int>(holds.size());
  if (holds.size() < static_cast<size_t>(kNumParams)) {
    throw InputError("the log has " + std::to_string(holds.size()) +
                     " hold points (commands held " + std::to_string(kHoldSteps) +
                     " steps); the geometry needs at least " + std::to_string(kNumParams) +
                     " (`softarm calibrate --dynamic --plan` plans them)");
  }
  FitSettings fs;
  fs.max_iterations = settings.max_iterations;
  Model m;
  m.arm = Fit(holds, start_arm, fs).arm;
  m.act = start_act;

  // 2. Dead time, lag and hysteresis from a coarse grid shared by the chambers (the
  // Jacobian of a lag vanishes at tau = 0, and a start inside the basin saves iterations);
  // every fourth row is enough to rank the grid.
  bool dynamics_given = false;
  for (int k = 0; k < 6; ++k) {
    dynamics_given = dynamics_given || start_act.dead_time_steps[k] != 0 ||
                     start_act.lag_steps[k] != 0 || start_act.hysteresis_mm[k] != 0;
  }
  if (!dynamics_given) {
    double best = std::numeric_limits<double>::infinity();
    Model trial = m;
    actuation::ActuationParams chosen = m.act;
    for (double dead : {0.0, 1.0, 2.0, 3.0, 4.0, 6.0}) {
      for (double lag : {0.5, 1.0, 2.0, 3.0, 4.0, 6.0, 8.0, 12.0, 20.0}) {
        trial.act.dead_time_steps = actuation::Uniform(dead);
        trial.act.lag_steps = actuation::Uniform(lag);
        const double c = Cost(p, trial, 4);
        if (c < best) {
          best = c;
          chosen = trial.act;
        }
      }
    }
    trial.act = chosen;
    for (double width : {0.25, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0}) {
      trial.act.hysteresis_mm = actuation::Uniform(width);
      const double c = Cost(p, trial, 4);
      if (c < best) {
        best = c;
        chosen = trial.act;
      }
    }
    m.act = chosen;
  }
  result.initial = DynamicParamVector(m.arm, m.act);

  // 3. Everything together.
  Linearisation lin = Linearise(p, m);
  double lambda = 1e-3;
  int iterations = 0;
  bool converged = false;
  while (iterations < settings.max_iterations) {
    ++iterations;
    ParamVec diag = lin.a.diagonal();
    const double floor = std::max(diag.maxCoeff(), 1.0) * 1e-12;
    for (int i = 0; i < kP; ++i) diag[i] = std::max(diag[i], floor);
    bool accepted = false;
    while (lambda < 1e12) {
      Normal damped = lin.a;
      damped.diagonal() += lambda * diag;
      const ParamVec delta = damped.ldlt().solve(lin.g);
      if (!delta.allFinite()) {
        lambda *= 10;
        continue;
      }
      const Model next = Apply(p, m, delta);
      if (!Usable(p, next)) {
        lambda *= 10;
        continue;
      }
      const double cost = Cost(p, next);
      if (cost < lin.cost) {
        const double gain = lin.cost - cost;
        m = next;
        lin = Linearise(p, m);
        lambda = std::max(lambda / 10, 1e-12);
        accepted = true;
        if (gain <= settings.relative_tolerance * std::max(cost, 1e-300) ||
            delta.cwiseAbs().maxCoeff() < 1e-9) {
          converged = true;
        }
        break;
      }
      lambda *= 10;
    }
    if (!accepted) converged = true;  // no step lowers the cost: a minimum
    if (converged) break;
  }
  const int n = lin.residuals;
  if (!converged || !std::isfinite(lin.cost)) {
    throw InputError("the dynamic fit did not converge in " +
                     std::to_string(settings.max_iterations) + " iterations (residual RMS " +
                     Fixed(std::sqrt(lin.cost / std::max(n, 1)), 3) +
                     " mm per coordinate): are x,y,z the tip of this arm, in mm, after each step?");
  }

  result.arm = m.arm;
  result.actuation = m.act;
  result.value = DynamicParamVector(m.arm, m.act);
  result.iterations = iterations;
  {
    std::array<std::vector<double>, 6> a;
    for (int k = 0; k < 6; ++k) RunChamber(p, m.act, k, a[k]);
    const arm::PccModel model(m.arm);
    Residuals& r = result.residuals;
    double sum2 = 0, length2 = 0;
    arm::Lengths l;
    for (int t = p.first; t < p.rows; ++t) {
      for (int k = 0; k < 6; ++k) l[k] = a[k][t];
      const double e = (p.position[t] - model.Tip(l)).norm();
      r.per_measurement_mm.push_back(e);
      sum2 += e * e;
      r.mean_mm += e;
      if (e >= r.worst_mm) {
        r.worst_mm = e;
        r.worst_line = p.line[t];
      }
      if (!p.lengths.empty()) {
        for (int k = 0; k < 6; ++k) {
          const double d = p.lengths[t][k] - l[k] - m.arm.length_offset_mm[k];
          length2 += d * d;
        }
      }
    }
    const double rows = static_cast<double>(p.rows - p.first);
    r.rms_mm = std::sqrt(sum2 / rows);
    r.mean_mm /= rows;
    if (!p.lengths.empty()) result.length_rms_mm = std::sqrt(length2 / (6 * rows));
  }
  result.sigma_mm = std::sqrt(lin.cost / (n - fitted));

  // Identifiability and covariance on the column-scaled Jacobian of the fitted
  // parameters, as Fit() does.
  std::vector<int> index;
  for (int i = 0; i < kP; ++i) {
    if (p.fitted[i]) index.push_back(i);
  }
  const int q = fitted;
  Eigen::VectorXd scale(q);
  Eigen::MatrixXd scaled(q, q);
  for (int a = 0; a < q; ++a) {
    scale[a] = std::sqrt(lin.a(index[a], index[a]));
    if (!(scale[a] > 0)) scale[a] = 1;
  }
  for (int a = 0; a < q; ++a) {
    for (int b = 0; b < q; ++b) scaled(a, b) = lin.a(index[a], index[b]) / (scale[a] * scale[b]);
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(scaled);
  const Eigen::VectorXd sv = eig.eigenvalues().reverse().cwiseMax(0.0).cwiseSqrt();
  const Eigen::MatrixXd v = eig.eigenvectors().rowwise().reverse();
  const double smax = sv[0];
  result.rank = 0;
  for (int k = 0; k < q; ++k) result.rank += sv[k] > smax * 1e-6;
  result.condition = sv[q - 1] > 0 ? smax / sv[q - 1] : std::numeric_limits<double>::infinity();
  Eigen::VectorXd variance = Eigen::VectorXd::Zero(q);
  std::vector<bool> unidentified(q, false);
  for (int k = 0; k < q; ++k) {
    const bool degenerate = !(sv[k] > smax * 1e-6);
    if (!degenerate) variance += (v.col(k).array().square() / (sv[k] * sv[k])).matrix();
    const double cond = degenerate ? std::numeric_limits<double>::infinity() : smax / sv[k];
    if (cond > settings.condition_limit) {
      Eigen::Index dominant;
      v.col(k).cwiseAbs().maxCoeff(&dominant);
      std::string others;
      for (int i = 0; i < q; ++i) {
        if (i != dominant && std::abs(v(i, k)) > 0.3) {
          others += (others.empty() ? "" : ", ") + DynamicParamName(index[i]);
        }
        if (degenerate && std::abs(v(i, k)) > 1e-3) unidentified[i] = true;
      }
      const int which = index[dominant];
      const bool rate = which >= kNumParams && (which - kNumParams) % kChamberParams == kRate;
      if (rate && lin.a(which, which) == 0) {
        // A rate limit that never binds: say that, not that the plan is poor.
        result.warnings.push_back(
            DynamicParamName(which) + " = " +
            config::FormatDouble(Get(m.act, (which - kNumParams) / kChamberParams, kRate)) +
            " never binds in this log (no derivative), so it stays at "
            "its start: drop it unless the arm has one, or start it lower");
        continue;
      }
      result.warnings.push_back(
          std::string(degenerate ? "not identifiable" : "poorly identified") + ": " +
          DynamicParamName(which) + " (condition " +
          (degenerate ? std::string("infinite") : Fixed(cond, 0)) +
          (others.empty() ? "" : "; trades off against " + others) +
          "): the log does not tell it apart; plan with `softarm calibrate --dynamic --plan`");
    }
  }
  for (int a = 0; a < q; ++a) {
    result.standard_error[index[a]] = unidentified[a]
                                          ? std::numeric_limits<double>::infinity()
                                          : result.sigma_mm * std::sqrt(variance[a]) / scale[a];
  }
  for (int k = 0; k < 6; ++k) {
    for (int j = 0; j < kChamberParams; ++j) {
      const double x = Get(m.act, k, j);
      if (p.fitted[kNumParams + k * kChamberParams + j] && (x == kLower[j] || x == kUpper[j])) {
        result.warnings.push_back(DynamicParamName(kNumParams + k * kChamberParams + j) + " = " +
                                  config::FormatDouble(x) +
                                  " is at its bound: its standard error means little there");
      }
    }
  }
  std::string unfitted;
  for (int k = 0; k < 6; ++k) {
    if (!p.fitted[kNumParams + k * kChamberParams + kRate]) {
      unfitted += (unfitted.empty() ? "" : ",") + std::to_string(k + 1);
    }
  }
  if (!unfitted.empty()) {
    result.warnings.push_back(
        "actuation.rate_limit_mm is not fitted for chambers " + unfitted +
        " (the start has none there; to fit one, start it below what the step inputs demand, "
        "e.g. --actuation.rate_limit_mm 1: a limit that never binds has no derivative)");
  }
  const auto [after_steps, elsewhere] = StepResponseResiduals(p, result.residuals);
  if (after_steps > 2 * elsewhere && after_steps > 3 * result.sigma_mm) {
    result.warnings.push_back(
        "the tip residual just after the step inputs is " + Fixed(after_steps, 3) +
        " mm RMS against " + Fixed(elsewhere, 3) +
        " mm elsewhere: the model misses the step response (a rate limit? rerun with "
        "--actuation.rate_limit_mm 1)");
  }
  return result;
}

std::string DynamicConfigText(const arm::ArmParams& arm, const actuation::ActuationParams& act,
                              const std::string& comment) {
  std::string out = ArmConfigText(arm, comment);
  actuation::ActuationParams written = act;
  if (!act.IsIdeal() && act.max_command_step_mm == 0) {
    written.max_command_step_mm = kFittedCommandStepMm;
  }
  const auto keys = actuation::ActuationParamsKeys();
  const actuation::ActuationParams defaults;
  for (const auto& key : keys.keys()) {
    const std::string value = key.get(written);
    if (value != key.get(defaults)) out += "actuation." + key.name + " = " + value + "\n";
  }
  return out;
}

}  // namespace softarm::calib
