// softarm.Actuator: the actuation model of libs/actuation (command -> dead time -> lag ->
// rate limit -> hysteresis -> static map -> chamber length) for the arm of a
// configuration, stepped over numpy arrays (libs/python/bindings.h).
#include <pybind11/stl.h>

#include <array>
#include <cstring>
#include <string>

#include "libs/actuation/actuation_params.h"
#include "libs/actuation/actuator.h"
#include "libs/python/bindings.h"

namespace softarm::python {
namespace {

using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;
using Chambers = actuation::ArmActuator::Chambers;

Chambers SixValues(const DoubleArray& a, const char* what) {
  if (a.ndim() != 1 || a.shape(0) != actuation::kChambers) {
    throw py::value_error(std::string(what) + ": expected shape (6,), got " + ShapeText(a));
  }
  CheckFinite(a.data(), actuation::kChambers, what);
  Chambers c;
  std::memcpy(c.data(), a.data(), sizeof(c));
  return c;
}

DoubleArray ToArray(const Chambers& c) {
  DoubleArray out(py::ssize_t{actuation::kChambers});
  std::memcpy(out.mutable_data(), c.data(), sizeof(c));
  return out;
}

class Actuator {
 public:
  explicit Actuator(const py::object& config) : Actuator(ToConfig(config)) {}

  bool ideal() const { return actuator_.ideal(); }
  int horizon_steps() const { return actuator_.horizon_steps(); }
  DoubleArray Lengths() const { return ToArray(actuator_.lengths()); }

  void Rest(const DoubleArray& commands) { actuator_.Rest(SixValues(commands, "commands")); }
  void RestAt(const DoubleArray& lengths) { actuator_.RestAt(SixValues(lengths, "lengths")); }

  // One step for (6,) commands; a whole schedule, step by step, for (T, 6).
  DoubleArray Step(const DoubleArray& commands) {
    if (commands.ndim() == 1) return ToArray(actuator_.Step(SixValues(commands, "commands")));
    if (commands.ndim() != 2 || commands.shape(1) != actuation::kChambers) {
      throw py::value_error("commands: expected shape (6,) or (T, 6), got " + ShapeText(commands));
    }
    const py::ssize_t t = commands.shape(0);
    CheckFinite(commands.data(), static_cast<std::size_t>(t) * 6, "commands");
    DoubleArray out({t, py::ssize_t{6}});
    const double* in = commands.data();
    double* o = out.mutable_data();
    py::gil_scoped_release release;
    for (py::ssize_t s = 0; s < t; ++s) {
      Chambers c;
      std::memcpy(c.data(), in + s * 6, sizeof(c));
      std::memcpy(o + s * 6, actuator_.Step(c).data(), sizeof(c));
    }
    return out;
  }

  DoubleArray StaticCommand(const DoubleArray& lengths) const {
    const Chambers l = SixValues(lengths, "lengths");
    Chambers c;
    for (int k = 0; k < actuation::kChambers; ++k) c[k] = actuator_.StaticCommand(k, l[k]);
    return ToArray(c);
  }

 private:
  explicit Actuator(const Config& c)
      : actuator_(Make(c.run.trainer.env.actuation, c.run.trainer.env.arm)) {}
  static actuation::ArmActuator Make(const actuation::ActuationParams& p, const arm::ArmParams& a) {
    try {
      return actuation::ArmActuator(p, a.initial_length_mm, a.min_length_mm, a.max_length_mm);
    } catch (const std::invalid_argument& e) {
      throw config::ConfigError(e.what());
    }
  }

  actuation::ArmActuator actuator_;
};

}  // namespace

void BindActuation(py::module_& m) {
  py::class_<Actuator>(m, "Actuator",
                       "The actuation model (actuation.* keys) of a configuration's arm: "
                       "chamber commands in, chamber lengths out, one control step at a time.")
      .def(py::init<const py::object&>(), py::arg("config") = py::none(),
           "config: a softarm.Config, a config file or None (the default: ideal actuation, "
           "length = command).")
      .def_property_readonly("ideal", &Actuator::ideal, "True when length = command.")
      .def_property_readonly("horizon_steps", &Actuator::horizon_steps,
                             "Steps until a command reaches the lag (dead time + 1).")
      .def_property_readonly("lengths", &Actuator::Lengths, "The chambers' lengths now, mm.")
      .def("rest", &Actuator::Rest, py::arg("commands"), "Every chamber at rest holding commands.")
      .def("rest_at", &Actuator::RestAt, py::arg("lengths"),
           "Every chamber at rest at lengths (commands from the static inverse).")
      .def("step", &Actuator::Step, py::arg("commands"),
           "One control step for (6,) commands, or every step of a (T, 6) schedule; the "
           "lengths afterwards, mm.")
      .def("static_command", &Actuator::StaticCommand, py::arg("lengths"),
           "The quasi-static commands for lengths (the static map's inverse).");
}

}  // namespace softarm::python
