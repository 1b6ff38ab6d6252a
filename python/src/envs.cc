// _core.Env: one env behind the Gymnasium API; asyncrl/envs.py wraps it in asyncrl.make.
//
// The GIL is released while the env resets, steps and renders. Observations are new
// float32 arrays of the observation space's shape (Gymnasium envs return fresh arrays too);
// the env writes into them directly.
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <cstring>
#include <optional>

#include "asyncrl/util/error.h"
#include "bindings.h"
#include "convert.h"

namespace py = pybind11;

namespace asyncrl::python {
namespace {

class PyEnv {
 public:
  explicit PyEnv(std::unique_ptr<env::Env> env)
      : env_(std::move(env)), id_(env_->spec().id), obs_shape_(ShapeOf(env_->observation_space())) {}

  // (obs, info). The first reset without a seed seeds from the OS's entropy (Gymnasium's
  // rule); later ones continue the env's RNG.
  py::tuple Reset(py::handle seed_arg) {
    std::optional<uint64_t> seed = SeedOf(seed_arg);
    if (!seed && !seeded_) seed = EntropySeed();
    Busy busy(*this);
    py::array_t<float> obs(obs_shape_);
    const std::span<float> out(obs.mutable_data(), static_cast<std::size_t>(obs.size()));
    {
      py::gil_scoped_release release;
      env_->Reset(seed, out);
    }
    seeded_ = true;
    in_episode_ = true;
    return py::make_tuple(std::move(obs), py::dict());
  }

  // (obs, reward, terminated, truncated, info)
  py::tuple Step(py::handle action_arg) {
    if (!in_episode_) {
      throw std::runtime_error(id_ + ": step() " + (seeded_ ? "after the episode ended" : "before reset()") +
                               "; call reset() first");
    }
    const env::Space& space = env_->action_space();
    env::Action action;
    if (space.discrete()) {
      action.index = DiscreteAction(action_arg, space, id_);
    } else {
      BoxAction(action_arg, space, id_, action_values_);
      action.values = action_values_;
    }
    Busy busy(*this);
    py::array_t<float> obs(obs_shape_);
    const std::span<float> out(obs.mutable_data(), static_cast<std::size_t>(obs.size()));
    env::StepResult r;
    {
      py::gil_scoped_release release;
      r = env_->Step(action, out);
    }
    if (r.done()) in_episode_ = false;
    return py::make_tuple(std::move(obs), r.reward, r.terminated, r.truncated, py::dict());
  }

  // the current state as an H x W x 3 uint8 RGB array
  py::array_t<uint8_t> Render() {
    if (!seeded_) throw std::runtime_error(id_ + ": render() before reset(); call reset() first");
    Busy busy(*this);
    {
      py::gil_scoped_release release;
      env_->RenderInto(frame_);
    }
    return FrameToArray(frame_, id_);
  }

  py::bytes SaveState() {
    Busy busy(*this);
    const std::vector<uint8_t> bytes = env_->SaveState();
    return py::bytes(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  }

  // Continues from a state of save_state(); the episode it was saved in continues.
  void RestoreState(const py::bytes& state) {
    Busy busy(*this);
    const std::string_view view(state);
    env_->RestoreState(std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(view.data()), view.size()));
    seeded_ = true;
    in_episode_ = true;
  }

  void Close() {
    Busy busy(*this);
    closed_ = true;
  }

  const env::Env& env() const { return *env_; }
  bool closed() const { return closed_; }

 private:
  // One call at a time (checked under the GIL, so two Python threads sharing an env get an
  // error rather than a data race), none after close().
  class Busy {
   public:
    explicit Busy(PyEnv& e) : e_(e) {
      if (e_.closed_) throw std::runtime_error(e_.id_ + ": the env is closed");
      if (e_.busy_) throw std::runtime_error(e_.id_ + ": the env is in use by another thread");
      e_.busy_ = true;
    }
    ~Busy() { e_.busy_ = false; }
    Busy(const Busy&) = delete;
    Busy& operator=(const Busy&) = delete;

   private:
    PyEnv& e_;
  };

  std::unique_ptr<env::Env> env_;
  std::string id_;
  std::vector<py::ssize_t> obs_shape_;
  std::vector<float> action_values_;  // a Box action's values
  cv::Mat frame_;                     // Render's buffer
  bool seeded_ = false;               // reset at least once
  bool in_episode_ = false;           // reset and not yet terminated or truncated
  bool busy_ = false;
  bool closed_ = false;
};

}  // namespace

void BindEnvs(py::module_& m) {
  py::class_<PyEnv>(m, "Env", "One asyncrl env (asyncrl.make wraps it in the Gymnasium API)")
      .def("reset", &PyEnv::Reset, py::arg("seed") = py::none(), "-> (obs, info)")
      .def("step", &PyEnv::Step, py::arg("action"), "-> (obs, reward, terminated, truncated, info)")
      .def("render", &PyEnv::Render, "-> H x W x 3 uint8 RGB array")
      .def("save_state", &PyEnv::SaveState)
      .def("restore_state", &PyEnv::RestoreState, py::arg("state"))
      .def("close", &PyEnv::Close)
      .def_property_readonly("closed", &PyEnv::closed)
      .def_property_readonly("id", [](const PyEnv& e) { return e.env().spec().id; })
      .def_property_readonly("spec", [](const PyEnv& e) { return SpecToDict(e.env().spec()); })
      .def_property_readonly("observation_space",
                             [](const PyEnv& e) { return SpaceToDict(e.env().observation_space()); })
      .def_property_readonly("action_space", [](const PyEnv& e) { return SpaceToDict(e.env().action_space()); });

  m.def(
      "make_env",
      [](const std::string& id, const std::vector<std::string>& overrides) {
        return std::make_unique<PyEnv>(MakeEnvFromOverrides(id, overrides));
      },
      py::arg("id"), py::arg("overrides") = std::vector<std::string>{},
      "the env `id` with the env.* config overrides (\"env.pixels=true\") applied");
  m.def("registered_ids", &env::RegisteredIds, "every registered env id, in registration order");
  m.def(
      "spec_of", [](const std::string& id) { return SpecToDict(env::SpecOf(id)); }, py::arg("id"));
}

}  // namespace asyncrl::python
