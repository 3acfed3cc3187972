// Calibration of the arm model to a physical arm: fits ArmParams to measured tip
// positions, plans poses that identify the parameters, and scores a model on held-out
// measurements (`softarm calibrate`; see docs/calibration.md).
//
// The fitted parameters (kNumParams): the chamber distance d of each segment, the
// connector, one length offset per chamber (actual = commanded + offset) and the pose of
// the arm's base in the tracker frame (translation, rotation). Measurements pair the
// *commanded* chamber lengths with the tip position the user's tracker reported.
//
// Contract
// - ParseMeasurements() accepts a CSV `l1,l2,l3,l4,l5,l6,x,y,z` (mm; blank lines and
//   `#` comments skipped) and throws InputError naming the line and column of the first
//   problem: wrong header, a missing or extra field, a non-numeric or non-finite value, a
//   length outside the arm's bounds, a pose (six lengths) given twice.
// - Fit() is Levenberg-Marquardt on the exact Jacobian: forward-mode automatic
//   differentiation of libs/arm's kernel with respect to d, connector and offsets, and
//   the closed form for the base pose. It throws InputError when there are fewer
//   measurements than parameters, or when the fit does not converge. It never writes files.
// - PlanPoses() is greedy D-optimal design over random candidates within the bounds,
//   deterministic for a seed. CheckModel() only evaluates.
// - Everything is single-threaded, pure and allocation-bounded by the input size.
#ifndef SOFTARM_LIBS_CALIB_CALIBRATION_H_
#define SOFTARM_LIBS_CALIB_CALIBRATION_H_

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "libs/arm/pcc_model.h"

namespace softarm::calib {

// d1, d2, connector, offsets 1..6, base x y z (mm), base rotation x y z (degrees).
inline constexpr int kNumParams = 15;

// The config key a parameter is written to, e.g. "arm.length_offset_mm[3]" (1-based).
std::string ParamName(int index);
// "mm" or "deg".
const char* ParamUnit(int index);

// Bad input: the message names the line and column (or the parameter); exit code 2.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Measurement {
  arm::Lengths lengths;      // commanded, mm
  Eigen::Vector3d position;  // measured tip, tracker frame, mm
  int line = 0;              // 1-based line in the CSV (0 when synthetic)
};

inline constexpr const char* kMeasurementHeader = "l1,l2,l3,l4,l5,l6,x,y,z";

// `source` names the input in messages ("poses.csv").
std::vector<Measurement> ParseMeasurements(const std::string& text, const std::string& source,
                                           const arm::ArmParams& bounds);
std::string FormatMeasurements(const std::vector<Measurement>& measurements);
// A poses CSV `l1,l2,l3,l4,l5,l6` (what --plan writes), with the same checks.
std::vector<arm::Lengths> ParsePoses(const std::string& text, const std::string& source,
                                     const arm::ArmParams& bounds);

// Synthetic measurements of a known arm (`calibrate --simulate`, tests, docs): the tip of
// `plant` at each pose plus Gaussian noise of 3-D RMS `noise_rms_mm`; deterministic.
std::vector<Measurement> Simulate(const arm::ArmParams& plant,
                                  const std::vector<arm::Lengths>& poses, double noise_rms_mm,
                                  std::uint64_t seed);
// n poses uniform in the length box (to 0.01 mm), deterministic for a seed.
std::vector<arm::Lengths> RandomPoses(const arm::ArmParams& bounds, int n, std::uint64_t seed);

// The arm's parameters as a vector (rotation as a rotation vector in degrees) and back.
std::array<double, kNumParams> ParamVector(const arm::ArmParams& arm);
arm::ArmParams WithParams(arm::ArmParams arm, const std::array<double, kNumParams>& values);

struct FitSettings {
  int max_iterations = 100;
  // Converged when a step changes the cost by less than this fraction (and the gradient
  // is small), or the step is below 1e-9 mm / deg.
  double relative_tolerance = 1e-12;
  // A parameter is reported as poorly identified when the column-scaled Jacobian's
  // condition number through it exceeds this.
  double condition_limit = 1e4;
};

struct Residuals {
  std::vector<double> per_measurement_mm;  // |measured - model|
  double rms_mm = 0;                       // sqrt(mean |r|^2)
  double mean_mm = 0;
  double worst_mm = 0;
  int worst_line = 0;  // Measurement::line of the worst
};

struct FitResult {
  arm::ArmParams arm;  // the start arm with the fitted parameters
  std::array<double, kNumParams> value{};
  // From sigma^2 (J^T J)^-1 with sigma^2 = SSR / (3n - p); +inf where not identifiable.
  std::array<double, kNumParams> standard_error{};
  Residuals residuals;
  double sigma_mm = 0;  // per-coordinate noise estimate
  int iterations = 0;
  int rank = 0;          // of the column-scaled Jacobian at the solution
  double condition = 0;  // its condition number
  // One line per poorly identified direction, naming its dominant parameter.
  std::vector<std::string> warnings;
};

// Fits from `start` (its bounds and initial length are kept). The base pose starts
// from the rigid alignment of the start model's tips to the measurements, so a tracker
// frame anywhere converges.
FitResult Fit(const std::vector<Measurement>& measurements, const arm::ArmParams& start,
              const FitSettings& settings = FitSettings());

// Residuals of `model` on `measurements`.
Residuals CheckModel(const arm::PccModel& model, const std::vector<Measurement>& measurements);

// d (tip) / d (parameters), 3 x kNumParams, at `arm` for one commanded pose (rotation in
// degrees of a rotation applied in the tracker frame).
Eigen::Matrix<double, 3, kNumParams> ParamJacobian(const arm::ArmParams& arm,
                                                   const arm::Lengths& lengths);

struct PlanSettings {
  int poses = 30;
  int candidates = 4000;
  std::uint64_t seed = 1;
};

struct Plan {
  std::vector<arm::Lengths> poses;
  // log det of the scaled information matrix, and the standard errors the plan would
  // give at a measurement noise of 3-D RMS `noise_rms_mm`.
  double log_det = 0;
  std::array<double, kNumParams> expected_standard_error{};
};

// Chooses poses greedily, each maximising det(J^T J) of the set so far (on `arm`).
// Throws InputError when poses < kNumParams / 3 + 1 or candidates < poses.
Plan PlanPoses(const arm::ArmParams& arm, const PlanSettings& settings, double noise_rms_mm = 0.2);
std::string FormatPlan(const Plan& plan);

// The arm as a config file of every arm.* key, loadable with --config, with a comment
// header (`comment` lines are prefixed with '# ').
std::string ArmConfigText(const arm::ArmParams& arm, const std::string& comment);

}  // namespace softarm::calib

#endif  // SOFTARM_LIBS_CALIB_CALIBRATION_H_
