#include "libs/calib/calibration.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <unsupported/Eigen/AutoDiff>

#include "libs/arm/pcc_kernel.h"
#include "libs/calib/csv_fields.h"
#include "libs/config/keys.h"

namespace softarm::calib {
namespace {

constexpr double kDeg = M_PI / 180.0;
// Parameters of the arm itself (d1, d2, connector, six offsets), differentiated by AD.
constexpr int kArmParams = 9;
// More rows than this is not a calibration set but a mistake (or an attack on memory).
constexpr size_t kMaxMeasurements = 100000;

const char* const kColumns[9] = {"l1", "l2", "l3", "l4", "l5", "l6", "x", "y", "z"};

using internal::SplitFields;
using internal::Trim;

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

Eigen::Matrix3d RotationFromVectorDeg(const Eigen::Vector3d& w_deg) {
  const Eigen::Vector3d w = w_deg * kDeg;
  if (w.norm() == 0) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
}

Eigen::Vector3d VectorDegFromRotation(const Eigen::Matrix3d& r) {
  const Eigen::AngleAxisd aa(r);
  return aa.axis() * aa.angle() / kDeg;
}

// The fitting state: arm parameters, base translation and base rotation matrix.
struct State {
  std::array<double, kArmParams> arm{};
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
};

arm::ArmParams ToArm(arm::ArmParams base, const State& s) {
  base.chamber_radius_mm = s.arm[0];
  base.chamber_radius2_mm = s.arm[1];
  base.connector_mm = s.arm[2];
  for (int i = 0; i < 6; ++i) base.length_offset_mm[i] = s.arm[3 + i];
  for (int i = 0; i < 3; ++i) base.base_position_mm[i] = s.t[i];
  const Eigen::Vector3d w = VectorDegFromRotation(s.r);
  for (int i = 0; i < 3; ++i) base.base_rotation_deg[i] = w[i];
  return base;
}

State FromArm(const arm::ArmParams& a) {
  State s;
  s.arm[0] = a.SegmentRadius(0);
  s.arm[1] = a.SegmentRadius(1);
  s.arm[2] = a.connector_mm;
  for (int i = 0; i < 6; ++i) s.arm[3 + i] = a.length_offset_mm[i];
  s.t = Eigen::Vector3d(a.base_position_mm[0], a.base_position_mm[1], a.base_position_mm[2]);
  s.r = RotationFromVectorDeg(
      Eigen::Vector3d(a.base_rotation_deg[0], a.base_rotation_deg[1], a.base_rotation_deg[2]));
  return s;
}

// Tip (tracker frame) and its Jacobian w.r.t. the 15 parameters; the rotation columns
// are for a small rotation (degrees) applied in the tracker frame: R <- Exp(w) R.
void TipAndJacobian(const State& s, const arm::Lengths& l, Eigen::Vector3d* tip,
                    Eigen::Matrix<double, 3, kNumParams>* jac) {
  using Dual = Eigen::AutoDiffScalar<Eigen::Matrix<double, kArmParams, 1>>;
  Dual p[kArmParams];
  for (int i = 0; i < kArmParams; ++i) p[i] = Dual(s.arm[i], kArmParams, i);
  Dual actual[6];
  for (int i = 0; i < 6; ++i) actual[i] = Dual(l[i]) + p[3 + i];
  Dual q[3];
  arm::kernel::Tip(actual, p[0], p[1], p[2], q);
  Eigen::Vector3d qv;
  Eigen::Matrix<double, 3, kArmParams> dq;
  for (int r = 0; r < 3; ++r) {
    qv[r] = q[r].value();
    dq.row(r) = q[r].derivatives().transpose();
  }
  const Eigen::Vector3d rq = s.r * qv;
  *tip = rq + s.t;
  if (jac != nullptr) {
    jac->leftCols<kArmParams>() = s.r * dq;
    jac->block<3, 3>(0, kArmParams) = Eigen::Matrix3d::Identity();
    jac->rightCols<3>() = -Skew(rq) * kDeg;
  }
}

// Applies a parameter step; the rotation part is a small rotation in degrees.
State Step(const State& s, const Eigen::Matrix<double, kNumParams, 1>& delta) {
  State out = s;
  for (int i = 0; i < kArmParams; ++i) out.arm[i] += delta[i];
  out.t += delta.segment<3>(kArmParams);
  out.r = RotationFromVectorDeg(delta.tail<3>()) * s.r;
  return out;
}

using Normal = Eigen::Matrix<double, kNumParams, kNumParams>;
using ParamVec = Eigen::Matrix<double, kNumParams, 1>;

// The normal equations at a state, accumulated per measurement in fixed-size blocks (no
// dynamic-size GEMM): a = J^T J and g = J^T r, with r = measured - model.
struct Linearisation {
  Normal a = Normal::Zero();
  ParamVec g = ParamVec::Zero();
  double cost = 0;  // |r|^2
};

Linearisation Linearise(const State& s, const std::vector<Measurement>& m, bool with_jacobian) {
  Linearisation lin;
  Eigen::Vector3d tip;
  Eigen::Matrix<double, 3, kNumParams> j;
  for (const Measurement& x : m) {
    TipAndJacobian(s, x.lengths, &tip, with_jacobian ? &j : nullptr);
    const Eigen::Vector3d r = x.position - tip;
    lin.cost += r.squaredNorm();
    if (with_jacobian) {
      lin.a.noalias() += j.transpose() * j;
      lin.g.noalias() += j.transpose() * r;
    }
  }
  return lin;
}

bool Usable(const arm::ArmParams& start, const State& s) {
  return std::all_of(s.arm.begin(), s.arm.end(), [](double v) { return std::isfinite(v); }) &&
         s.t.allFinite() && s.r.allFinite() && !ToArm(start, s).Validate();
}

// Column norms of J, from the diagonal of J^T J (the scaling that makes the Jacobian's
// conditioning unit-free).
ParamVec ColumnScale(const Normal& a) {
  ParamVec scale = a.diagonal().cwiseSqrt();
  for (int i = 0; i < kNumParams; ++i) {
    if (!(scale[i] > 0)) scale[i] = 1;
  }
  return scale;
}

std::string Fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", digits, v);
  return buf;
}

}  // namespace

std::string ParamName(int index) {
  static const char* const kAxis[3] = {"x", "y", "z"};
  if (index == 0) return "arm.chamber_radius_mm";
  if (index == 1) return "arm.chamber_radius2_mm";
  if (index == 2) return "arm.connector_mm";
  if (index < 9) return "arm.length_offset_mm[" + std::to_string(index - 2) + "]";
  if (index < 12) return std::string("arm.base_position_mm[") + kAxis[index - 9] + "]";
  return std::string("arm.base_rotation_deg[") + kAxis[index - 12] + "]";
}

const char* ParamUnit(int index) { return index >= 12 ? "deg" : "mm"; }

namespace {

// Rows of `columns` (9: measurements, 6: poses only) fields; see ParseMeasurements().
std::vector<Measurement> ParseRows(const std::string& text, const std::string& source,
                                   const arm::ArmParams& bounds, size_t columns) {
  std::string expected_header;
  for (size_t c = 0; c < columns; ++c) {
    if (c > 0) expected_header.push_back(',');
    expected_header.append(kColumns[c]);
  }
  std::vector<Measurement> out;
  std::map<std::array<double, 6>, int> seen;
  bool header = false;
  int line_no = 0;
  size_t pos = 0;
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    const std::string line = Trim(std::string_view(text).substr(pos, end - pos));
    pos = end + 1;
    ++line_no;
    const std::string where = source + ":" + std::to_string(line_no) + ": ";
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string> fields = SplitFields(line);
    if (!header) {
      std::string joined;
      for (size_t i = 0; i < fields.size(); ++i) {
        if (i > 0) joined.push_back(',');
        joined.append(fields[i]);
      }
      if (joined != expected_header) {
        throw InputError(where + "header must be '" + expected_header + "', got '" + line + "'");
      }
      header = true;
      continue;
    }
    if (fields.size() != columns) {
      throw InputError(where + "expected " + std::to_string(columns) + " fields, got " +
                       std::to_string(fields.size()) +
                       (fields.size() < columns
                            ? " (column " + std::string(kColumns[fields.size()]) + " missing)"
                            : ""));
    }
    if (out.size() >= kMaxMeasurements) {
      throw InputError(where + "more than " + std::to_string(kMaxMeasurements) + " measurements");
    }
    Measurement m;
    m.line = line_no;
    double v[9] = {};
    for (size_t c = 0; c < columns; ++c) {
      try {
        v[c] = config::ParseFinite(fields[c], 1e9);
      } catch (const std::invalid_argument& e) {
        throw InputError(where + "column " + kColumns[c] + ": " + e.what());
      }
    }
    for (int c = 0; c < 6; ++c) {
      if (v[c] < bounds.min_length_mm || v[c] > bounds.max_length_mm) {
        throw InputError(where + "column " + kColumns[c] + ": length " + fields[c] +
                         " mm is outside the chamber bounds [" +
                         config::FormatDouble(bounds.min_length_mm) + ", " +
                         config::FormatDouble(bounds.max_length_mm) + "] mm");
      }
      m.lengths[c] = v[c];
    }
    m.position = Eigen::Vector3d(v[6], v[7], v[8]);
    std::array<double, 6> key;
    std::copy(v, v + 6, key.begin());
    const auto [it, fresh] = seen.emplace(key, line_no);
    if (!fresh) {
      throw InputError(where + "columns l1..l6: the same pose as line " +
                       std::to_string(it->second) + " (each pose once; average repeats first)");
    }
    out.push_back(m);
  }
  if (!header) throw InputError(source + ": empty (expected the header " + expected_header + ")");
  return out;
}

}  // namespace

std::vector<Measurement> ParseMeasurements(const std::string& text, const std::string& source,
                                           const arm::ArmParams& bounds) {
  return ParseRows(text, source, bounds, 9);
}

std::vector<arm::Lengths> ParsePoses(const std::string& text, const std::string& source,
                                     const arm::ArmParams& bounds) {
  std::vector<arm::Lengths> out;
  for (const Measurement& m : ParseRows(text, source, bounds, 6)) out.push_back(m.lengths);
  return out;
}

std::vector<Measurement> Simulate(const arm::ArmParams& plant,
                                  const std::vector<arm::Lengths>& poses, double noise_rms_mm,
                                  std::uint64_t seed) {
  const arm::PccModel model(plant);
  std::uint64_t state = seed;
  const auto uniform = [&state] {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    z ^= z >> 31;
    return (static_cast<double>(z >> 11) + 0.5) * 0x1.0p-53;
  };
  // Box-Muller; sigma per coordinate so that the 3-D RMS is noise_rms_mm.
  const double sigma = noise_rms_mm / std::sqrt(3.0);
  const auto gauss = [&] {
    return sigma * std::sqrt(-2.0 * std::log(uniform())) * std::cos(2.0 * M_PI * uniform());
  };
  std::vector<Measurement> out;
  int line = 2;
  for (const arm::Lengths& l : poses) {
    Measurement m;
    m.lengths = l;
    m.position = model.Tip(l);
    for (int k = 0; k < 3; ++k) m.position[k] += gauss();
    m.line = line++;
    out.push_back(m);
  }
  return out;
}

std::vector<arm::Lengths> RandomPoses(const arm::ArmParams& bounds, int n, std::uint64_t seed) {
  std::uint64_t state = seed ^ 0x5DEECE66DULL;
  const auto uniform = [&state] {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    z ^= z >> 31;
    return static_cast<double>(z >> 11) * 0x1.0p-53;
  };
  std::vector<arm::Lengths> out(n);
  for (auto& l : out) {
    for (int i = 0; i < 6; ++i) {
      const double v =
          bounds.min_length_mm + (bounds.max_length_mm - bounds.min_length_mm) * uniform();
      l[i] = std::clamp(std::round(v * 100) / 100, bounds.min_length_mm, bounds.max_length_mm);
    }
  }
  return out;
}

std::string FormatMeasurements(const std::vector<Measurement>& measurements) {
  std::string out = std::string(kMeasurementHeader) + "\n";
  char buf[256];
  for (const Measurement& m : measurements) {
    std::snprintf(buf, sizeof(buf), "%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f\n", m.lengths[0],
                  m.lengths[1], m.lengths[2], m.lengths[3], m.lengths[4], m.lengths[5],
                  m.position.x(), m.position.y(), m.position.z());
    out += buf;
  }
  return out;
}

std::array<double, kNumParams> ParamVector(const arm::ArmParams& a) {
  std::array<double, kNumParams> v{};
  v[0] = a.SegmentRadius(0);
  v[1] = a.SegmentRadius(1);
  v[2] = a.connector_mm;
  for (int i = 0; i < 6; ++i) v[3 + i] = a.length_offset_mm[i];
  for (int i = 0; i < 3; ++i) v[9 + i] = a.base_position_mm[i];
  for (int i = 0; i < 3; ++i) v[12 + i] = a.base_rotation_deg[i];
  return v;
}

arm::ArmParams WithParams(arm::ArmParams a, const std::array<double, kNumParams>& v) {
  a.chamber_radius_mm = v[0];
  a.chamber_radius2_mm = v[1];
  a.connector_mm = v[2];
  for (int i = 0; i < 6; ++i) a.length_offset_mm[i] = v[3 + i];
  for (int i = 0; i < 3; ++i) a.base_position_mm[i] = v[9 + i];
  for (int i = 0; i < 3; ++i) a.base_rotation_deg[i] = v[12 + i];
  return a;
}

Eigen::Matrix<double, 3, kNumParams> ParamJacobian(const arm::ArmParams& a,
                                                   const arm::Lengths& lengths) {
  Eigen::Vector3d tip;
  Eigen::Matrix<double, 3, kNumParams> j;
  TipAndJacobian(FromArm(a), lengths, &tip, &j);
  return j;
}

Residuals CheckModel(const arm::PccModel& model, const std::vector<Measurement>& measurements) {
  Residuals r;
  double sum2 = 0;
  for (const Measurement& m : measurements) {
    const double e = (m.position - model.Tip(m.lengths)).norm();
    r.per_measurement_mm.push_back(e);
    sum2 += e * e;
    r.mean_mm += e;
    if (e >= r.worst_mm) {
      r.worst_mm = e;
      r.worst_line = m.line;
    }
  }
  if (!measurements.empty()) {
    r.rms_mm = std::sqrt(sum2 / measurements.size());
    r.mean_mm /= measurements.size();
  }
  return r;
}

FitResult Fit(const std::vector<Measurement>& m, const arm::ArmParams& start,
              const FitSettings& settings) {
  if (m.size() < static_cast<size_t>(kNumParams)) {
    throw InputError("too few measurements: " + std::to_string(m.size()) + " rows for " +
                     std::to_string(kNumParams) + " parameters (need at least " +
                     std::to_string(kNumParams) + "; `softarm calibrate --plan 30` plans them)");
  }
  if (auto invalid = start.Validate()) throw InputError("start arm: " + *invalid);
  State s = FromArm(start);
  {
    // Rigid alignment of the start model to the measurements: the tracker's frame may sit
    // anywhere; LM then only refines it.
    State unplaced;
    unplaced.arm = s.arm;
    const arm::PccModel model(ToArm(start, unplaced));
    Eigen::Matrix3Xd src(3, m.size());
    Eigen::Matrix3Xd dst(3, m.size());
    for (size_t i = 0; i < m.size(); ++i) {
      src.col(i) = model.Tip(m[i].lengths);
      dst.col(i) = m[i].position;
    }
    const Eigen::Matrix4d t = Eigen::umeyama(src, dst, false);
    State aligned = s;
    aligned.r = t.topLeftCorner<3, 3>();
    aligned.t = t.topRightCorner<3, 1>();
    if (Usable(start, aligned) && Linearise(aligned, m, false).cost < Linearise(s, m, false).cost) {
      s = aligned;
    }
  }

  Linearisation lin = Linearise(s, m, true);
  double lambda = 1e-3;
  int iterations = 0;
  bool converged = false;
  while (iterations < settings.max_iterations) {
    ++iterations;
    const Normal& a = lin.a;
    const ParamVec& g = lin.g;
    ParamVec diag = a.diagonal();
    const double floor = std::max(diag.maxCoeff(), 1.0) * 1e-12;
    for (int i = 0; i < kNumParams; ++i) diag[i] = std::max(diag[i], floor);
    bool accepted = false;
    while (lambda < 1e12) {
      Normal damped = a;
      damped.diagonal() += lambda * diag;
      const ParamVec delta = damped.ldlt().solve(g);
      const State next = Step(s, delta);
      if (!delta.allFinite() || !Usable(start, next)) {
        lambda *= 10;
        continue;
      }
      const Linearisation trial = Linearise(next, m, false);
      if (trial.cost < lin.cost) {
        const double gain = lin.cost - trial.cost;
        s = next;
        lin = Linearise(s, m, true);
        lambda = std::max(lambda / 10, 1e-12);
        accepted = true;
        if (gain <= settings.relative_tolerance * std::max(trial.cost, 1e-300) ||
            delta.cwiseAbs().maxCoeff() < 1e-9) {
          converged = true;
        }
        break;
      }
      lambda *= 10;
    }
    // No step lowers the cost any more: a minimum to the precision of the arithmetic.
    if (!accepted) converged = true;
    if (converged) break;
  }
  if (!converged || !std::isfinite(lin.cost)) {
    throw InputError("the fit did not converge in " + std::to_string(settings.max_iterations) +
                     " iterations (residual RMS " +
                     Fixed(std::sqrt(lin.cost / static_cast<double>(m.size())), 3) +
                     " mm): are the x,y,z columns the tip of this arm, in mm?");
  }

  FitResult result;
  result.arm = ToArm(start, s);
  result.value = ParamVector(result.arm);
  result.iterations = iterations;
  result.residuals = CheckModel(arm::PccModel(result.arm), m);
  const int dof = 3 * static_cast<int>(m.size()) - kNumParams;
  result.sigma_mm = std::sqrt(lin.cost / dof);

  // Identifiability on the column-scaled Jacobian (unit-free), and the covariance: the
  // singular values of J S^-1 are the square roots of the eigenvalues of S^-1 J^T J S^-1.
  const ParamVec scale = ColumnScale(lin.a);
  const Normal scaled =
      scale.cwiseInverse().asDiagonal() * lin.a * scale.cwiseInverse().asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Normal> eig(scaled);
  // Descending, as singular values usually are.
  const ParamVec sv = eig.eigenvalues().reverse().cwiseMax(0.0).cwiseSqrt();
  const Normal v = eig.eigenvectors().rowwise().reverse();
  const double smax = sv[0];
  result.rank = 0;
  for (int k = 0; k < sv.size(); ++k) result.rank += sv[k] > smax * 1e-6;
  result.condition =
      sv[sv.size() - 1] > 0 ? smax / sv[sv.size() - 1] : std::numeric_limits<double>::infinity();
  ParamVec variance = ParamVec::Zero();
  std::vector<bool> unidentified(kNumParams, false);
  for (int k = 0; k < sv.size(); ++k) {
    const bool degenerate = !(sv[k] > smax * 1e-6);
    if (!degenerate) variance += (v.col(k).array().square() / (sv[k] * sv[k])).matrix();
    const double cond = degenerate ? std::numeric_limits<double>::infinity() : smax / sv[k];
    if (cond > settings.condition_limit) {
      Eigen::Index dominant;
      v.col(k).cwiseAbs().maxCoeff(&dominant);
      std::string others;
      for (int i = 0; i < kNumParams; ++i) {
        if (i != dominant && std::abs(v(i, k)) > 0.3)
          others += (others.empty() ? "" : ", ") + ParamName(i);
        if (degenerate && std::abs(v(i, k)) > 1e-3) unidentified[i] = true;
      }
      result.warnings.push_back(
          std::string(degenerate ? "not identifiable" : "poorly identified") + ": " +
          ParamName(static_cast<int>(dominant)) + " (condition " +
          (degenerate ? std::string("infinite") : Fixed(cond, 0)) +
          (others.empty() ? "" : "; trades off against " + others) +
          "): the poses do not tell it apart; plan poses with `softarm calibrate --plan`");
    }
  }
  for (int i = 0; i < kNumParams; ++i) {
    result.standard_error[i] = unidentified[i]
                                   ? std::numeric_limits<double>::infinity()
                                   : result.sigma_mm * std::sqrt(variance[i]) / scale[i];
  }
  return result;
}

Plan PlanPoses(const arm::ArmParams& a, const PlanSettings& settings, double noise_rms_mm) {
  if (settings.poses < kNumParams) {
    throw InputError("--plan: need at least " + std::to_string(kNumParams) + " poses for the " +
                     std::to_string(kNumParams) + " parameters, got " +
                     std::to_string(settings.poses));
  }
  if (settings.candidates < settings.poses) {
    throw InputError("--candidates must be at least the number of poses");
  }
  if (auto invalid = a.Validate()) throw InputError(*invalid);
  // SplitMix64: portable, so a seed plans the same poses everywhere.
  std::uint64_t state = settings.seed;
  const auto uniform = [&state] {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    z ^= z >> 31;
    return static_cast<double>(z >> 11) * 0x1.0p-53;
  };
  const int n = settings.candidates;
  std::vector<arm::Lengths> candidates(n);
  std::vector<Eigen::Matrix<double, 3, kNumParams>> jac(n);
  Eigen::Matrix<double, kNumParams, 1> scale = Eigen::Matrix<double, kNumParams, 1>::Zero();
  for (int c = 0; c < n; ++c) {
    for (int i = 0; i < 6; ++i) {
      // Commanded lengths to 0.01 mm, what a user can type and an actuator resolve.
      const double l = a.min_length_mm + (a.max_length_mm - a.min_length_mm) * uniform();
      candidates[c][i] = std::clamp(std::round(l * 100) / 100, a.min_length_mm, a.max_length_mm);
    }
    jac[c] = ParamJacobian(a, candidates[c]);
    scale += jac[c].colwise().squaredNorm().transpose();
  }
  scale = (scale / n).cwiseSqrt();
  for (int i = 0; i < kNumParams; ++i) {
    if (!(scale[i] > 0)) scale[i] = 1;
  }
  for (auto& j : jac) j = j * scale.cwiseInverse().asDiagonal();

  Plan plan;
  using Info = Eigen::Matrix<double, kNumParams, kNumParams>;
  // A small prior keeps the first picks (fewer than the parameters) well defined.
  Info info = Info::Identity() * 1e-6;
  std::vector<bool> used(n, false);
  for (int p = 0; p < settings.poses; ++p) {
    const Info inv = info.inverse();
    double best = -std::numeric_limits<double>::infinity();
    int best_c = -1;
    for (int c = 0; c < n; ++c) {
      if (used[c]) continue;
      // det(A + J^T J) = det(A) det(I + J A^-1 J^T): only the 3x3 factor differs.
      const Eigen::Matrix3d m = Eigen::Matrix3d::Identity() + jac[c] * inv * jac[c].transpose();
      const double gain = std::log(m.determinant());
      if (gain > best) {
        best = gain;
        best_c = c;
      }
    }
    used[best_c] = true;
    info += jac[best_c].transpose() * jac[best_c];
    plan.poses.push_back(candidates[best_c]);
  }
  const Eigen::LLT<Info> llt(info);
  plan.log_det = 2 * llt.matrixL().toDenseMatrix().diagonal().array().log().sum();
  const Info cov = info.inverse();
  for (int i = 0; i < kNumParams; ++i) {
    plan.expected_standard_error[i] =
        noise_rms_mm / std::sqrt(3.0) * std::sqrt(cov(i, i)) / scale[i];
  }
  return plan;
}

std::string FormatPlan(const Plan& plan) {
  std::string out = "l1,l2,l3,l4,l5,l6\n";
  char buf[160];
  for (const arm::Lengths& l : plan.poses) {
    std::snprintf(buf, sizeof(buf), "%.2f,%.2f,%.2f,%.2f,%.2f,%.2f\n", l[0], l[1], l[2], l[3], l[4],
                  l[5]);
    out += buf;
  }
  return out;
}

std::string ArmConfigText(const arm::ArmParams& a, const std::string& comment) {
  std::string out;
  size_t pos = 0;
  while (pos < comment.size()) {
    size_t end = comment.find('\n', pos);
    if (end == std::string::npos) end = comment.size();
    out += "# " + comment.substr(pos, end - pos) + "\n";
    pos = end + 1;
  }
  const auto keys = arm::ArmParamsKeys();
  for (const auto& key : keys.keys()) {
    out += "arm." + key.name + " = " + key.get(a) + "\n";
  }
  return out;
}

}  // namespace softarm::calib
