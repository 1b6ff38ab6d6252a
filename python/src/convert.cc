#include "convert.h"

#include <pybind11/stl.h>

#include <cmath>
#include <cstring>
#include <random>

#include "asyncrl/env/plugin.h"
#include "asyncrl/io/config.h"
#include "asyncrl/runtime/factory.h"
#include "asyncrl/util/error.h"

namespace py = pybind11;

namespace asyncrl::python {
namespace {

[[noreturn]] void BadAction(const std::string& shown, const env::Space& space, const std::string& id,
                            const std::string& expected) {
  throw InputError("action " + shown + " is not valid for the action space " + space.ToString() + " of " + id + " (" +
                   expected + ")");
}

std::string Shown(py::handle x) {
  std::string s = py::repr(x).cast<std::string>();
  constexpr std::size_t kMax = 80;
  if (s.size() > kMax) s = s.substr(0, kMax) + "...";
  return s;
}

}  // namespace

py::dict SpaceToDict(const env::Space& space) {
  py::dict d;
  if (space.discrete()) {
    d["kind"] = "discrete";
    d["n"] = space.n;
    return d;
  }
  const std::vector<py::ssize_t> shape = ShapeOf(space);
  py::array_t<float> low(shape);
  py::array_t<float> high(shape);
  std::copy(space.low.begin(), space.low.end(), low.mutable_data());
  std::copy(space.high.begin(), space.high.end(), high.mutable_data());
  d["kind"] = "box";
  d["shape"] = py::tuple(py::cast(shape));
  d["low"] = low;
  d["high"] = high;
  return d;
}

py::dict SpecToDict(const env::EnvSpec& spec) {
  py::dict d;
  d["id"] = spec.id;
  d["max_episode_steps"] = spec.max_episode_steps > 0 ? py::object(py::int_(spec.max_episode_steps)) : py::none();
  d["reward_threshold"] = spec.has_reward_threshold ? py::object(py::float_(spec.reward_threshold)) : py::none();
  d["render_fps"] = spec.render_fps;
  d["render_shape"] = py::make_tuple(spec.render_height, spec.render_width, 3);
  d["nominal_bound_elements"] = py::tuple(py::cast(spec.nominal_bound_elements));
  return d;
}

std::vector<py::ssize_t> ShapeOf(const env::Space& space) {
  if (space.discrete()) return {};
  return std::vector<py::ssize_t>(space.shape.begin(), space.shape.end());
}

int DiscreteAction(py::handle action, const env::Space& space, const std::string& id) {
  const std::string expected = "an integer in [0, " + std::to_string(space.n) + ")";
  py::object index = py::reinterpret_steal<py::object>(PyNumber_Index(action.ptr()));
  if (!index) {
    PyErr_Clear();
    // a one-element integer array, e.g. a policy's output of shape (1,)
    if (py::isinstance<py::array>(action)) {
      py::array a = py::reinterpret_borrow<py::array>(action);
      const char kind = a.dtype().kind();
      if (a.size() == 1 && (kind == 'i' || kind == 'u')) index = a.attr("item")();
    }
    if (!index) BadAction(Shown(action), space, id, expected);
  }
  int overflow = 0;
  const long long value = PyLong_AsLongLongAndOverflow(index.ptr(), &overflow);
  if (overflow != 0 || value < 0 || value >= space.n) BadAction(Shown(action), space, id, expected);
  return static_cast<int>(value);
}

void BoxAction(py::handle action, const env::Space& space, const std::string& id, std::vector<float>& out) {
  std::string shape_text;
  for (std::size_t i = 0; i < space.shape.size(); ++i) shape_text += (i ? ", " : "") + std::to_string(space.shape[i]);
  if (space.shape.size() == 1) shape_text += ",";
  const std::string expected = "a float array of shape (" + shape_text + "), finite values";
  py::array raw = py::array::ensure(action);
  if (!raw) {
    PyErr_Clear();
    BadAction(Shown(action), space, id, expected);
  }
  const char kind = raw.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u' && kind != 'b') BadAction(Shown(action), space, id, expected);
  auto values = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(raw);
  if (!values) {
    PyErr_Clear();
    BadAction(Shown(action), space, id, expected);
  }
  bool shape_ok = values.ndim() == static_cast<py::ssize_t>(space.shape.size());
  for (py::ssize_t d = 0; shape_ok && d < values.ndim(); ++d) shape_ok = values.shape(d) == space.shape[d];
  if (!shape_ok) BadAction(Shown(action), space, id, expected);
  const float* p = values.data();
  out.assign(p, p + values.size());
  for (const float v : out) {
    if (!std::isfinite(v)) BadAction(Shown(action), space, id, expected);
  }
}

py::array_t<uint8_t> FrameToArray(const cv::Mat& frame, const std::string& id) {
  ASYNCRL_CHECK(frame.type() == CV_8UC3, "the render of ", id, " is not CV_8UC3");
  py::array_t<uint8_t> image(
      {static_cast<py::ssize_t>(frame.rows), static_cast<py::ssize_t>(frame.cols), static_cast<py::ssize_t>(3)});
  const std::size_t row_bytes = static_cast<std::size_t>(frame.cols) * 3;
  for (int y = 0; y < frame.rows; ++y) std::memcpy(image.mutable_data(y, 0, 0), frame.ptr(y), row_bytes);
  return image;
}

uint64_t EntropySeed() {
  std::random_device device;
  const uint64_t high = device();
  const uint64_t low = device();
  return ((high << 32) | low) >> 1;  // 63 bits: a Python int on every platform
}

std::optional<uint64_t> SeedOf(py::handle seed) {
  if (seed.is_none()) return std::nullopt;
  const std::string expected = "seed: expected None or a non-negative integer, got " + Shown(seed);
  py::object index = py::reinterpret_steal<py::object>(PyNumber_Index(seed.ptr()));
  if (!index || py::isinstance<py::bool_>(seed)) {
    PyErr_Clear();
    throw InputError(expected);
  }
  const unsigned long long value = PyLong_AsUnsignedLongLong(index.ptr());
  if (PyErr_Occurred()) {
    PyErr_Clear();
    throw InputError(expected);
  }
  return value;
}

std::unique_ptr<env::Env> MakeEnvFromOverrides(const std::string& id, const std::vector<std::string>& overrides) {
  io::Config config;
  config.env.id = id;
  for (const std::string& o : overrides) {
    try {
      io::ApplyOverride(config, o);
    } catch (const InputError& e) {
      // the message without the CLI's "--set KEY=VALUE: " prefix (the keys were keyword arguments)
      const std::string prefix = "--set " + o + ": ";
      const std::string what = e.what();
      if (what.starts_with(prefix)) throw InputError(what.substr(prefix.size()));
      throw;
    }
  }
  io::Validate(config);
  if (!config.env.plugins.empty()) env::LoadPlugins(config.env.plugins);
  return runtime::MakeEnv(config);
}

}  // namespace asyncrl::python
