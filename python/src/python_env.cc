// asyncrl.register: Gymnasium-style Python envs as C++ envs the workers train on.
#include "python_env.h"

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "asyncrl/env/registry.h"
#include "asyncrl/env/state_io.h"
#include "asyncrl/util/error.h"
#include "bindings.h"

namespace py = pybind11;

namespace asyncrl::python {
namespace {

// ---- the GIL on worker threads ----

// A thread unknown to Python gets a thread state on its first Gil and keeps it (and
// gilstate counter 1) until the thread exits; every Gil after that only swaps the GIL. At
// the thread's exit the state goes to a graveyard that a thread holding the GIL empties
// later (ReapThreadStates): freeing it there would need the GIL, and a thread joining this
// one while holding the GIL (a vector env's pool, destroyed from Python) would deadlock.
std::mutex g_dead_mu;  // guards g_dead
std::vector<PyThreadState*> g_dead;

struct ThreadStateKeeper {
  PyThreadState* saved = nullptr;
  ThreadStateKeeper() {
    if (PyGILState_GetThisThreadState() != nullptr) return;  // a Python thread already
    PyGILState_Ensure();
    saved = PyEval_SaveThread();
  }
  ~ThreadStateKeeper() {
    if (saved == nullptr) return;
    std::lock_guard<std::mutex> lock(g_dead_mu);
    g_dead.push_back(saved);
  }
};

// What taking the GIL costs the threads that wait for it (scripts/bench_python_train.sh):
// atomic, relaxed; two clock reads per acquisition, next to a Python call of microseconds.
std::atomic<int64_t> g_gil_acquisitions{0};
std::atomic<int64_t> g_gil_wait_ns{0};

}  // namespace

Gil::Gil() {
  thread_local ThreadStateKeeper keeper;
  if (PyGILState_Check()) {  // held already: nothing to wait for
    state_ = PyGILState_Ensure();
    return;
  }
  const auto t0 = std::chrono::steady_clock::now();
  state_ = PyGILState_Ensure();
  const auto waited = std::chrono::steady_clock::now() - t0;
  g_gil_acquisitions.fetch_add(1, std::memory_order_relaxed);
  g_gil_wait_ns.fetch_add(std::chrono::duration_cast<std::chrono::nanoseconds>(waited).count(),
                          std::memory_order_relaxed);
}

Gil::~Gil() { PyGILState_Release(state_); }

namespace {

// ---- the first failure of a run ----

// Guarded by g_failure_mu; the objects are touched with the GIL held only (and never
// released: the slot is static, and a decref after the interpreter ended would crash).
std::mutex g_failure_mu;
PyObject* g_failure_type = nullptr;
PyObject* g_failure_value = nullptr;
PyObject* g_failure_tb = nullptr;

// The current Python exception (GIL held) as text with its traceback; keeps it as the
// run's failure when it is the first.
std::string TakePythonError() {
  PyObject *type = nullptr, *value = nullptr, *tb = nullptr;
  PyErr_Fetch(&type, &value, &tb);
  PyErr_NormalizeException(&type, &value, &tb);
  if (tb != nullptr && value != nullptr) PyException_SetTraceback(value, tb);
  std::string text;
  try {
    py::module_ traceback = py::module_::import("traceback");
    py::object lines = traceback.attr("format_exception")(
        py::handle(type ? type : Py_None), py::handle(value ? value : Py_None), py::handle(tb ? tb : Py_None));
    text = py::str("").attr("join")(lines).cast<std::string>();
    while (!text.empty() && text.back() == '\n') text.pop_back();
  } catch (const py::error_already_set&) {
    text = "(the traceback could not be formatted)";
  }
  std::lock_guard<std::mutex> lock(g_failure_mu);
  if (g_failure_type == nullptr) {
    g_failure_type = type;
    g_failure_value = value;
    g_failure_tb = tb;
  } else {
    Py_XDECREF(type);
    Py_XDECREF(value);
    Py_XDECREF(tb);
  }
  return text;
}

// A wrong observation or space: kept as a ValueError with this message, thrown as InputError.
[[noreturn]] void FailInput(const std::string& message) {
  {
    std::lock_guard<std::mutex> lock(g_failure_mu);
    if (g_failure_type == nullptr) {
      Py_INCREF(PyExc_ValueError);
      g_failure_type = PyExc_ValueError;
      g_failure_value = PyUnicode_FromString(message.c_str());
    }
  }
  throw InputError(message);
}

// A Python exception inside the env's call `what` ("step()"): the worker fails with it.
class PythonEnvError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

[[noreturn]] void FailPython(const std::string& id, const char* what) {
  throw PythonEnvError("env '" + id + "': " + what + " raised:\n" + TakePythonError());
}

std::string ShapeText(const std::vector<py::ssize_t>& shape) {
  std::string s = "(";
  for (size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + (shape.size() == 1 ? ",)" : ")");
}

// A duck-typed Gymnasium space: Discrete (has n) or Box (has shape, low, high).
env::Space ReadSpace(const py::handle& space, const std::string& id, const char* name, bool discrete_allowed) {
  if (space.is_none()) FailInput("env '" + id + "': " + name + " is missing");
  if (py::hasattr(space, "n") && !py::hasattr(space, "low")) {
    if (!discrete_allowed) {
      FailInput("env '" + id + "': " + name + " is Discrete; asyncrl's networks take a Box observation_space");
    }
    const int64_t n = py::int_(space.attr("n")).cast<int64_t>();
    if (n < 1 || n > (1 << 20)) FailInput(Format("env '", id, "': ", name, ".n is ", n, ", expected 1..", 1 << 20));
    return env::Space::Discrete(static_cast<int>(n));
  }
  if (!py::hasattr(space, "shape") || !py::hasattr(space, "low") || !py::hasattr(space, "high")) {
    FailInput("env '" + id + "': " + name +
              " is neither a Discrete (n) nor a Box (shape, low, high): " + py::repr(space).cast<std::string>());
  }
  std::vector<int> shape;
  for (const py::handle d : py::tuple(space.attr("shape"))) shape.push_back(d.cast<int>());
  if (shape.empty()) FailInput("env '" + id + "': " + name + " has shape (); give it at least one dimension");
  int64_t size = 1;
  for (int d : shape) {
    if (d < 1) FailInput("env '" + id + "': " + name + " has a dimension < 1");
    size *= d;
  }
  py::module_ np = py::module_::import("numpy");
  const auto bound = [&](const char* which) {
    py::array_t<float, py::array::c_style | py::array::forcecast> a(
        np.attr("broadcast_to")(np.attr("asarray")(space.attr(which), "float64"), py::tuple(space.attr("shape"))));
    return std::vector<float>(a.data(), a.data() + size);
  };
  return env::Space::Box(shape, bound("low"), bound("high"));
}

// ---- the env ----

class PythonEnv final : public env::Env {
 public:
  // GIL held by the caller
  PythonEnv(env::EnvSpec spec, py::object env)
      : spec_(std::move(spec)),
        env_(std::move(env)),
        observation_space_(ReadSpace(env_.attr("observation_space"), spec_.id, "observation_space", false)),
        action_space_(ReadSpace(env_.attr("action_space"), spec_.id, "action_space", true)),
        reset_(env_.attr("reset")),
        step_(env_.attr("step")),
        state_name_("Python(" + spec_.id + ")") {
    for (int d : observation_space_.shape) obs_shape_.push_back(d);
    obs_size_ = static_cast<size_t>(observation_space_.Size());
    has_state_ = py::hasattr(env_, "save_state") && py::hasattr(env_, "restore_state");
  }

  ~PythonEnv() override {
    if (!Py_IsInitialized() || _Py_IsFinalizing()) {
      // the process is ending: the interpreter's objects are no longer ours to free
      env_.release();
      reset_.release();
      step_.release();
      return;
    }
    Gil gil;
    env_ = py::object();
    reset_ = py::object();
    step_ = py::object();
  }

  const env::EnvSpec& spec() const override { return spec_; }
  const env::Space& observation_space() const override { return observation_space_; }
  const env::Space& action_space() const override { return action_space_; }

  void Reset(std::optional<uint64_t> seed, std::span<float> obs) override {
    Gil gil;
    py::object result;
    try {
      result = seed ? reset_(py::arg("seed") = *seed) : reset_();
    } catch (py::error_already_set& e) {
      e.restore();
      Fail("reset()");
    }
    if (!py::isinstance<py::tuple>(result) || py::len(result) != 2) {
      FailInput("env '" + spec_.id + "': reset() must return (obs, info), got " + Describe(result));
    }
    WriteObs(py::tuple(result)[0], obs, "reset()");
    restart_ = false;
  }

  env::StepResult Step(const env::Action& action, std::span<float> obs) override {
    Gil gil;
    if (restart_) return Restart(obs);
    py::object a;
    if (action_space_.discrete()) {
      a = py::int_(action.index);
    } else {
      py::array_t<float> values(static_cast<py::ssize_t>(action.values.size()));
      std::memcpy(values.mutable_data(), action.values.data(), action.values.size() * sizeof(float));
      std::vector<py::ssize_t> shape(action_space_.shape.begin(), action_space_.shape.end());
      a = values.reshape(shape);
    }
    py::object result;
    try {
      result = step_(a);
    } catch (py::error_already_set& e) {
      e.restore();
      Fail("step()");
    }
    if (!py::isinstance<py::tuple>(result) || py::len(result) != 5) {
      FailInput("env '" + spec_.id +
                "': step() must return (obs, reward, terminated, truncated, info) (Gymnasium's 5-tuple), got " +
                Describe(result));
    }
    const py::tuple t(result);
    env::StepResult r;
    WriteObs(t[0], obs, "step()");
    try {
      r.reward = py::float_(t[1]).cast<double>();
      r.terminated = py::bool_(t[2]).cast<bool>();
      r.truncated = py::bool_(t[3]).cast<bool>();
    } catch (py::error_already_set& e) {
      e.restore();
      Fail("step() (its reward, terminated or truncated)");
    }
    if (!std::isfinite(r.reward)) FailInput(Format("env '", spec_.id, "': step() returned the reward ", r.reward));
    return r;
  }

  cv::Mat Render() const override {
    Gil gil;
    try {
      py::object frame = env_.attr("render")();
      if (!frame.is_none()) {
        py::array_t<uint8_t, py::array::c_style | py::array::forcecast> a(frame);
        if (a.ndim() == 3 && a.shape(2) == 3) {
          cv::Mat m(static_cast<int>(a.shape(0)), static_cast<int>(a.shape(1)), CV_8UC3);
          std::memcpy(m.data, a.data(), static_cast<size_t>(a.size()));
          return m;
        }
      }
    } catch (py::error_already_set&) {
      // an env without rgb_array rendering: a black frame of the spec's size
    }
    return cv::Mat(spec_.render_height, spec_.render_width, CV_8UC3, cv::Scalar(0, 0, 0));
  }

  // With save_state()/restore_state(bytes) on the Python env its state is saved exactly;
  // without, nothing is: after a restore the env restarts its episode (the next Step
  // resets it and reports the cut episode as truncated).
  std::vector<uint8_t> SaveState() const override {
    env::StateWriter w(state_name_, kStateVersion);
    ByteWriter& p = w.payload();
    if (!has_state_ || failed_) {
      p.WriteU8(kNoState);
      return w.Finish();
    }
    Gil gil;
    try {
      const py::object saved = env_.attr("save_state")();
      PyObject* as_bytes = PyBytes_FromObject(saved.ptr());
      if (as_bytes == nullptr) throw py::error_already_set();
      const std::string bytes = py::reinterpret_steal<py::bytes>(as_bytes);
      p.WriteU8(kPythonState);
      p.WriteBlob(std::span(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size()));
    } catch (py::error_already_set& e) {
      e.restore();
      throw PythonEnvError("env '" + spec_.id + "': save_state() raised:\n" + TakePythonError());
    }
    return w.Finish();
  }

  void RestoreState(std::span<const uint8_t> bytes) override {
    ByteReader r = env::OpenState(bytes, state_name_, kStateVersion);
    const uint8_t kind = r.ReadU8();
    if (kind == kNoState) {
      r.ExpectEnd();
      restart_ = true;
      return;
    }
    if (kind != kPythonState) r.Fail(Format("unknown state kind ", int{kind}));
    const std::span<const uint8_t> state = r.ReadBlob();
    r.ExpectEnd();
    if (!has_state_) r.Fail("the state was saved by save_state(), this env has no restore_state()");
    Gil gil;
    try {
      env_.attr("restore_state")(py::bytes(reinterpret_cast<const char*>(state.data()), state.size()));
    } catch (py::error_already_set& e) {
      e.restore();
      throw InputError("env '" + spec_.id + "': restore_state() raised:\n" + TakePythonError());
    }
    restart_ = false;
  }

 private:
  static constexpr uint32_t kStateVersion = 1;
  static constexpr uint8_t kNoState = 0, kPythonState = 1;

  [[noreturn]] void Fail(const char* what) {
    failed_ = true;
    FailPython(spec_.id, what);
  }

  std::string Describe(const py::handle& o) const {
    std::string s = py::str(py::type::of(o).attr("__name__")).cast<std::string>();
    if (py::isinstance<py::tuple>(o)) s += Format(" of ", py::len(o));
    return s;
  }

  // obs -> the worker's buffer: numeric dtype, exactly the declared shape, finite values
  void WriteObs(const py::handle& obj, std::span<float> out, const char* where) {
    const py::array any = py::array::ensure(obj);
    if (!any) {
      FailInput("env '" + spec_.id + "': " + where + " returned an observation of type " + Describe(obj) +
                ", not an array");
    }
    const char kind = any.dtype().kind();
    if (kind == 'O') {
      FailInput("env '" + spec_.id + "': " + where + " returned an observation of type " + Describe(obj) +
                ", not a numeric array");
    }
    if (kind != 'f' && kind != 'i' && kind != 'u' && kind != 'b') {
      FailInput("env '" + spec_.id + "': " + where + " returned an observation of dtype " +
                py::str(any.dtype()).cast<std::string>() + "; observation_space needs a numeric one (float32)");
    }
    std::vector<py::ssize_t> shape(any.shape(), any.shape() + any.ndim());
    if (shape != obs_shape_) {
      FailInput("env '" + spec_.id + "': " + where + " returned an observation of shape " + ShapeText(shape) +
                ", observation_space has shape " + ShapeText(obs_shape_));
    }
    if (out.size() != obs_size_) throw InternalError(Format("observation buffer of ", out.size(), " floats"));
    const py::array_t<float, py::array::c_style | py::array::forcecast> a(any);
    std::memcpy(out.data(), a.data(), obs_size_ * sizeof(float));
    for (float v : out) {
      if (!std::isfinite(v)) FailInput("env '" + spec_.id + "': " + where + " returned a non-finite observation");
    }
  }

  // the first step after a restore without state: a fresh episode, the cut one truncated
  env::StepResult Restart(std::span<float> obs) {
    py::object result;
    try {
      result = reset_();
    } catch (py::error_already_set& e) {
      e.restore();
      Fail("reset()");
    }
    if (!py::isinstance<py::tuple>(result) || py::len(result) != 2) {
      FailInput("env '" + spec_.id + "': reset() must return (obs, info), got " + Describe(result));
    }
    WriteObs(py::tuple(result)[0], obs, "reset()");
    restart_ = false;
    env::StepResult r;
    r.truncated = true;
    return r;
  }

  const env::EnvSpec spec_;
  py::object env_;
  env::Space observation_space_;
  env::Space action_space_;
  py::object reset_, step_;  // the bound methods, looked up once
  std::vector<py::ssize_t> obs_shape_;
  size_t obs_size_ = 0;
  bool has_state_ = false;
  bool restart_ = false;         // restored without a state: the next Step starts anew
  mutable bool failed_ = false;  // a call raised: its state is no longer trusted
  const std::string state_name_;
};

// ---- registration ----

struct PythonRegistration {
  env::EnvSpec spec;
  PyObject* entry_point = nullptr;  // a strong reference, never released (see g_failure_*)
};
std::mutex g_registry_mu;  // guards g_registry
std::map<std::string, PythonRegistration> g_registry;

std::unique_ptr<env::Env> MakePythonEnv(const std::string& id) {
  Gil gil;
  PyObject* entry = nullptr;
  env::EnvSpec spec;
  {
    std::lock_guard<std::mutex> lock(g_registry_mu);
    const PythonRegistration& r = g_registry.at(id);
    entry = r.entry_point;
    spec = r.spec;
  }
  py::object made;
  try {
    py::object make = py::reinterpret_borrow<py::object>(entry);
    if (py::isinstance<py::str>(make)) {
      // "package.module:Attribute", as Gymnasium's entry points
      const std::string text = make.cast<std::string>();
      const size_t colon = text.find(':');
      if (colon == std::string::npos) FailInput("env '" + id + "': entry_point '" + text + "' is not 'module:attr'");
      make = py::module_::import(text.substr(0, colon).c_str()).attr(text.substr(colon + 1).c_str());
    }
    made = make();
  } catch (py::error_already_set& e) {
    e.restore();
    FailPython(id, "entry_point()");
  }
  try {
    return std::make_unique<PythonEnv>(spec, std::move(made));
  } catch (py::error_already_set& e) {
    e.restore();
    FailPython(id, "its spaces");
  }
}

void Register(const std::string& id, py::object entry_point, std::optional<int> max_episode_steps,
              std::optional<double> reward_threshold) {
  if (!py::isinstance<py::str>(entry_point) && !PyCallable_Check(entry_point.ptr())) {
    throw py::type_error("asyncrl.register('" + id + "'): entry_point must be a callable or 'module:attr'");
  }
  env::EnvSpec spec;
  spec.id = id;
  spec.max_episode_steps = max_episode_steps.value_or(0);
  spec.has_reward_threshold = reward_threshold.has_value();
  spec.reward_threshold = reward_threshold.value_or(0.0);
  if (max_episode_steps && *max_episode_steps < 1) {
    throw py::value_error(
        Format("asyncrl.register('", id, "'): max_episode_steps must be >= 1, got ", *max_episode_steps));
  }
  {
    // registered from Python before with the same limits: a new entry point (a notebook
    // cell run again); C++ ids, and other limits, are refused by env::Register
    std::lock_guard<std::mutex> lock(g_registry_mu);
    auto it = g_registry.find(id);
    if (it != g_registry.end() && it->second.spec.max_episode_steps == spec.max_episode_steps &&
        it->second.spec.has_reward_threshold == spec.has_reward_threshold &&
        it->second.spec.reward_threshold == spec.reward_threshold) {
      it->second.entry_point = entry_point.inc_ref().ptr();
      return;
    }
  }
  try {
    env::Register(spec, [id] { return MakePythonEnv(id); });
  } catch (const InputError& e) {
    throw py::value_error(e.what());
  }
  std::lock_guard<std::mutex> lock(g_registry_mu);
  g_registry[id] = PythonRegistration{spec, entry_point.inc_ref().ptr()};
}

}  // namespace

void ReapThreadStates() {
  std::vector<PyThreadState*> dead;
  {
    std::lock_guard<std::mutex> lock(g_dead_mu);
    dead.swap(g_dead);
  }
  for (PyThreadState* ts : dead) {
    PyThreadState_Clear(ts);
    PyThreadState_Delete(ts);
  }
}

void ClearEnvFailure() {
  ReapThreadStates();
  std::lock_guard<std::mutex> lock(g_failure_mu);
  Py_CLEAR(g_failure_type);
  Py_CLEAR(g_failure_value);
  Py_CLEAR(g_failure_tb);
}

bool RaiseEnvFailure() {
  std::lock_guard<std::mutex> lock(g_failure_mu);
  if (g_failure_type == nullptr) return false;
  PyErr_Restore(g_failure_type, g_failure_value, g_failure_tb);  // steals the references
  g_failure_type = g_failure_value = g_failure_tb = nullptr;
  return true;
}

void BindPythonEnvs(py::module_& m) {
  m.def("_register", &Register, py::arg("id"), py::arg("entry_point"), py::arg("max_episode_steps") = py::none(),
        py::arg("reward_threshold") = py::none());
  m.def(
      "_gil_wait",
      [](bool reset) {
        const int64_t n = reset ? g_gil_acquisitions.exchange(0) : g_gil_acquisitions.load();
        const int64_t ns = reset ? g_gil_wait_ns.exchange(0) : g_gil_wait_ns.load();
        return py::make_tuple(n, static_cast<double>(ns) * 1e-9);
      },
      py::arg("reset") = false,
      "(acquisitions, seconds waited) of the GIL by asyncrl's C++ threads (Python envs) since the last reset");
  m.def("_python_env_ids", [] {
    std::vector<std::string> ids;
    std::lock_guard<std::mutex> lock(g_registry_mu);
    for (const auto& [id, r] : g_registry) ids.push_back(id);
    return ids;
  });
}

}  // namespace asyncrl::python
