"""asyncrl.load_policy: a checkpoint's network, acting on one observation or a batch."""

import os

import numpy as np
import pytest

import asyncrl
import pycartpole
from pytrain_runs import solved_cartpole  # noqa: F401 (a fixture)


def play(policy, env, episodes, seed=0, limit=500):
    returns = []
    for i in range(episodes):
        obs, _ = env.reset(seed=seed + i)
        total = 0.0
        for _ in range(limit):
            obs, reward, terminated, truncated, _ = env.step(policy(obs))
            total += reward
            if terminated or truncated:
                break
        returns.append(total)
    return returns


def test_a_policy_loaded_from_a_solved_run_scores_475_greedily(solved_cartpole):
    policy = asyncrl.load_policy(solved_cartpole["run_dir"])
    # played in Python, on the pure-Python CartPole (same dynamics, not asyncrl's env)
    returns = play(policy, pycartpole.PyCartPole(), episodes=10)
    assert np.mean(returns) >= 475, returns
    assert policy.info["env_id"] == "CartPole-v1" and policy.info["algo"] == "a3c"
    assert policy.observation_shape == [4] and policy.action_n == 2 and not policy.recurrent


def test_a_batch_gives_what_each_observation_gives(solved_cartpole):
    policy = asyncrl.load_policy(solved_cartpole["run_dir"])
    obs = np.random.default_rng(0).uniform(-0.2, 0.2, size=(16, 4)).astype(np.float32)
    actions = policy(obs)
    assert actions.shape == (16,) and actions.dtype == np.int64
    assert [policy(o) for o in obs] == list(actions)
    assert isinstance(policy(obs[0]), int)
    values = policy.value(obs)
    assert values.shape == (16,)
    np.testing.assert_allclose([policy.value(o) for o in obs], values, rtol=1e-5)
    # float64 and lists are converted
    assert policy(obs[0].astype(np.float64)) == policy(list(map(float, obs[0])))


def test_a_checkpoint_file_loads_and_bad_targets_are_value_errors(solved_cartpole, tmp_path):
    run_dir = solved_cartpole["run_dir"]
    with open(os.path.join(run_dir, "checkpoints", "latest")) as f:
        name = f.read().strip()
    by_file = asyncrl.load_policy(os.path.join(run_dir, "checkpoints", name))
    by_dir = asyncrl.load_policy(run_dir)
    obs = np.zeros((3, 4), np.float32)
    np.testing.assert_array_equal(by_file.value(obs), by_dir.value(obs))
    with pytest.raises(ValueError, match="does not exist"):
        asyncrl.load_policy(tmp_path / "nothing")
    (tmp_path / "junk.bin").write_bytes(b"not a checkpoint")
    with pytest.raises(ValueError):
        asyncrl.load_policy(tmp_path / "junk.bin")
    with pytest.raises(ValueError, match=r"takes \(4,\) or a batch \(B, 4\)"):
        by_dir(np.zeros(3))


def test_sampled_actions_follow_the_seed(solved_cartpole):
    obs = np.zeros((64, 4), np.float32)
    a = asyncrl.load_policy(solved_cartpole["run_dir"], seed=5)(obs, deterministic=False)
    b = asyncrl.load_policy(solved_cartpole["run_dir"], seed=5)(obs, deterministic=False)
    np.testing.assert_array_equal(a, b)


def test_an_lstm_policy_keeps_and_resets_its_state(tmp_path):
    asyncrl.train({"model": {"lstm": 16}}, run_dir=tmp_path / "run", console="quiet", report=False,
                  runtime={"threads": 1, "max_steps": 2000})
    policy = asyncrl.load_policy(tmp_path / "run")
    assert policy.recurrent
    obs = np.array([0.01, 0.5, -0.02, -0.4], np.float32)
    fresh = policy.value(obs)
    assert policy.value(obs) == fresh  # value() does not advance the state
    policy(obs)
    policy(obs)
    advanced = policy.value(obs)
    assert advanced != fresh
    policy.reset_state()
    assert policy.value(obs) == fresh
    # a batch keeps one state per row
    batch = np.stack([obs, obs])
    policy(batch)
    policy.reset_state(0)
    v = policy.value(batch)
    assert v[0] == fresh and v[1] != fresh


def test_a_continuous_policy_returns_actions_inside_the_box(tmp_path):
    asyncrl.train({"env": {"id": "LunarLanderContinuous-v3"}}, run_dir=tmp_path / "run", console="quiet",
                  report=False, runtime={"threads": 1, "max_steps": 500})
    policy = asyncrl.load_policy(tmp_path / "run")
    assert policy.action_n is None and policy.action_shape == [2]
    obs = np.random.default_rng(1).normal(size=(8, 8)).astype(np.float32)
    for deterministic in (True, False):
        a = policy(obs, deterministic=deterministic)
        assert a.shape == (8, 2) and a.dtype == np.float32
        assert np.all(a >= -1) and np.all(a <= 1)
    assert policy(obs[0]).shape == (2,)


def test_calls_from_several_threads_take_turns(solved_cartpole):
    import threading

    policy = asyncrl.load_policy(solved_cartpole["run_dir"])
    obs = np.random.default_rng(2).uniform(-0.2, 0.2, size=(256, 4)).astype(np.float32)
    expected_actions, expected_values = policy(obs), policy.value(obs)
    failures = []

    def hammer():
        for _ in range(200):
            if not (np.array_equal(policy(obs), expected_actions) and np.array_equal(policy.value(obs),
                                                                                      expected_values)):
                failures.append(1)

    threads = [threading.Thread(target=hammer) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not failures
