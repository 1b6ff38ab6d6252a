"""Training from Python: asyncrl.train, asyncrl.resume, asyncrl.evaluate, asyncrl.register.

These bind the C++ trainer itself (runtime::Train, Resume, Evaluate): the run directory
they write is the one `asyncrl train` writes, config.yaml, metrics.csv, episodes.csv,
summary.json and checkpoints/ included, and the GIL is released while the workers train.
See docs/PYTHON.md for the reference.
"""

import json
import math
import os

from . import _core

__all__ = ["train", "resume", "evaluate", "register"]

# the keys `asyncrl resume` lets change, and the _core._resume argument each sets
_RESUME_KEYS = {
    "runtime.max_steps": "max_steps",
    "runtime.max_seconds": "max_seconds",
    "runtime.target_return": "target_return",
    "runtime.threads": "threads",
}


def _yaml_scalar(value, in_list=False):
    """One value as the CLI's --set reads it (a YAML scalar or flow sequence)."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return ".nan"
        if math.isinf(value):
            return ".inf" if value > 0 else "-.inf"
        return repr(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_yaml_scalar(v, True) for v in value) + "]"
    if hasattr(value, "item") and callable(value.item):  # a numpy scalar
        return _yaml_scalar(value.item(), in_list)
    if isinstance(value, os.PathLike):
        value = os.fspath(value)
    if isinstance(value, str):
        # --set takes a string key's value verbatim; inside a sequence it must be quoted
        return json.dumps(value) if in_list else value
    raise TypeError(f"config value {value!r}: expected a number, bool, string, None or list")


def _flatten(mapping, prefix=""):
    """{"a3c": {"t_max": 5}, "runtime.threads": 2} -> ["a3c.t_max=5", "runtime.threads=2"]."""
    out = []
    for key, value in mapping.items():
        if not isinstance(key, str):
            raise TypeError(f"config key {key!r}: expected a string")
        path = prefix + key
        if isinstance(value, dict):
            out.extend(_flatten(value, path + "."))
        else:
            out.append(f"{path}={_yaml_scalar(value)}")
    return out


def _read_summary(run_dir):
    with open(os.path.join(run_dir, "summary.json"), encoding="utf-8") as f:
        summary = json.load(f)
    summary["run_dir"] = run_dir
    return summary


def train(config=None, *, callback=None, run_dir=None, console="auto", report=True, **overrides):
    """Trains like `asyncrl train CONFIG` and returns summary.json's content (plus "run_dir").

    config: a YAML file (str or path), a dict of the same keys (nested, or dotted keys), or
        None for the defaults. overrides: more keys, dotted (``**{"runtime.threads": 4}``)
        or nested (``runtime={"threads": 4}``), applied after the config in order, as
        ``--set``. A bad key or value raises ValueError with the CLI's message.
    callback: called on this thread with each metrics.csv row (a dict: column -> number)
        once per log interval (runtime.log_every_s); returning False stops the run
        (stop_reason "callback", a checkpoint written). An exception in it stops the run
        the same way and is raised once the run has ended.
    run_dir: the run directory (default: runtime.run_dir, else runs/<config name>-<UTC time>).
    console: auto, live, plain or quiet: the status line, as the CLI's --plain / --quiet.
    report: also draw curves.png and report.md, as the CLI does.

    Ctrl-C (SIGINT) or SIGTERM writes a checkpoint and raises KeyboardInterrupt (on the
    main thread; the previous handlers are restored first). An exception raised by a
    Python env (asyncrl.register) is raised as itself, its traceback included.
    """
    path = ""
    assignments = []
    if config is None:
        pass
    elif isinstance(config, dict):
        assignments += _flatten(config)
    elif isinstance(config, (str, os.PathLike)):
        path = os.fspath(config)
    else:
        raise TypeError(f"config: expected a YAML path, a dict or None, got {type(config).__name__}")
    assignments += _flatten(overrides)
    run_dir = _core._train(path, assignments, os.fspath(run_dir) if run_dir else "", console, callback, report)
    return _read_summary(run_dir)


def _flat_dict(mapping, prefix=""):
    out = {}
    for key, value in mapping.items():
        if isinstance(value, dict):
            out.update(_flat_dict(value, prefix + key + "."))
        else:
            out[prefix + key] = value
    return out


def resume(run_dir, *, callback=None, console="auto", report=True, **overrides):
    """Continues a stopped run like `asyncrl resume RUN_DIR`; returns the new summary.json.

    overrides: only the run-length keys runtime.max_steps, runtime.max_seconds,
    runtime.target_return and runtime.threads (dotted or nested), as `asyncrl resume`'s
    flags; everything else comes from the newest valid checkpoint. callback, console and
    report as for train().
    """
    args = {v: None for v in _RESUME_KEYS.values()}
    for key, value in _flat_dict(overrides).items():
        if key not in _RESUME_KEYS:
            raise ValueError(
                f"{key}: cannot change on resume (only {', '.join(_RESUME_KEYS)} may)")
        args[_RESUME_KEYS[key]] = value
    run_dir = os.fspath(run_dir)
    _core._resume(run_dir, args["max_steps"], args["max_seconds"], args["target_return"], args["threads"],
                  console, callback, report)
    return _read_summary(run_dir)


def evaluate(run_dir, episodes=30, policy="greedy", *, seed=0, epsilon=0.0, noop_max=-1, video=None,
             json_path=None):
    """Plays `episodes` episodes like `asyncrl eval` and returns eval.json's content.

    run_dir: a run directory (its newest valid checkpoint; eval.json is written there) or
    a checkpoint file. policy: "greedy" (argmax / the Gaussian mean), "sample" or
    "random". seed: episode i starts from a seed derived from it. epsilon: a random
    action with this probability. noop_max: -1 keeps the config's no-op starts. video:
    a file for the first episode. json_path: where to write eval.json instead.
    """
    text = _core._evaluate(os.fspath(run_dir), int(episodes), policy, int(seed), float(epsilon), int(noop_max),
                           os.fspath(video) if video else "", os.fspath(json_path) if json_path else "")
    return json.loads(text)


def register(id, entry_point, max_episode_steps=None, reward_threshold=None):
    """Registers a Python env under `id` for asyncrl.train (and asyncrl.make).

    entry_point: a callable returning a Gymnasium-style env, or "module:attr". The env needs
    reset(seed=None) -> (obs, info), step(action) -> (obs, reward, terminated, truncated,
    info), an observation_space with shape/low/high (a Box) and an action_space with n
    (Discrete) or shape/low/high (Box); gymnasium itself is not needed. Every worker
    builds its own instance and takes the GIL only inside reset/step. With
    save_state() -> bytes and restore_state(bytes) a resumed run continues the env's
    episode exactly; without, the env restarts its episode on resume.
    max_episode_steps: the time limit (None: none); reward_threshold: the mean100 that
    counts as solved (runtime.target_return auto).
    Registering an id again from Python with the same limits replaces its entry point.
    """
    _core._register(id, entry_point, max_episode_steps, reward_threshold)
