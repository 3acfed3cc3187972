// The C++ half of the Python package `softarm` (the extension module softarm._core; the
// Python half, libs/python/softarm/, wraps it in Gymnasium-style classes and pandas).
//
// Every binding is a thin layer over the code the CLI runs: configurations come from the
// one loader (services::LoadRunConfig: preset, file, overrides), so every key of every
// settings struct, and any key added later, works from Python unchanged; the model is
// arm::PccModel and arm::SolveIk, the actuation model actuation::ArmActuator; the
// environments are env::BatchedReachEnv; policies are
// policy::LoadPolicyFile and the same forward pass as policy::PolicyController; play is
// eval::RunPositionFrom / RunTrajectoryFrom as in `softarm play`; runs are
// report::ReadMetricsLog.
//
// Contract: no C++ exception reaches the interpreter as a crash. config::ConfigError is
// softarm.ConfigError (a ValueError) with the loader's message, the one the CLI prints; a
// bad policy or metrics file is softarm.FileError (a ValueError) with the loader's
// message, a missing one FileNotFoundError; a wrong shape, a non-finite input or a bad
// argument is ValueError. Arrays in are converted (copied) to C-contiguous float64 or
// float32; arrays out are new numpy arrays the caller owns. Batched environment steps,
// batched IK and evaluations run with the GIL released; an environment or policy called
// from two Python threads at once serialises the calls (a lock per object), so
// parallelism comes from one object per thread.
#ifndef SOFTARM_LIBS_PYTHON_BINDINGS_H_
#define SOFTARM_LIBS_PYTHON_BINDINGS_H_

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include "libs/arm/arm_params.h"
#include "proto/evaluation.pb.h"
#include "services/common/run_config.h"

namespace softarm::python {

namespace py = pybind11;

// Thrown for a file that exists but cannot be used (softarm.FileError).
class FileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
// Thrown for a file that does not exist (FileNotFoundError).
class FileMissing : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A run configuration loaded through the one loader, and where it came from.
struct Config {
  services::RunConfig run;
  std::string file;  // the --config file, or empty
};

// Loads `file` (may be empty) with `preset` (empty: the file's or "default") and
// `overrides` (a dict of key -> value; bools print as true/false, sequences as
// comma-separated lists). Throws config::ConfigError with the CLI's message.
Config LoadConfig(const std::string& file, const std::string& preset, const py::object& overrides);

// `obj` as a Config: a Config as is, None as the default preset, a str as a file path.
Config ToConfig(const py::object& obj);

// The shape of `a` as text, "(2, 6)".
std::string ShapeText(const py::array& a);
// Leading shape of `a` after checking its last dimension is `last` (ValueError naming
// `what` otherwise), and the number of rows it holds.
std::vector<py::ssize_t> BatchShape(const py::array& a, py::ssize_t last, const char* what,
                                    py::ssize_t* rows);
// ValueError naming `what` when any of the n values is NaN or infinite.
void CheckFinite(const double* v, std::size_t n, const char* what);
void CheckFinite(const float* v, std::size_t n, const char* what);

// An evaluation report as a dict: the aggregates (score, position_success_rate,
// steady_state_*_mm, tracking_*_mm, ...), and "tasks" as columns (name, kind, success, ...).
py::dict ReportToDict(const proto::EvaluationReport& report);

// A softarm.Arm of `params` (BindModel() must have run).
py::object MakeArm(const arm::ArmParams& params);

void BindConfig(py::module_& m);
void BindModel(py::module_& m);
void BindEnv(py::module_& m);
void BindPolicy(py::module_& m);
void BindRuns(py::module_& m);
void BindActuation(py::module_& m);

}  // namespace softarm::python

#endif  // SOFTARM_LIBS_PYTHON_BINDINGS_H_
