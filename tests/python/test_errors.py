"""Bad input is a ValueError with one line naming the problem (InputError's message), never a crash."""

import numpy as np
import pytest

import asyncrl


def test_unknown_id_names_the_nearest_id():
    with pytest.raises(ValueError, match=r"unknown env id 'CartPol-v1' \(did you mean CartPole-v1\?\)"):
        asyncrl.make("CartPol-v1")
    with pytest.raises(ValueError, match=r"did you mean LunarLander-v3\?"):
        asyncrl.vector.make("LunarLander-v2", 2)


def test_unknown_or_bad_option_names_the_key():
    with pytest.raises(ValueError, match=r"^env\.gravty: unknown key \(did you mean env\.gravity\?\)$"):
        asyncrl.make("LunarLander-v3", gravty=-5.0)
    with pytest.raises(ValueError, match=r"env\.gravity: applies to LunarLander"):
        asyncrl.make("CartPole-v1", gravity=-5.0)
    with pytest.raises(ValueError, match=r"env\.pixel_size"):
        asyncrl.make("CartPole-v1", pixels=True, pixel_size=-3)
    with pytest.raises(ValueError, match=r"env\.pixels: cannot pass a value of type dict"):
        asyncrl.make("CartPole-v1", pixels={})
    with pytest.raises(ValueError, match=r"env\.id"):
        asyncrl.make("CartPole-v1", id="Acrobot-v1")
    with pytest.raises(ValueError, match="render_mode"):
        asyncrl.make("CartPole-v1", render_mode="human")


@pytest.mark.parametrize("action", [2, -1, 1.5, 1.0, "1", None, [0, 1], np.array([0, 1]), np.array([0.0]), 2**70])
def test_bad_discrete_action_is_a_value_error(action):
    env = asyncrl.make("CartPole-v1")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"not valid for the action space Discrete\(2\) of CartPole-v1"):
        env.step(action)
    env.step(0)  # the env is still usable


@pytest.mark.parametrize("action", [np.int64(1), np.int32(0), np.array(1), np.array([1]), True])
def test_integer_like_discrete_actions_are_accepted(action):
    env = asyncrl.make("CartPole-v1")
    env.reset(seed=0)
    env.step(action)


@pytest.mark.parametrize(
    "action", [[0.0], [0.0, 0.0, 0.0], [[0.0, 0.0]], [np.nan, 0.0], [np.inf, 0.0], "ab", None, ["a", "b"]]
)
def test_bad_box_action_is_a_value_error(action):
    env = asyncrl.make("LunarLanderContinuous-v3")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"not valid for the action space Box\(2\) of LunarLanderContinuous-v3"):
        env.step(action)
    env.step([0.0, 0.0])


def test_step_before_reset_is_a_runtime_error():
    env = asyncrl.make("CartPole-v1")
    with pytest.raises(RuntimeError, match=r"before reset\(\)"):
        env.step(0)
    with pytest.raises(RuntimeError, match=r"before reset\(\)"):
        env.render()


@pytest.mark.parametrize("seed", [-1, 1.5, "3", True])
def test_bad_seed_is_a_value_error(seed):
    with pytest.raises(ValueError, match="seed"):
        asyncrl.make("CartPole-v1").reset(seed=seed)
    with pytest.raises(ValueError, match="seed"):
        asyncrl.vector.make("CartPole-v1", 2).reset(seed=seed)


def test_bad_state_bytes_are_a_value_error():
    env = asyncrl.make("CartPole-v1")
    env.reset(seed=0)
    with pytest.raises(ValueError):
        env.restore_state(b"not a state")


def test_vector_bad_arguments():
    with pytest.raises(ValueError, match="num_envs"):
        asyncrl.vector.make("CartPole-v1", 0)
    with pytest.raises(ValueError, match="num_envs"):
        asyncrl.vector.make("CartPole-v1", 2.5)
    with pytest.raises(ValueError, match="num_threads"):
        asyncrl.vector.make("CartPole-v1", 2, num_threads=0)
    with pytest.raises(ValueError, match="autoreset"):
        asyncrl.vector.make("CartPole-v1", 2, autoreset="disabled")
    with pytest.raises(ValueError, match=r"env\.gravty"):
        asyncrl.vector.make("LunarLander-v3", 2, gravty=1.0)


@pytest.mark.parametrize(
    "actions",
    [[0, 2, 0], [0, -1, 0], [0, 1], [0, 1, 0, 1], np.zeros((3, 1), dtype=np.int64), np.zeros(3), ["a", "b", "c"], None],
)
def test_vector_bad_discrete_actions(actions):
    envs = asyncrl.vector.make("CartPole-v1", 3, num_threads=2)
    envs.reset(seed=0)
    with pytest.raises(ValueError, match="CartPole-v1"):
        envs.step(actions)
    with pytest.raises(ValueError, match="CartPole-v1"):
        envs.send(actions)
    envs.step(np.zeros(3, dtype=np.int64))  # still usable: nothing was sent
    envs.close()


@pytest.mark.parametrize("actions", [np.zeros((3,)), np.zeros((3, 3)), np.zeros((2, 2)), np.full((3, 2), np.nan)])
def test_vector_bad_box_actions(actions):
    envs = asyncrl.vector.make("LunarLanderContinuous-v3", 3, num_threads=1)
    envs.reset(seed=0)
    with pytest.raises(ValueError, match="LunarLanderContinuous-v3"):
        envs.step(actions)
    envs.step(np.zeros((3, 2), dtype=np.float32))
    envs.close()


def test_vector_call_order_errors():
    envs = asyncrl.vector.make("CartPole-v1", 2, num_threads=1)
    actions = np.zeros(2, dtype=np.int64)
    with pytest.raises(RuntimeError, match=r"reset\(\)"):
        envs.step(actions)
    envs.reset(seed=0)
    with pytest.raises(RuntimeError, match=r"recv\(\) without a send\(\)"):
        envs.recv()
    envs.send(actions)
    with pytest.raises(RuntimeError, match="pending"):
        envs.send(actions)
    with pytest.raises(RuntimeError, match="pending"):
        envs.step(actions)
    with pytest.raises(RuntimeError, match="pending"):
        envs.reset()
    envs.recv()
    envs.close()
    envs.close()
    with pytest.raises(RuntimeError, match="closed"):
        envs.step(actions)


def test_vector_reset_seed_list_must_match_num_envs():
    envs = asyncrl.vector.make("CartPole-v1", 3)
    with pytest.raises(ValueError, match="3 seeds"):
        envs.reset(seed=[1, 2])
