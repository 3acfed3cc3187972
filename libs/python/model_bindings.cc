// softarm.Arm: the PCC model (forward kinematics, Jacobian, backbone) and the bounded DLS
// IK of libs/arm, batched over numpy arrays (libs/python/bindings.h).
#include <pybind11/stl.h>

#include <cstring>
#include <string>
#include <vector>

#include "libs/arm/arm_params.h"
#include "libs/arm/ik.h"
#include "libs/arm/pcc_model.h"
#include "libs/python/bindings.h"

namespace softarm::python {
namespace {

using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

std::vector<py::ssize_t> Append(std::vector<py::ssize_t> shape, std::vector<py::ssize_t> tail) {
  shape.insert(shape.end(), tail.begin(), tail.end());
  return shape;
}

class Arm {
 public:
  explicit Arm(const arm::ArmParams& params) : model_(params) {}

  const arm::PccModel& model() const { return model_; }

  DoubleArray Fk(const DoubleArray& lengths) const {
    py::ssize_t rows = 0;
    const auto shape = BatchShape(lengths, arm::kNumChambers, "lengths", &rows);
    CheckFinite(lengths.data(), static_cast<std::size_t>(rows) * arm::kNumChambers, "lengths");
    DoubleArray out(Append(shape, {3}));
    const double* in = lengths.data();
    double* o = out.mutable_data();
    for (py::ssize_t r = 0; r < rows; ++r) {
      const Eigen::Vector3d tip = model_.Tip(Eigen::Map<const arm::Lengths>(in + r * 6));
      std::memcpy(o + r * 3, tip.data(), 3 * sizeof(double));
    }
    return out;
  }

  DoubleArray Jacobian(const DoubleArray& lengths) const {
    py::ssize_t rows = 0;
    const auto shape = BatchShape(lengths, arm::kNumChambers, "lengths", &rows);
    CheckFinite(lengths.data(), static_cast<std::size_t>(rows) * arm::kNumChambers, "lengths");
    DoubleArray out(Append(shape, {3, arm::kNumChambers}));
    const double* in = lengths.data();
    double* o = out.mutable_data();
    for (py::ssize_t r = 0; r < rows; ++r) {
      const arm::Jacobian j = model_.TipJacobian(Eigen::Map<const arm::Lengths>(in + r * 6));
      // Row-major (3, 6) out of Eigen's column-major.
      for (int i = 0; i < 3; ++i) {
        for (int k = 0; k < arm::kNumChambers; ++k) o[r * 18 + i * 6 + k] = j(i, k);
      }
    }
    return out;
  }

  py::dict Ik(const DoubleArray& target, const py::object& start, double tolerance_mm,
              int max_iterations, int restarts) const {
    py::ssize_t rows = 0;
    const auto shape = BatchShape(target, 3, "target", &rows);
    CheckFinite(target.data(), static_cast<std::size_t>(rows) * 3, "target");
    std::vector<double> starts;
    if (start.is_none()) {
      const arm::Lengths s = model_.InitialLengths();
      starts.assign(s.data(), s.data() + 6);
    } else {
      const DoubleArray s = start.cast<DoubleArray>();
      py::ssize_t start_rows = 0;
      BatchShape(s, arm::kNumChambers, "start", &start_rows);
      if (start_rows != 1 && start_rows != rows) {
        throw py::value_error(
            "start: expected shape (6,) or the target's batch shape + (6,), got " + ShapeText(s));
      }
      starts.assign(s.data(), s.data() + start_rows * 6);
      CheckFinite(starts.data(), starts.size(), "start");
    }
    if (max_iterations < 1) throw py::value_error("max_iterations: must be >= 1");
    if (restarts < 0) throw py::value_error("restarts: must be >= 0");
    if (!(tolerance_mm > 0)) throw py::value_error("tolerance_mm: must be > 0");
    arm::IkSettings settings;
    settings.tolerance_mm = tolerance_mm;
    settings.max_iterations = max_iterations;
    settings.restarts = restarts;

    DoubleArray lengths(Append(shape, {6}));
    DoubleArray tip(Append(shape, {3}));
    DoubleArray error(shape);
    py::array_t<bool> reached(shape);
    py::array_t<int> iterations(shape);
    {
      const double* t = target.data();
      double* l = lengths.mutable_data();
      double* p = tip.mutable_data();
      double* e = error.mutable_data();
      bool* ok = reached.mutable_data();
      int* it = iterations.mutable_data();
      const bool one_start = starts.size() == 6;
      py::gil_scoped_release release;
      for (py::ssize_t r = 0; r < rows; ++r) {
        const arm::Lengths s =
            Eigen::Map<const arm::Lengths>(starts.data() + (one_start ? 0 : r * 6));
        const arm::IkResult result =
            arm::SolveIk(model_, Eigen::Map<const Eigen::Vector3d>(t + r * 3), s, settings);
        std::memcpy(l + r * 6, result.lengths.data(), 6 * sizeof(double));
        std::memcpy(p + r * 3, result.tip.data(), 3 * sizeof(double));
        e[r] = result.error_mm;
        ok[r] = result.reached;
        it[r] = result.iterations;
      }
    }
    py::dict out;
    out["lengths"] = lengths;
    out["tip"] = tip;
    out["error_mm"] = error;
    out["reached"] = reached;
    out["iterations"] = iterations;
    if (shape.empty()) {
      // One target: scalars, as a Python user expects from ik([x, y, z]).
      out["error_mm"] = py::float_(error.data()[0]);
      out["reached"] = py::bool_(reached.data()[0]);
      out["iterations"] = py::int_(iterations.data()[0]);
    }
    return out;
  }

  DoubleArray Backbone(const DoubleArray& lengths, int points_per_segment) const {
    if (lengths.ndim() != 1 || lengths.shape(0) != arm::kNumChambers) {
      throw py::value_error("lengths: expected shape (6,), got " + ShapeText(lengths));
    }
    CheckFinite(lengths.data(), 6, "lengths");
    if (points_per_segment < 2) throw py::value_error("points_per_segment: must be >= 2");
    const std::vector<Eigen::Vector3d> points =
        model_.Backbone(Eigen::Map<const arm::Lengths>(lengths.data()), points_per_segment);
    DoubleArray out({static_cast<py::ssize_t>(points.size()), py::ssize_t{3}});
    for (std::size_t i = 0; i < points.size(); ++i) {
      std::memcpy(out.mutable_data() + i * 3, points[i].data(), 3 * sizeof(double));
    }
    return out;
  }

  DoubleArray Clamp(const DoubleArray& lengths) const {
    py::ssize_t rows = 0;
    const auto shape = BatchShape(lengths, arm::kNumChambers, "lengths", &rows);
    DoubleArray out(Append(shape, {6}));
    for (py::ssize_t r = 0; r < rows; ++r) {
      const arm::Lengths c = model_.Clamp(Eigen::Map<const arm::Lengths>(lengths.data() + r * 6));
      std::memcpy(out.mutable_data() + r * 6, c.data(), 6 * sizeof(double));
    }
    return out;
  }

  py::dict Params() const {
    py::dict out;
    const config::Keys<arm::ArmParams> keys = arm::ArmParamsKeys();
    for (const config::Key<arm::ArmParams>& k : keys.keys()) {
      out[py::str("arm." + k.name)] = k.get(model_.params());
    }
    return out;
  }

 private:
  arm::PccModel model_;
};

}  // namespace

py::object MakeArm(const arm::ArmParams& params) { return py::cast(Arm(params)); }

void BindModel(py::module_& m) {
  py::class_<Arm>(m, "Arm",
                  "The two-segment PCC arm model of a configuration (its arm.* keys): "
                  "fk, jacobian, ik, backbone, batched over the leading dimensions.")
      .def(py::init(
               [](const py::object& config) { return Arm(ToConfig(config).run.trainer.env.arm); }),
           py::arg("config") = py::none(),
           "config: a softarm.Config, a config file (e.g. the arm.conf of `softarm calibrate`) "
           "or None (the default arm).")
      .def_static(
          "from_config",
          [](const py::object& path, const py::object& overrides) {
            return Arm(
                LoadConfig(py::str(path).cast<std::string>(), "", overrides).run.trainer.env.arm);
          },
          py::arg("path"), py::arg("overrides") = py::none(),
          "The arm of a config file, as `softarm fk --config FILE` uses it.")
      .def("fk", &Arm::Fk, py::arg("lengths"),
           "Tip position (mm, tracker frame) for commanded chamber lengths (mm): (..., 6) -> "
           "(..., 3).")
      .def("jacobian", &Arm::Jacobian, py::arg("lengths"),
           "d tip / d lengths, exact (autodiff of the same kernel): (..., 6) -> (..., 3, 6).")
      .def("ik", &Arm::Ik, py::arg("target"), py::arg("start") = py::none(),
           py::arg("tolerance_mm") = arm::IkSettings().tolerance_mm,
           py::arg("max_iterations") = arm::IkSettings().max_iterations,
           py::arg("restarts") = arm::IkSettings().restarts,
           "Bounded damped-least-squares IK (as `softarm ik`): target (..., 3), start (6,) or "
           "(..., 6) (default: the straight arm). Returns a dict: lengths (..., 6), tip "
           "(..., 3), error_mm, reached, iterations (arrays of the batch shape; scalars for "
           "one target).")
      .def("backbone", &Arm::Backbone, py::arg("lengths"), py::arg("points_per_segment") = 20,
           "Points along both backbones from the base to the tip, (P, 3), for plots.")
      .def("clamp", &Arm::Clamp, py::arg("lengths"), "Lengths clamped to the chamber bounds.")
      .def_property_readonly("initial_lengths",
                             [](const Arm& a) {
                               const arm::Lengths l = a.model().InitialLengths();
                               DoubleArray out(py::ssize_t{6});
                               std::memcpy(out.mutable_data(), l.data(), 6 * sizeof(double));
                               return out;
                             })
      .def_property_readonly("min_length_mm",
                             [](const Arm& a) { return a.model().params().min_length_mm; })
      .def_property_readonly("max_length_mm",
                             [](const Arm& a) { return a.model().params().max_length_mm; })
      .def_property_readonly("params", &Arm::Params,
                             "The arm.* keys and their values, as `softarm config` prints them.")
      .def("__repr__", [](const Arm& a) {
        return "softarm.Arm(chamber_radius_mm=" +
               config::FormatDouble(a.model().params().chamber_radius_mm) + ", lengths " +
               config::FormatDouble(a.model().params().min_length_mm) + ".." +
               config::FormatDouble(a.model().params().max_length_mm) + " mm)";
      });
}

}  // namespace softarm::python
