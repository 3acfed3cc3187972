// softarm.Config, the exceptions and the array helpers (libs/python/bindings.h).
#include <pybind11/stl.h>

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "libs/config/keys.h"
#include "libs/config/loader.h"
#include "libs/python/bindings.h"
#include "services/common/run_config.h"

namespace softarm::python {
namespace {

// One override value as the text the loader parses.
std::string ValueText(const py::handle& value) {
  if (py::isinstance<py::bool_>(value)) return value.cast<bool>() ? "true" : "false";
  if (py::isinstance<py::str>(value)) return value.cast<std::string>();
  if (py::isinstance<py::int_>(value)) return py::str(value).cast<std::string>();
  if (py::isinstance<py::float_>(value)) return config::FormatDouble(value.cast<double>());
  if (py::isinstance<py::sequence>(value) || py::isinstance<py::array>(value)) {
    std::string text;
    for (const py::handle item : py::iter(value)) {
      if (!text.empty()) text += ",";
      text += ValueText(item);
    }
    return text;
  }
  // numpy scalars and anything else print as Python prints them.
  return py::str(value).cast<std::string>();
}

}  // namespace

Config LoadConfig(const std::string& file, const std::string& preset, const py::object& overrides) {
  std::vector<std::pair<std::string, std::string>> flags;
  if (!preset.empty()) flags.emplace_back("preset", preset);
  if (!overrides.is_none()) {
    if (!py::isinstance<py::dict>(overrides)) {
      throw py::type_error("overrides: expected a dict of key -> value, got " +
                           py::str(overrides.get_type()).cast<std::string>());
    }
    for (const auto& [key, value] : overrides.cast<py::dict>()) {
      flags.emplace_back(py::str(key).cast<std::string>(), ValueText(value));
    }
  }
  Config c;
  c.file = file;
  c.run = services::LoadRunConfig(file, services::FlagAssignments(flags));
  return c;
}

Config ToConfig(const py::object& obj) {
  if (obj.is_none()) return LoadConfig("", "", py::none());
  if (py::isinstance<Config>(obj)) return obj.cast<Config>();
  if (py::isinstance<py::str>(obj) || py::hasattr(obj, "__fspath__")) {
    return LoadConfig(py::str(obj).cast<std::string>(), "", py::none());
  }
  throw py::type_error("config: expected a softarm.Config, a file path or None, got " +
                       py::str(obj.get_type()).cast<std::string>());
}

std::string ShapeText(const py::array& a) {
  std::string text = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) {
    text += std::to_string(a.shape(i));
    if (i + 1 < a.ndim() || a.ndim() == 1) text += ", ";
  }
  if (a.ndim() == 1) text.resize(text.size() - 1);
  return text + ")";
}

std::vector<py::ssize_t> BatchShape(const py::array& a, py::ssize_t last, const char* what,
                                    py::ssize_t* rows) {
  if (a.ndim() < 1 || a.shape(a.ndim() - 1) != last) {
    throw py::value_error(std::string(what) + ": expected shape (..., " + std::to_string(last) +
                          "), got " + ShapeText(a));
  }
  std::vector<py::ssize_t> shape(a.shape(), a.shape() + a.ndim() - 1);
  *rows = 1;
  for (py::ssize_t s : shape) *rows *= s;
  return shape;
}

void CheckFinite(const double* v, std::size_t n, const char* what) {
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(v[i])) {
      throw py::value_error(std::string(what) + ": value " + std::to_string(i) +
                            " is not finite (" + std::to_string(v[i]) + ")");
    }
  }
}

void CheckFinite(const float* v, std::size_t n, const char* what) {
  // Branch-free scan first (the vector env's 4096 x 6 actions every step).
  bool all = true;
  for (std::size_t i = 0; i < n; ++i) all &= (v[i] - v[i]) == 0.0f;
  if (all) return;
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(v[i])) {
      throw py::value_error(std::string(what) + ": value " + std::to_string(i) +
                            " is not finite (" + std::to_string(v[i]) + ")");
    }
  }
}

void BindConfig(py::module_& m) {
  py::register_exception<config::ConfigError>(m, "ConfigError", PyExc_ValueError);
  py::register_exception<FileError>(m, "FileError", PyExc_ValueError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const FileMissing& e) {
      PyErr_SetString(PyExc_FileNotFoundError, e.what());
    }
  });

  py::class_<Config>(m, "Config",
                     "A run configuration, loaded as every softarm process loads it: the "
                     "preset, then the file (--config), then the overrides.")
      .def(py::init(
               [](const py::object& file, const std::string& preset, const py::object& overrides) {
                 return LoadConfig(file.is_none() ? "" : py::str(file).cast<std::string>(), preset,
                                   overrides);
               }),
           py::arg("config") = py::none(), py::arg("preset") = "",
           py::arg("overrides") = py::none(),
           "config: a key = value file (as `softarm ... --config FILE`), or None; preset: "
           "default or paper (else the file's, else default); overrides: {key: value} as "
           "the --key value flags.")
      .def_property_readonly("file", [](const Config& c) { return c.file; })
      .def_property_readonly("preset", [](const Config& c) { return c.run.preset; })
      .def(
          "__getitem__",
          [](const Config& c, const std::string& key) {
            const config::Key<services::RunConfig>* k = services::RunConfigKeys().Find(key);
            if (k == nullptr) {
              const std::string nearest =
                  config::NearestName(key, config::KeyNames(services::RunConfigKeys()));
              throw py::key_error("unknown config key '" + key + "'" +
                                  (nearest.empty() ? "" : " (did you mean '" + nearest + "'?)"));
            }
            return k->get(c.run);
          },
          "The value of one key, as `softarm config` prints it.")
      .def("__contains__",
           [](const Config&, const std::string& key) {
             return services::RunConfigKeys().Find(key) != nullptr;
           })
      .def("keys", [](const Config&) { return config::KeyNames(services::RunConfigKeys()); })
      .def(
          "dump", [](const Config& c) { return services::DumpRunConfig(c.run); },
          "Every key as key = value lines, as `softarm config` prints them (loadable again).")
      .def("__repr__", [](const Config& c) {
        return "softarm.Config(preset='" + c.run.preset + "'" +
               (c.file.empty() ? "" : ", config='" + c.file + "'") + ")";
      });
  m.def("preset_names", &services::PresetNames, "The presets a Config may start from.");
}

}  // namespace softarm::python
