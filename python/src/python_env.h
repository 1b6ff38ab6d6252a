// Python environments behind the C++ Env interface (asyncrl.register, issue 19), and the
// one way this module's C++ threads take the GIL.
//
// A registered id builds, per worker, its own Python env object (entry_point()) wrapped in
// a PythonEnv; the worker thread holds the GIL only inside reset/step/render/save_state
// and the env's construction and destruction. A Python exception inside the env, or an
// observation of the wrong shape or dtype, fails the worker with a C++ exception (the run
// stops as on any worker error, its newest checkpoint kept); the first such failure of a
// run is kept here so that train() can raise it in Python as what it was.
#pragma once

#include <Python.h>

namespace asyncrl::python {

// Holds the GIL for its scope on any thread: a thread Python does not know (a worker)
// gets a Python thread state on its first use, kept until the thread ends, so taking the
// GIL per step does not create and destroy one each time. Re-entrant: a thread that
// already holds the GIL may make one.
class Gil {
 public:
  Gil();
  ~Gil();
  Gil(const Gil&) = delete;
  Gil& operator=(const Gil&) = delete;

 private:
  PyGILState_STATE state_;
};

// Frees the thread states of exited threads that used Gil (GIL held). ClearEnvFailure
// calls it, so each run frees what the last one left.
void ReapThreadStates();

// The first env failure since the last ClearEnvFailure (GIL held for both): Clear before a
// run, Raise after it. RaiseEnvFailure sets the Python error indicator to the env's
// exception (its type, value and traceback; a wrong observation: ValueError) and returns
// true, or returns false when no env failed.
void ClearEnvFailure();
bool RaiseEnvFailure();

}  // namespace asyncrl::python
