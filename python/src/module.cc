// asyncrl._core: the compiled half of the Python package (python/asyncrl/ is the other).
#include <pybind11/pybind11.h>

#include "asyncrl/util/build_info.h"
#include "asyncrl/util/error.h"
#include "bindings.h"

namespace py = pybind11;

PYBIND11_MODULE(_core, m) {
  m.doc() = "asyncrl's C++ core; use the asyncrl package";
  m.attr("__version__") = asyncrl::ThisBuild().version;
  m.attr("git_commit") = asyncrl::ThisBuild().git_commit;
  // the one translation of the library's bad-input error: ValueError with the same message
  // as the CLI prints
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const asyncrl::InputError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });
  asyncrl::python::BindEnvs(m);
  asyncrl::python::BindVector(m);
  asyncrl::python::BindTrainer(m);
  asyncrl::python::BindPolicy(m);
  asyncrl::python::BindPythonEnvs(m);
}
