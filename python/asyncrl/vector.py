"""asyncrl.vector.make: num_envs asyncrl envs stepped by C++ threads, Gymnasium 1.x VectorEnv API.

    envs = asyncrl.vector.make("CartPole-v1", num_envs=16, num_threads=2, seed=0)
    obs, info = envs.reset()                                # obs: (16, 4) float32
    obs, rewards, terminations, truncations, info = envs.step(actions)   # actions: (16,) ints

    envs.send(actions)          # the envs step on the pool threads ...
    ...                         # ... while Python computes something else
    obs, rewards, terminations, truncations, info = envs.recv()

Autoreset (docs/PYTHON.md has the step-by-step table):
  "next_step" (Gymnasium's default): an env whose episode ended on step t is reset on step t+1
      instead of being stepped (its action is ignored); step t+1 returns the new episode's first
      observation with reward 0 and terminated = truncated = False.
  "same_step": the env is reset within step t; step t returns the new episode's first
      observation, terminated/truncated of the ended episode, its last observation in
      info["final_obs"][i] with info["_final_obs"][i] True (and info["final_info"] = {},
      info["_final_info"] the same mask). info holds these keys only on steps where an env ended.

Seeds: reset(seed=s) seeds env i with s + i; a list seeds env i with seed[i]; reset() without a
seed continues each env's RNG, except the first reset, which uses make's seed (s + i) or, when
make had none, OS entropy.
"""

from __future__ import annotations

import numpy as np

from . import _core
from . import spaces
from .envs import _make_spec, format_override

try:  # pragma: no cover - gymnasium is not a Debian package; this path is untested here
    import gymnasium as _gym
    import gymnasium.vector as _gym_vector
except ImportError:
    _gym = None
    _gym_vector = None

__all__ = ["make", "VectorEnv", "AUTORESET_MODES"]

AUTORESET_MODES = ("next_step", "same_step")

_Base = _gym_vector.VectorEnv if _gym_vector is not None else object


def _autoreset_metadata(mode: str):
    if _gym_vector is not None and hasattr(_gym_vector, "AutoresetMode"):  # pragma: no cover
        return _gym_vector.AutoresetMode.NEXT_STEP if mode == "next_step" else _gym_vector.AutoresetMode.SAME_STEP
    return mode


class VectorEnv(_Base):
    """num_envs envs of one id, stepped by num_threads C++ threads with the GIL released.

    Attributes: num_envs, num_threads, autoreset_mode ("next_step" | "same_step"), copy,
    single_observation_space, single_action_space, observation_space and action_space (batched:
    Box (num_envs, ...) and MultiDiscrete([n] * num_envs) or Box (num_envs, ...)), spec, metadata.
    Arrays: observations (num_envs, *obs_shape) float32, rewards (num_envs,) float64,
    terminations and truncations (num_envs,) bool. With copy=True (the default, as Gymnasium)
    each call returns new arrays; with copy=False the arrays the envs write into, which the
    next reset/step/recv overwrites (no allocation per step).
    """

    def __init__(self, core, autoreset_mode: str, copy: bool, options: dict):
        self._core = core
        self.num_envs = core.num_envs
        self.num_threads = core.num_threads
        self.autoreset_mode = autoreset_mode
        self.copy = copy
        self.single_observation_space = spaces.from_core(core.observation_space)
        self.single_action_space = spaces.from_core(core.action_space)
        self.observation_space = spaces.batch(self.single_observation_space, self.num_envs)
        self.action_space = spaces.batch(self.single_action_space, self.num_envs)
        core_spec = core.spec
        self.spec = _make_spec(core_spec, options)
        self.metadata = {
            "render_modes": ["rgb_array"],
            "render_fps": core_spec["render_fps"],
            "autoreset_mode": _autoreset_metadata(autoreset_mode),
        }
        self.render_mode = "rgb_array"
        self.closed = False
        # straight to C++: no Python frame per step (the methods below document them)
        self.step = core.step
        self.send = core.send
        self.recv = core.recv

    def reset(self, *, seed=None, options=None):
        """Resets every env -> (observations, info). seed: None, an int (env i gets seed + i) or
        a list of num_envs ints/None. options is accepted and ignored."""
        return self._core.reset(seed, options)

    def step(self, actions):  # replaced per instance by the C++ method
        """actions (num_envs,) ints or (num_envs, *action_shape) floats -> (observations, rewards,
        terminations, truncations, info)."""
        return self._core.step(actions)

    def send(self, actions):  # replaced per instance by the C++ method
        """Starts a step on the pool threads and returns at once; recv() returns its results."""
        self._core.send(actions)

    def recv(self):  # replaced per instance by the C++ method
        """Waits for the step send() started -> (observations, rewards, terminations, truncations, info)."""
        return self._core.recv()

    def render(self):
        """A tuple of num_envs H x W x 3 uint8 frames."""
        return self._core.render()

    def close(self, **kwargs):
        """Stops the threads (waiting for a pending send). Idempotent."""
        if not self.closed:
            self._core.close()
            self.closed = True

    @property
    def unwrapped(self):
        return self

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass

    def __repr__(self):
        return f"<asyncrl VectorEnv {self.spec.id} x{self.num_envs}, {self.num_threads} threads, {self.autoreset_mode}>"


def make(
    id: str,
    /,
    num_envs: int,
    num_threads: int | None = None,
    seed: int | None = None,
    autoreset: str = "next_step",
    copy: bool = True,
    inline_below_us: float = 5.0,
    **options,
) -> VectorEnv:
    """num_envs envs of `id` (options: the env.* config keys, as for asyncrl.make), stepped by
    num_threads C++ threads, the calling one included (None: min(num_envs, cores)). seed: the
    first reset's seed when it is given none (env i gets seed + i). autoreset: "next_step" or
    "same_step". copy: see VectorEnv. inline_below_us: step() runs a batch that takes less than
    this many microseconds on the calling thread alone (a hand-over to the other threads would
    cost more than it saves; measured every 256 steps); 0: always use every thread.
    """
    if autoreset not in AUTORESET_MODES:
        raise ValueError(f"autoreset: {autoreset!r} is not one of {', '.join(AUTORESET_MODES)}")
    if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)):
        raise ValueError(f"num_envs: expected an int >= 1, got {num_envs!r}")
    if num_threads is not None and (isinstance(num_threads, bool) or not isinstance(num_threads, (int, np.integer))):
        raise ValueError(f"num_threads: expected None or an int >= 1, got {num_threads!r}")
    if "id" in options:
        raise ValueError("env.id: pass the id as make's first argument, not as an option")
    overrides = [format_override("env." + key, value) for key, value in options.items()]
    core = _core.VectorEnv(
        id, overrides, int(num_envs), None if num_threads is None else int(num_threads),
        autoreset == "same_step", bool(copy), seed, float(inline_below_us),
    )
    return VectorEnv(core, autoreset, bool(copy), options)
