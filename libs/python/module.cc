// The extension module softarm._core (libs/python/bindings.h); `import softarm` loads it
// through libs/python/softarm/__init__.py.
#include <pybind11/pybind11.h>

#include <string>

#include "libs/python/bindings.h"
#include "libs/util/version.h"

PYBIND11_MODULE(_core, m) {
  namespace sp = softarm::python;
  m.doc() = "softarm's C++ core: the arm model, the reach environments, policies and runs";
  sp::BindConfig(m);
  sp::BindModel(m);
  sp::BindEnv(m);
  sp::BindPolicy(m);
  sp::BindRuns(m);
  sp::BindActuation(m);
  m.attr("__version__") = std::string(softarm::util::Version());
  m.attr("git_commit") = std::string(softarm::util::GitCommit());
}
