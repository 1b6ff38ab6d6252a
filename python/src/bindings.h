// The pieces of the Python module asyncrl._core (module.cc): each Bind function adds its
// classes and functions to the module. The module is a thin layer over the C++ library
// (DESIGN.md, "Python is a thin layer"): it converts, releases the GIL and calls.
#pragma once

#include <pybind11/pybind11.h>

namespace asyncrl::python {

// _core.Env and _core.make_env: one registered env behind the Gymnasium API (envs.cc).
void BindEnvs(pybind11::module_& m);
// _core.VectorEnv: num_envs envs stepped by a small thread pool (vector.cc).
void BindVector(pybind11::module_& m);
// _core._train, _resume, _evaluate: runtime::Train, Resume and Evaluate (train.cc).
void BindTrainer(pybind11::module_& m);
// _core.Policy: a checkpoint's network for acting (policy.cc).
void BindPolicy(pybind11::module_& m);
// _core._register: Python envs as C++ envs for the workers (python_env.cc).
void BindPythonEnvs(pybind11::module_& m);

}  // namespace asyncrl::python
