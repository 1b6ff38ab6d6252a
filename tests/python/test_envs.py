"""The Gymnasium API contract of asyncrl.make, on every registered env."""

import numpy as np
import pytest

import asyncrl

IDS = asyncrl.registered_ids()
# CarRacing steps cost ~1 ms (and pixel envs render every step): fewer steps keep the suite short
SLOW = {"CarRacing-v3", "CarRacingDiscrete-v3"}


def steps_for(env_id):
    return 25 if env_id in SLOW else 300


def check_obs(env, obs):
    space = env.observation_space
    assert isinstance(obs, np.ndarray)
    assert obs.dtype == np.float32 == space.dtype
    assert obs.shape == space.shape
    # elements whose declared bounds are nominal (LunarLander's unwrapped angle) are only finite
    nominal = list(env._core.spec["nominal_bound_elements"])
    if nominal:
        flat = obs.reshape(-1).copy()
        assert np.all(np.isfinite(flat[nominal]))
        flat[nominal] = np.clip(flat[nominal], space.low.reshape(-1)[nominal], space.high.reshape(-1)[nominal])
        obs = flat.reshape(obs.shape)
    assert space.contains(obs), f"{env.spec.id}: observation outside {space}"


def test_every_builtin_is_listed():
    for env_id in ["CartPole-v1", "Acrobot-v1", "MountainCar-v0", "LunarLander-v3",
                   "LunarLanderContinuous-v3", "CarRacing-v3", "CarRacingDiscrete-v3"]:
        assert env_id in IDS


def test_version():
    assert isinstance(asyncrl.__version__, str)
    assert asyncrl.__version__.count(".") == 2


@pytest.mark.parametrize("env_id", IDS)
def test_api_types_shapes_and_spaces(env_id):
    env = asyncrl.make(env_id)
    assert env.unwrapped is env
    assert env.spec.id == env_id
    assert env.spec.max_episode_steps is None or env.spec.max_episode_steps > 0
    assert isinstance(env.action_space, (asyncrl.spaces.Discrete, asyncrl.spaces.Box))
    assert isinstance(env.observation_space, asyncrl.spaces.Box)
    obs, info = env.reset(seed=3)
    assert isinstance(info, dict)
    check_obs(env, obs)
    env.action_space.seed(5)
    for _ in range(steps_for(env_id)):
        action = env.action_space.sample()
        assert env.action_space.contains(action)
        obs, reward, terminated, truncated, info = env.step(action)
        check_obs(env, obs)
        assert type(reward) is float and np.isfinite(reward)
        assert type(terminated) is bool and type(truncated) is bool
        assert isinstance(info, dict)
        if terminated or truncated:
            obs, info = env.reset()
            check_obs(env, obs)
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_same_seed_same_trajectory_other_seed_other_start(env_id):
    def run(seed):
        env = asyncrl.make(env_id)
        env.action_space.seed(11)
        obs, _ = env.reset(seed=seed)
        trajectory = [obs]
        for _ in range(steps_for(env_id) // 3):
            obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
            trajectory += [obs, np.array([reward, terminated, truncated])]
            if terminated or truncated:
                trajectory.append(env.reset()[0])
        return trajectory

    a, b, c = run(42), run(42), run(43)
    assert len(a) == len(b)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)
    assert not all(np.array_equal(x, y) for x, y in zip(a, c)), "seeds 42 and 43 gave the same trajectory"


@pytest.mark.parametrize("env_id", IDS)
def test_render_is_rgb_of_the_spec_size(env_id):
    env = asyncrl.make(env_id)
    env.reset(seed=0)
    frame = env.render()
    assert isinstance(frame, np.ndarray) and frame.dtype == np.uint8 and frame.ndim == 3
    height, width, channels = frame.shape
    assert channels == 3
    assert frame.shape == tuple(env._core.spec["render_shape"])
    assert frame.max() > frame.min(), "a blank frame"


@pytest.mark.parametrize("env_id", IDS)
def test_truncated_at_the_time_limit_then_reset_needed(env_id):
    env = asyncrl.make(env_id, max_episode_steps=5)
    assert env.spec.max_episode_steps == 5
    env.reset(seed=1)
    env.action_space.seed(1)
    for t in range(1, 6):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated:
            break
        assert truncated == (t == 5)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(env.action_space.sample())
    env.reset()
    env.step(env.action_space.sample())


def test_cartpole_terminates_when_pushed_one_way():
    env = asyncrl.make("CartPole-v1")
    env.reset(seed=0)
    for t in range(1, 100):
        _, reward, terminated, truncated, _ = env.step(1)
        assert reward == 1.0 and not truncated
        if terminated:
            break
    assert terminated and 5 < t < 40


@pytest.mark.parametrize("env_id", IDS)
def test_save_and_restore_state_continue_identically(env_id):
    env = asyncrl.make(env_id)
    env.reset(seed=9)
    env.action_space.seed(2)
    actions = [env.action_space.sample() for _ in range(10 if env_id in SLOW else 40)]
    for a in actions[:3]:
        env.step(a)
    state = env.save_state()
    assert isinstance(state, bytes) and len(state) > 0

    def rollout():
        out = []
        for a in actions[3:]:
            obs, reward, terminated, truncated, _ = env.step(a)
            out.append((obs, reward))
            if terminated or truncated:
                break
        return out

    first = rollout()
    env.restore_state(state)
    second = rollout()
    assert len(first) == len(second)
    for (o1, r1), (o2, r2) in zip(first, second):
        np.testing.assert_array_equal(o1, o2)
        assert r1 == r2
    other = asyncrl.make("MountainCar-v0" if env_id != "MountainCar-v0" else "CartPole-v1")
    other.reset(seed=0)
    with pytest.raises(ValueError):
        other.restore_state(state)


def test_options_are_env_config_keys():
    pixels = asyncrl.make("CartPole-v1", pixels=True, frame_stack=2, pixel_size=42)
    assert pixels.observation_space.shape == (2, 42, 42)
    obs, _ = pixels.reset(seed=0)
    assert obs.shape == (2, 42, 42) and obs.dtype == np.float32
    assert 0.0 <= obs.min() and obs.max() <= 1.0
    # LunarLander with a weaker gravity falls more slowly than the default one
    def fall(**options):
        env = asyncrl.make("LunarLander-v3", **options)
        env.reset(seed=0)
        for _ in range(30):
            obs, *_ = env.step(0)
        return obs[3]  # vertical velocity
    assert fall(gravity=-2.0) > fall()


def test_first_reset_without_a_seed_is_random_later_ones_continue():
    starts = {tuple(asyncrl.make("CartPole-v1").reset()[0]) for _ in range(4)}
    assert len(starts) > 1
    env = asyncrl.make("CartPole-v1")
    env.reset(seed=5)
    second = env.reset()[0]
    again = asyncrl.make("CartPole-v1")
    again.reset(seed=5)
    np.testing.assert_array_equal(again.reset()[0], second)


def test_spaces_sample_contains_and_seed():
    env = asyncrl.make("LunarLanderContinuous-v3")
    box = env.action_space
    assert box.shape == (2,) and box.dtype == np.float32
    np.testing.assert_array_equal(box.low, [-1, -1])
    np.testing.assert_array_equal(box.high, [1, 1])
    box.seed(3)
    a = [box.sample() for _ in range(5)]
    box.seed(3)
    b = [box.sample() for _ in range(5)]
    np.testing.assert_array_equal(a, b)
    assert all(box.contains(x) for x in a)
    assert not box.contains(np.array([2.0, 0.0], dtype=np.float32))
    assert not box.contains(np.zeros(3, dtype=np.float32))
    discrete = asyncrl.make("LunarLander-v3").action_space
    assert discrete.n == 4
    assert discrete.contains(3) and discrete.contains(np.int64(0))
    assert not discrete.contains(4) and not discrete.contains(-1) and not discrete.contains(1.0)
    discrete.seed(0)
    assert {int(discrete.sample()) for _ in range(200)} == {0, 1, 2, 3}
    # unbounded observation elements sample finite values too
    cartpole_obs = asyncrl.make("CartPole-v1").observation_space
    assert np.all(np.isfinite(cartpole_obs.sample()))


def test_a_box_action_out_of_bounds_is_clipped_like_gymnasium():
    def reward(action):
        env = asyncrl.make("LunarLanderContinuous-v3")
        env.reset(seed=0)
        return env.step(np.array(action, dtype=np.float32))[1]
    assert reward([5.0, -7.0]) == reward([1.0, -1.0])


def test_context_manager_and_close():
    with asyncrl.make("CartPole-v1") as env:
        env.reset(seed=0)
    with pytest.raises(RuntimeError, match="closed"):
        env.reset()
    env.close()  # idempotent
