"""asyncrl.register: Python envs trained by the C++ workers."""

import json
import os
import threading

import numpy as np
import pytest

import asyncrl
import pycartpole
from pytrain_runs import CARTPOLE_A3C


@pytest.fixture(scope="module", autouse=True)
def registered():
    # at run time, not import time: test_envs.py runs its contract over the ids registered
    # when it is collected, the built-ins
    asyncrl.register("test/PyCartPole-v1", pycartpole.PyCartPole, max_episode_steps=500, reward_threshold=475.0)
    asyncrl.register("test/PyCartPoleState-v1", pycartpole.PyCartPoleWithState, max_episode_steps=500)


def run(tmp_path, env_id, name="run", **runtime):
    options = {"threads": 2, "max_steps": 5000, "log_every_s": 0.2}
    options.update(runtime)
    return asyncrl.train(CARTPOLE_A3C, run_dir=tmp_path / name, console="quiet", report=False,
                         env={"id": env_id}, runtime=options, checkpoint={"every_steps": 1000})


def test_a_pure_python_cartpole_learns(tmp_path):
    # the full claim (mean100 475) is scripts/bench_python_train.sh's; here a short version
    s = run(tmp_path, "test/PyCartPole-v1", max_steps=3_000_000, max_seconds=40, target_return=300, seed=1)
    assert s["solved"], s
    assert s["final_mean_return_100"] >= 300
    assert s["env_id"] == "test/PyCartPole-v1"
    policy = asyncrl.load_policy(tmp_path / "run")
    assert policy.info["env_id"] == "test/PyCartPole-v1"
    # evaluate plays the Python env on this thread (GIL released, taken per step)
    e = asyncrl.evaluate(tmp_path / "run", episodes=3)
    assert e["env_id"] == "test/PyCartPole-v1" and len(e["returns"]) == 3 and e["mean_return"] > 50


def test_each_worker_steps_its_own_instance_on_one_thread(tmp_path):
    seen = {}  # instance -> the threads that stepped it
    lock = threading.Lock()

    class Recording(pycartpole.PyCartPole):
        def step(self, action):
            with lock:
                seen.setdefault(id(self), set()).add(threading.get_ident())
            return super().step(action)

    asyncrl.register("test/Recording-v1", Recording, max_episode_steps=500)
    run(tmp_path, "test/Recording-v1", threads=3)
    assert len(seen) == 3
    assert all(len(t) == 1 for t in seen.values())
    assert len(set().union(*seen.values())) == 3
    assert threading.get_ident() not in set().union(*seen.values())


def test_an_exception_in_the_env_is_raised_as_itself_and_keeps_the_newest_checkpoint(tmp_path):
    class Failing(pycartpole.PyCartPole):
        steps = 0

        def step(self, action):
            Failing.steps += 1
            if Failing.steps > 4000:
                raise ArithmeticError("the env failed")
            return super().step(action)

    asyncrl.register("test/Failing-v1", Failing, max_episode_steps=500)
    with pytest.raises(ArithmeticError, match="the env failed") as e:
        run(tmp_path, "test/Failing-v1", max_steps=10**9)
    # the original traceback, down to the env's own line
    assert any(frame.name == "step" for frame in e.traceback)
    with open(tmp_path / "run" / "summary.json") as f:
        summary = json.load(f)
    assert summary["stop_reason"] == "error"
    assert "Traceback" in summary["error"] and "ArithmeticError: the env failed" in summary["error"]
    # the checkpoints are whole: the newest loads and the run resumes (the env restarts)
    assert os.path.isfile(summary["last_checkpoint"])
    asyncrl.load_policy(tmp_path / "run")
    Failing.steps = -10**9
    resumed = asyncrl.resume(tmp_path / "run", console="quiet", report=False,
                             **{"runtime.max_steps": summary["global_steps"] + 2000})
    assert resumed["stop_reason"] == "max_steps"


@pytest.mark.parametrize("bad,message", [
    (lambda o: o[:3], r"step\(\) returned an observation of shape \(3,\), observation_space has shape \(4,\)"),
    (lambda o: o.astype(str), r"step\(\) returned an observation of dtype <U\d+; observation_space needs a numeric"),
    (lambda o: None, r"step\(\) returned an observation of type NoneType, not a numeric array"),
])
def test_a_wrong_observation_is_a_value_error_naming_the_id(tmp_path, bad, message):
    class Bad(pycartpole.PyCartPole):
        def step(self, action):
            obs, r, terminated, truncated, info = super().step(action)
            return bad(obs), r, terminated, truncated, info

    asyncrl.register("test/BadObs-v1", Bad, max_episode_steps=500)
    with pytest.raises(ValueError, match="env 'test/BadObs-v1': " + message):
        run(tmp_path, "test/BadObs-v1")


def test_a_wrong_api_is_a_value_error_naming_the_id(tmp_path):
    class OldGym(pycartpole.PyCartPole):
        def step(self, action):
            return super().step(action)[:3] + ({},)

    class ObsOnlyReset(pycartpole.PyCartPole):
        def reset(self, seed=None, options=None):
            return super().reset(seed)[0]

    class NoSpaces:
        observation_space = None
        action_space = None

    asyncrl.register("test/OldGym-v1", OldGym)
    asyncrl.register("test/ObsOnlyReset-v1", ObsOnlyReset)
    asyncrl.register("test/NoSpaces-v1", NoSpaces)
    with pytest.raises(ValueError, match=r"'test/OldGym-v1': step\(\) must return .* got tuple of 4"):
        run(tmp_path, "test/OldGym-v1", "a")
    with pytest.raises(ValueError, match=r"'test/ObsOnlyReset-v1': reset\(\) must return \(obs, info\)"):
        run(tmp_path, "test/ObsOnlyReset-v1", "b")
    with pytest.raises(ValueError, match="'test/NoSpaces-v1': observation_space is missing"):
        run(tmp_path, "test/NoSpaces-v1", "c")
    assert not (tmp_path / "c").exists()  # found before the run directory is made


def test_an_entry_point_that_raises_is_raised_as_itself(tmp_path):
    def broken():
        raise LookupError("no such level")

    asyncrl.register("test/Broken-v1", broken)
    with pytest.raises(LookupError, match="no such level"):
        run(tmp_path, "test/Broken-v1")


def test_resume_continues_an_env_with_state_and_restarts_one_without(tmp_path):
    for env_id in ("test/PyCartPoleState-v1", "test/PyCartPole-v1"):
        name = env_id.split("/")[1]
        first = run(tmp_path, env_id, name, max_steps=3000)
        second = asyncrl.resume(tmp_path / name, console="quiet", report=False, **{"runtime.max_steps": 6000})
        assert second["resumed"] and second["global_steps"] >= 6000 > first["global_steps"]


def test_register_rules():
    asyncrl.register("test/PyCartPole-v1", pycartpole.PyCartPole, max_episode_steps=500, reward_threshold=475.0)
    with pytest.raises(ValueError, match="already registered"):
        asyncrl.register("test/PyCartPole-v1", pycartpole.PyCartPole, max_episode_steps=200)
    with pytest.raises(ValueError, match="already registered"):
        asyncrl.register("CartPole-v1", pycartpole.PyCartPole)
    with pytest.raises(TypeError, match="entry_point"):
        asyncrl.register("test/NotCallable-v1", 42)
    with pytest.raises(ValueError, match="max_episode_steps"):
        asyncrl.register("test/NoLimit-v1", pycartpole.PyCartPole, max_episode_steps=0)


def test_a_string_entry_point_is_imported(tmp_path):
    asyncrl.register("test/ByName-v1", "pycartpole:PyCartPole", max_episode_steps=100)
    s = run(tmp_path, "test/ByName-v1", max_steps=1000)
    assert s["global_steps"] >= 1000
    assert np.isfinite(s["steps_per_s"])


def test_a_vector_env_of_python_envs_steps_and_is_freed_from_python():
    # asyncrl.vector over a registered Python env: its pool threads take the GIL for each
    # env's step (python_env.cc's Gil), and the env is freed from Python without a hang
    import gc

    envs = asyncrl.vector.make("test/PyCartPole-v1", 4, num_threads=2, seed=0)
    obs, _ = envs.reset()
    assert obs.shape == (4, 4)
    ended = 0
    for _ in range(40):  # pushed one way: every episode ends within ~10 steps, then autoresets
        obs, rewards, terminations, truncations, _ = envs.step(np.ones(4, dtype=np.int64))
        assert obs.shape == (4, 4) and set(rewards.tolist()) <= {0.0, 1.0}
        ended += int(terminations.sum())
    assert ended >= 4
    del envs
    gc.collect()
