"""A pure-Python CartPole for the tests of asyncrl.register: Gymnasium's CartPole-v1
dynamics (Barto, Sutton and Anderson 1983; Euler integration at tau = 0.02 s) with
duck-typed spaces, so that neither gymnasium nor asyncrl's own CartPole is involved."""

import math
import random
import struct

import numpy as np


class Discrete:
    def __init__(self, n):
        self.n = n
        self.shape = ()
        self.dtype = np.int64


class Box:
    def __init__(self, low, high, shape=None, dtype=np.float32):
        self.low = np.asarray(low, dtype=dtype)
        self.high = np.asarray(high, dtype=dtype)
        self.shape = tuple(shape) if shape is not None else self.low.shape
        self.dtype = dtype


class PyCartPole:
    """reset(seed) -> (obs, info); step(a) -> (obs, reward, terminated, truncated, info).

    The time limit (500 steps) is the registration's max_episode_steps, as Gymnasium's."""

    gravity, masscart, masspole, length, force_mag, tau = 9.8, 1.0, 0.1, 0.5, 10.0, 0.02
    theta_limit = 12 * 2 * math.pi / 360
    x_limit = 2.4

    def __init__(self):
        high = np.array([self.x_limit * 2, np.finfo(np.float32).max, self.theta_limit * 2,
                         np.finfo(np.float32).max], dtype=np.float32)
        self.observation_space = Box(-high, high)
        self.action_space = Discrete(2)
        self.rng = random.Random(0)
        self.state = None

    def _obs(self):
        return np.array(self.state, dtype=np.float32)

    def reset(self, seed=None, options=None):
        if seed is not None:
            self.rng = random.Random(seed)
        self.state = [self.rng.uniform(-0.05, 0.05) for _ in range(4)]
        return self._obs(), {}

    def step(self, action):
        x, x_dot, theta, theta_dot = self.state
        force = self.force_mag if action == 1 else -self.force_mag
        cos, sin = math.cos(theta), math.sin(theta)
        total_mass = self.masspole + self.masscart
        polemass_length = self.masspole * self.length
        temp = (force + polemass_length * theta_dot**2 * sin) / total_mass
        theta_acc = (self.gravity * sin - cos * temp) / (
            self.length * (4.0 / 3.0 - self.masspole * cos**2 / total_mass))
        x_acc = temp - polemass_length * theta_acc * cos / total_mass
        x += self.tau * x_dot
        x_dot += self.tau * x_acc
        theta += self.tau * theta_dot
        theta_dot += self.tau * theta_acc
        self.state = [x, x_dot, theta, theta_dot]
        terminated = abs(x) > self.x_limit or abs(theta) > self.theta_limit
        return self._obs(), 1.0, terminated, False, {}


class PyCartPoleWithState(PyCartPole):
    """The same env with save_state/restore_state: a resumed run continues its episodes."""

    def save_state(self):
        return struct.pack("<4d", *self.state) if self.state is not None else b""

    def restore_state(self, data):
        self.state = list(struct.unpack("<4d", data)) if data else None
