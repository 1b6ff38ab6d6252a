"""asyncrl.make: the C++ envs behind the Gymnasium API.

    env = asyncrl.make("CartPole-v1")
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

Options are the env.* config keys (docs/CONFIG.md): asyncrl.make("CartPole-v1", pixels=True),
asyncrl.make("LunarLander-v3", gravity=-5.0, enable_wind=True). With gymnasium importable the
env is a gymnasium.Env and its spaces gymnasium.spaces; without it the same API, duck-typed.
"""

from __future__ import annotations

import json
import math
import numbers
from dataclasses import dataclass, field

import numpy as np

from . import _core
from . import spaces

try:  # pragma: no cover - gymnasium is not a Debian package; this path is untested here
    import gymnasium as _gym
except ImportError:
    _gym = None

__all__ = ["make", "registered_ids", "AsyncrlEnv", "EnvSpec", "format_override"]


def _yaml_value(key: str, value) -> str:
    """value as the YAML scalar or flow sequence a "key=value" config override takes."""
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        v = float(value)
        if math.isnan(v):
            return ".nan"
        if math.isinf(v):
            return ".inf" if v > 0 else "-.inf"
        return repr(v)
    if isinstance(value, str):
        return json.dumps(value)  # a YAML double-quoted scalar: "true" stays a string
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_yaml_value(key, v) for v in value) + "]"
    raise ValueError(f"{key}: cannot pass a value of type {type(value).__name__} ({value!r})")


def format_override(key: str, value) -> str:
    """The config override "key=value" (key a dotted path such as env.pixels) for a Python value.

    bool -> true/false, int, float (nan/inf as .nan/.inf), str (quoted), list/tuple of those;
    anything else is a ValueError naming the key.
    """
    return f"{key}={_yaml_value(key, value)}"


def registered_ids() -> list:
    """Every registered env id, in registration order (as `asyncrl envs` lists them)."""
    return list(_core.registered_ids())


@dataclass
class EnvSpec:
    """What asyncrl.make(id) was built from: the registry's spec plus the options passed."""

    id: str
    entry_point: str = "asyncrl:make"
    reward_threshold: float | None = None
    max_episode_steps: int | None = None
    kwargs: dict = field(default_factory=dict)
    render_fps: float = 30.0
    nominal_bound_elements: tuple = ()


def _make_spec(core_spec: dict, options: dict):
    if _gym is not None:  # pragma: no cover
        return _gym.envs.registration.EnvSpec(
            id=core_spec["id"],
            entry_point="asyncrl:make",
            reward_threshold=core_spec["reward_threshold"],
            max_episode_steps=core_spec["max_episode_steps"],
            kwargs=dict(options),
        )
    return EnvSpec(
        id=core_spec["id"],
        reward_threshold=core_spec["reward_threshold"],
        max_episode_steps=core_spec["max_episode_steps"],
        kwargs=dict(options),
        render_fps=core_spec["render_fps"],
        nominal_bound_elements=tuple(core_spec["nominal_bound_elements"]),
    )


_Base = _gym.Env if _gym is not None else object


class AsyncrlEnv(_Base):
    """One asyncrl env with the Gymnasium API (make one with asyncrl.make).

    reset(seed=None, options=None) -> (obs, info); step(action) -> (obs, reward, terminated,
    truncated, info); render() -> H x W x 3 uint8; observation_space, action_space, spec,
    unwrapped, close(), save_state() -> bytes, restore_state(bytes). Observations are new
    float32 arrays of observation_space.shape. A Discrete action is an int (or numpy integer,
    or one-element integer array) in [0, n); a Box action an array of action_space.shape with
    finite values (values outside [low, high] are clipped by the env, as Gymnasium's envs do).
    A bad action is a ValueError naming the env; step() after the episode ended without a
    reset() is a RuntimeError. The first reset() without a seed seeds from OS entropy.
    """

    def __init__(self, core, options=None, render_mode="rgb_array"):
        self._core = core
        core_spec = core.spec
        self.observation_space = spaces.from_core(core.observation_space)
        self.action_space = spaces.from_core(core.action_space)
        self.spec = _make_spec(core_spec, options or {})
        self.metadata = {"render_modes": ["rgb_array"], "render_fps": core_spec["render_fps"]}
        self.render_mode = render_mode
        self.reward_range = (-math.inf, math.inf)
        # step goes straight to C++: no Python frame per step (the method below documents it)
        self.step = core.step

    def reset(self, *, seed=None, options=None):
        """Starts an episode -> (obs, info). options is accepted and ignored (no env takes any)."""
        if _gym is not None and seed is not None:  # pragma: no cover
            super().reset(seed=seed)  # seeds self.np_random as gymnasium.Env does
        return self._core.reset(seed)

    def step(self, action):  # replaced per instance by the C++ method in __init__
        """-> (obs, reward, terminated, truncated, info)."""
        return self._core.step(action)

    def render(self):
        """The current state as an H x W x 3 uint8 RGB array."""
        return self._core.render()

    def close(self):
        """Frees nothing yet (the env is freed with the object); later calls raise RuntimeError."""
        if not self._core.closed:
            self._core.close()

    def save_state(self) -> bytes:
        """The env's full state (physics, RNG, step counters); restore_state(bytes) continues from it."""
        return self._core.save_state()

    def restore_state(self, state: bytes) -> None:
        """Continues from save_state()'s bytes of an env of the same id (ValueError otherwise)."""
        self._core.restore_state(state)

    @property
    def unwrapped(self):
        return self

    @property
    def np_random(self):
        if _gym is not None:  # pragma: no cover
            return super().np_random
        if getattr(self, "_np_random", None) is None:
            self._np_random = np.random.default_rng()
        return self._np_random

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def __repr__(self):
        return f"<AsyncrlEnv {self.spec.id}>"

    def __str__(self):
        return self.__repr__()


def make(id: str, /, render_mode: str | None = None, **options) -> AsyncrlEnv:
    """The registered env `id` with the env.* config keys in options (pixels=True, gravity=-5.0,
    max_episode_steps=200, ...). An unknown id or key is a ValueError naming the nearest one.
    render_mode may be None or "rgb_array" (render() always returns the RGB array).
    """
    if render_mode not in (None, "rgb_array"):
        raise ValueError(f"render_mode: {render_mode!r} is not supported (None or 'rgb_array')")
    if "id" in options:
        raise ValueError("env.id: pass the id as make's first argument, not as an option")
    overrides = [format_override("env." + key, value) for key, value in options.items()]
    core = _core.make_env(id, overrides)
    return AsyncrlEnv(core, options, render_mode or "rgb_array")
