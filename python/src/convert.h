// Conversions between the env types of the C++ library and Python objects, shared by the
// single env (envs.cc) and the vector env (vector.cc). Bad input throws asyncrl::InputError,
// which the module turns into ValueError (module.cc).
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "asyncrl/env/env.h"

namespace asyncrl::python {

// {"kind": "discrete", "n": n} or {"kind": "box", "shape": (..), "low": float32 array,
// "high": float32 array}: what asyncrl/spaces.py builds its spaces from.
pybind11::dict SpaceToDict(const env::Space& space);
// The spec fields Python shows: id, max_episode_steps (None: no limit), reward_threshold
// (None: none), render_fps, render_shape (H, W, 3), nominal_bound_elements.
pybind11::dict SpecToDict(const env::EnvSpec& spec);
// The numpy shape of one element of a Box space (Discrete: ()).
std::vector<pybind11::ssize_t> ShapeOf(const env::Space& space);

// The index of a Discrete action: a Python int, a numpy integer or a 0-d / one-element
// integer array in [0, n). Anything else is an InputError naming the env and the space.
int DiscreteAction(pybind11::handle action, const env::Space& space, const std::string& id);
// The values of a Box action: a numeric array-like of exactly the space's shape, every value
// finite, written into `out` (resized). Values outside [low, high] are passed on: the env
// clips them as Gymnasium's envs do.
void BoxAction(pybind11::handle action, const env::Space& space, const std::string& id, std::vector<float>& out);

// An RGB CV_8UC3 image (Env::Render) as a new H x W x 3 uint8 array.
pybind11::array_t<uint8_t> FrameToArray(const cv::Mat& frame, const std::string& id);

// A seed from the operating system's entropy, for a first reset without a seed (as
// Gymnasium seeds an unseeded env).
uint64_t EntropySeed();
// A Python seed (a non-negative int) as uint64; None is nullopt. Anything else is an InputError.
std::optional<uint64_t> SeedOf(pybind11::handle seed);

// One env as asyncrl.make builds it: the env.* config keys (as "env.key=value" overrides,
// formatted by asyncrl/envs.py) applied to a default config, then runtime::MakeEnv.
std::unique_ptr<env::Env> MakeEnvFromOverrides(const std::string& id, const std::vector<std::string>& overrides);

}  // namespace asyncrl::python
