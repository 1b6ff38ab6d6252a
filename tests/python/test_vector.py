"""asyncrl.vector.make: batched arrays, seeds, and the two autoreset modes step by step."""

import numpy as np
import pytest

import asyncrl


def vmake(*args, **kwargs):
    """asyncrl.vector.make, every step on the pool threads (not the calling thread alone)."""
    kwargs.setdefault("inline_below_us", 0)
    return asyncrl.vector.make(*args, **kwargs)


def reference(env_id, num_envs, seed, action_batches, mode, **options):
    """What the vector env must return, computed with single envs and the documented rules."""
    envs = [asyncrl.make(env_id, **options) for _ in range(num_envs)]
    first = np.stack([e.reset(seed=seed + i)[0] for i, e in enumerate(envs)])
    needs_reset = [False] * num_envs
    steps = []
    for actions in action_batches:
        rows = []
        for i, env in enumerate(envs):
            final = None
            if mode == "next_step" and needs_reset[i]:
                obs, _ = env.reset()
                reward, terminated, truncated = 0.0, False, False
                needs_reset[i] = False
            else:
                obs, reward, terminated, truncated, _ = env.step(actions[i])
                if terminated or truncated:
                    if mode == "next_step":
                        needs_reset[i] = True
                    else:
                        final = obs
                        obs, _ = env.reset()
            rows.append((obs, reward, terminated, truncated, final))
        steps.append(rows)
    return first, steps


def check_against_reference(envs, env_id, seed, action_batches, mode, **options):
    first, expected = reference(env_id, envs.num_envs, seed, action_batches, mode, **options)
    obs, info = envs.reset(seed=seed)
    np.testing.assert_array_equal(obs, first)
    ended = 0
    for t, (actions, rows) in enumerate(zip(action_batches, expected)):
        obs, rewards, terminations, truncations, info = envs.step(actions)
        assert obs.shape == (envs.num_envs, *envs.single_observation_space.shape) and obs.dtype == np.float32
        assert rewards.shape == (envs.num_envs,) and rewards.dtype == np.float64
        assert terminations.dtype == np.bool_ and truncations.dtype == np.bool_
        finals = [row[4] is not None for row in rows]
        for i, (o, r, te, tr, final) in enumerate(rows):
            np.testing.assert_array_equal(obs[i], o, err_msg=f"step {t} env {i}")
            assert rewards[i] == r and terminations[i] == te and truncations[i] == tr, f"step {t} env {i}"
        if mode == "same_step" and any(finals):
            ended += 1
            np.testing.assert_array_equal(info["_final_obs"], finals)
            np.testing.assert_array_equal(info["_final_info"], finals)
            assert info["final_info"] == {}
            for i, row in enumerate(rows):
                if row[4] is not None:
                    np.testing.assert_array_equal(info["final_obs"][i], row[4])
        else:
            assert info == {}, f"step {t}: {info}"
    return ended


@pytest.mark.parametrize("mode", ["next_step", "same_step"])
@pytest.mark.parametrize("num_threads", [1, 3])
def test_cartpole_matches_single_envs_across_many_episode_ends(mode, num_threads):
    rng = np.random.default_rng(0)
    batches = [rng.integers(0, 2, size=5) for _ in range(150)]
    envs = vmake("CartPole-v1", 5, num_threads=num_threads, autoreset=mode)
    assert str(envs.metadata["autoreset_mode"]).lower().replace("_", "").endswith(mode.replace("_", ""))
    ended = check_against_reference(envs, "CartPole-v1", 100, batches, mode)
    if mode == "same_step":
        assert ended >= 5  # random CartPole episodes last ~20 steps


@pytest.mark.parametrize("mode", ["next_step", "same_step"])
def test_continuous_actions_match_single_envs(mode):
    rng = np.random.default_rng(1)
    batches = [rng.uniform(-1, 1, size=(3, 2)).astype(np.float32) for _ in range(120)]
    envs = vmake("LunarLanderContinuous-v3", 3, num_threads=2, autoreset=mode, max_episode_steps=50)
    check_against_reference(envs, "LunarLanderContinuous-v3", 7, batches, mode, max_episode_steps=50)


def test_next_step_table_around_a_time_limit():
    """max_episode_steps=3: the episode is truncated on step 3; step 4 is the reset step."""
    envs = vmake("CartPole-v1", 2, num_threads=1, seed=0, max_episode_steps=3)
    single = asyncrl.make("CartPole-v1", max_episode_steps=3)
    s0, _ = single.reset(seed=1)  # env 1 of the vector env has seed 0 + 1
    s1, *_ = single.step(1)
    s2, *_ = single.step(1)
    s3, *_ = single.step(1)
    s4, _ = single.reset()  # the next episode's first observation
    s5, *_ = single.step(0)
    ones = np.ones(2, dtype=np.int64)
    obs, _ = envs.reset()  # make's seed: env i gets 0 + i
    np.testing.assert_array_equal(obs[1], s0)
    table = [  # (expected obs of env 1, reward, terminated, truncated) after step k
        (s1, 1.0, False, False),
        (s2, 1.0, False, False),
        (s3, 1.0, False, True),  # step 3: the final observation itself, truncated
        (s4, 0.0, False, False),  # step 4: the action is ignored, the env is reset
        (s5, 1.0, False, False),  # step 5: the new episode's first step
    ]
    actions = [ones, ones, ones, ones, np.zeros(2, dtype=np.int64)]
    for k, (a, (o, r, te, tr)) in enumerate(zip(actions, table), start=1):
        obs, rewards, terminations, truncations, info = envs.step(a)
        np.testing.assert_array_equal(obs[1], o, err_msg=f"step {k}")
        assert (rewards[1], terminations[1], truncations[1]) == (r, te, tr), f"step {k}"
        assert info == {}


def test_same_step_table_around_a_time_limit():
    envs = vmake("CartPole-v1", 2, num_threads=2, seed=0, max_episode_steps=3, autoreset="same_step")
    single = asyncrl.make("CartPole-v1", max_episode_steps=3)
    s0, _ = single.reset(seed=1)
    s1, *_ = single.step(1)
    s2, *_ = single.step(1)
    s3, *_ = single.step(1)
    s4, _ = single.reset()
    s5, *_ = single.step(0)
    ones = np.ones(2, dtype=np.int64)
    obs, _ = envs.reset()
    np.testing.assert_array_equal(obs[1], s0)
    obs, rewards, terminations, truncations, info = envs.step(ones)  # step 1
    np.testing.assert_array_equal(obs[1], s1)
    assert info == {}
    envs.step(ones)  # step 2
    obs, rewards, terminations, truncations, info = envs.step(ones)  # step 3: ends and resets
    np.testing.assert_array_equal(obs[1], s4)  # the new episode's first observation
    assert rewards[1] == 1.0 and not terminations[1] and truncations[1]
    np.testing.assert_array_equal(info["final_obs"][1], s3)  # the ended episode's last one
    np.testing.assert_array_equal(info["_final_obs"], [True, True])
    obs, rewards, terminations, truncations, info = envs.step(np.zeros(2, dtype=np.int64))  # step 4
    np.testing.assert_array_equal(obs[1], s5)
    assert rewards[1] == 1.0 and not truncations[1]
    assert info == {}


def test_send_recv_equals_step_and_threads_do_not_change_results():
    rng = np.random.default_rng(2)
    batches = [rng.integers(0, 2, size=8) for _ in range(60)]

    def run(num_threads, use_send, inline_below_us=0):
        envs = vmake("CartPole-v1", 8, num_threads=num_threads, seed=3, inline_below_us=inline_below_us)
        out = [envs.reset()[0]]
        for a in batches:
            if use_send:
                envs.send(a)
                result = envs.recv()
            else:
                result = envs.step(a)
            out += [result[0], result[1], result[2], result[3]]
        envs.close()
        return out

    base = run(1, False)
    for other in (run(4, False), run(2, True), run(8, True), run(3, False, inline_below_us=1e6)):
        for x, y in zip(base, other):
            np.testing.assert_array_equal(x, y)


def test_seeds_int_list_and_make_seed():
    envs = vmake("MountainCar-v0", 3, seed=10)
    a, _ = envs.reset()
    b, _ = envs.reset(seed=10)
    c, _ = envs.reset(seed=[10, 11, 12])
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(a, c)
    for i in range(3):
        np.testing.assert_array_equal(a[i], asyncrl.make("MountainCar-v0").reset(seed=10 + i)[0])
    d, _ = envs.reset(seed=[12, None, 10])
    np.testing.assert_array_equal(d[0], a[2])
    np.testing.assert_array_equal(d[2], a[0])


def test_copy_false_returns_the_buffers_copy_true_new_arrays():
    actions = np.zeros(4, dtype=np.int64)
    envs = vmake("CartPole-v1", 4, num_threads=2, seed=0, copy=False)
    obs0, _ = envs.reset()
    obs1, rewards1, *_ = envs.step(actions)
    obs2, rewards2, *_ = envs.step(actions)
    assert obs0 is obs1 is obs2 and rewards1 is rewards2
    envs = vmake("CartPole-v1", 4, num_threads=2, seed=0, copy=True)
    obs0, _ = envs.reset()
    kept = obs0.copy()
    obs1, *_ = envs.step(actions)
    assert obs1 is not obs0
    np.testing.assert_array_equal(obs0, kept)


def test_spaces_and_attributes():
    envs = vmake("LunarLanderContinuous-v3", 4, num_threads=2)
    assert envs.num_envs == 4 and envs.num_threads == 2
    assert envs.single_action_space.shape == (2,)
    assert envs.action_space.shape == (4, 2)
    assert envs.observation_space.shape == (4, 8)
    assert envs.action_space.contains(envs.action_space.sample())
    discrete = vmake("CartPole-v1", 5, num_threads=8)
    assert discrete.num_threads == 5  # never more threads than envs
    assert isinstance(discrete.action_space, asyncrl.spaces.MultiDiscrete)
    assert discrete.action_space.shape == (5,)
    discrete.reset(seed=0)
    discrete.step(discrete.action_space.sample())
    frames = discrete.render()
    assert len(frames) == 5 and frames[0].shape == (400, 600, 3) and frames[0].dtype == np.uint8
    assert discrete.spec.id == "CartPole-v1" and discrete.spec.max_episode_steps == 500


def test_pixel_vector_env():
    envs = vmake("CartPole-v1", 2, num_threads=2, seed=0, pixels=True, frame_stack=2)
    obs, _ = envs.reset()
    assert obs.shape == (2, 2, 84, 84)
    for _ in range(5):
        obs, *_ = envs.step(np.ones(2, dtype=np.int64))
    assert envs.observation_space.contains(obs)


def test_an_idle_vector_env_can_be_dropped_with_a_step_pending():
    envs = vmake("CartPole-v1", 4, num_threads=2, seed=0)
    envs.reset()
    envs.send(np.zeros(4, dtype=np.int64))
    del envs  # finishes the pending step, joins the threads
