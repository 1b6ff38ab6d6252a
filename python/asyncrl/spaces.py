"""Spaces of asyncrl envs: Discrete, Box and MultiDiscrete (a vector env's batched actions).

With gymnasium importable these names are gymnasium.spaces' own classes, so isinstance checks
and wrappers see ordinary Gymnasium spaces. Without it they are the small classes below, with
the same attributes and methods (n, start, shape, dtype, low, high, nvec, sample(), contains(),
seed(), np_random); asyncrl itself never needs gymnasium.
"""

from __future__ import annotations

import numpy as np

try:  # pragma: no cover - gymnasium is not a Debian package; this path is untested here
    import gymnasium.spaces as _gym_spaces
except ImportError:
    _gym_spaces = None

__all__ = ["Space", "Discrete", "Box", "MultiDiscrete", "HAVE_GYMNASIUM"]

HAVE_GYMNASIUM = _gym_spaces is not None


def _rng(seed):
    """(Generator, seed used): an entropy seed when seed is None, as gymnasium.utils.seeding does."""
    if seed is not None and (not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0):
        raise ValueError(f"seed: expected None or a non-negative integer, got {seed!r}")
    sequence = np.random.SeedSequence(None if seed is None else int(seed))
    return np.random.Generator(np.random.PCG64(sequence)), int(sequence.entropy)


class _Space:
    """What every space has: shape, dtype, a lazily seeded np_random, seed(), sample(), contains()."""

    def __init__(self, shape, dtype, seed=None):
        self._shape = None if shape is None else tuple(int(d) for d in shape)
        self.dtype = None if dtype is None else np.dtype(dtype)
        self._np_random = None
        if seed is not None:
            self.seed(seed)

    @property
    def shape(self):
        return self._shape

    @property
    def np_random(self) -> np.random.Generator:
        if self._np_random is None:
            self.seed()
        return self._np_random

    def seed(self, seed=None) -> list:
        """Reseeds sample(); returns [the seed used] (an entropy seed for None)."""
        self._np_random, used = _rng(seed)
        return [used]

    def __contains__(self, x) -> bool:
        return self.contains(x)

    @property
    def is_np_flattenable(self) -> bool:
        return True


class _Discrete(_Space):
    """{start, ..., start + n - 1}; elements are numpy int64 scalars."""

    def __init__(self, n, seed=None, start=0):
        if int(n) <= 0:
            raise ValueError(f"Discrete: n must be positive, got {n}")
        self.n = np.int64(n)
        self.start = np.int64(start)
        super().__init__((), np.int64, seed)

    def sample(self, mask=None):
        if mask is not None:
            choices = np.flatnonzero(np.asarray(mask, dtype=np.int8))
            if choices.size == 0:
                return self.start
            return np.int64(self.start + self.np_random.choice(choices))
        return np.int64(self.start + self.np_random.integers(self.n))

    def contains(self, x) -> bool:
        if isinstance(x, (int, np.integer)) and not isinstance(x, (bool, np.bool_)):
            value = int(x)
        elif isinstance(x, np.ndarray) and x.shape == () and x.dtype.kind in "iu":
            value = int(x)
        else:
            return False
        return bool(self.start <= value < self.start + self.n)

    def __repr__(self):
        return f"Discrete({self.n})" if self.start == 0 else f"Discrete({self.n}, start={self.start})"

    def __eq__(self, other):
        return isinstance(other, _Discrete) and self.n == other.n and self.start == other.start


class _Box(_Space):
    """A box in R^shape: per-element low and high (+-inf allowed), float32 elements by default."""

    def __init__(self, low, high, shape=None, dtype=np.float32, seed=None):
        dtype = np.dtype(dtype)
        if shape is None:
            shape = np.shape(low) if np.ndim(low) > 0 else np.shape(high)
        shape = tuple(int(d) for d in shape)
        self.low = np.broadcast_to(np.asarray(low, dtype=dtype), shape).copy()
        self.high = np.broadcast_to(np.asarray(high, dtype=dtype), shape).copy()
        if np.any(self.low > self.high):
            raise ValueError("Box: low must be <= high everywhere")
        self.bounded_below = np.isfinite(self.low)
        self.bounded_above = np.isfinite(self.high)
        super().__init__(shape, dtype, seed)

    def is_bounded(self, manner="both") -> bool:
        below, above = bool(np.all(self.bounded_below)), bool(np.all(self.bounded_above))
        return {"both": below and above, "below": below, "above": above}[manner]

    def sample(self, mask=None):
        """Uniform where bounded on both sides, exponential from a one-sided bound, normal where unbounded."""
        rng = self.np_random
        out = np.empty(self.shape, dtype=np.float64)
        both = self.bounded_below & self.bounded_above
        lower = self.bounded_below & ~self.bounded_above
        upper = ~self.bounded_below & self.bounded_above
        free = ~self.bounded_below & ~self.bounded_above
        low, high = self.low.astype(np.float64), self.high.astype(np.float64)
        out[both] = rng.uniform(low[both], high[both])
        out[lower] = low[lower] + rng.exponential(size=int(lower.sum()))
        out[upper] = high[upper] - rng.exponential(size=int(upper.sum()))
        out[free] = rng.normal(size=int(free.sum()))
        if self.dtype.kind in "iu":
            out = np.floor(out)
        return np.clip(out, self.low, self.high).astype(self.dtype)

    def contains(self, x) -> bool:
        if not isinstance(x, np.ndarray):
            try:
                x = np.asarray(x, dtype=self.dtype)
            except (TypeError, ValueError):
                return False
        return bool(
            np.can_cast(x.dtype, self.dtype)
            and x.shape == self.shape
            and np.all(x >= self.low)
            and np.all(x <= self.high)
        )

    def __repr__(self):
        lo, hi = (self.low.flat[0], self.high.flat[0]) if self.low.size else (0, 0)
        if np.all(self.low == lo) and np.all(self.high == hi):
            return f"Box({lo}, {hi}, {self.shape}, {self.dtype})"
        return f"Box({self.low}, {self.high}, {self.shape}, {self.dtype})"

    def __eq__(self, other):
        return (
            isinstance(other, _Box)
            and self.shape == other.shape
            and self.dtype == other.dtype
            and np.array_equal(self.low, other.low)
            and np.array_equal(self.high, other.high)
        )


class _MultiDiscrete(_Space):
    """One Discrete(nvec[i]) per element; a vector env's batched Discrete actions."""

    def __init__(self, nvec, dtype=np.int64, seed=None, start=None):
        self.nvec = np.asarray(nvec, dtype=np.int64)
        self.start = np.zeros_like(self.nvec) if start is None else np.asarray(start, dtype=np.int64)
        super().__init__(self.nvec.shape, dtype, seed)

    def sample(self, mask=None):
        return (self.start + self.np_random.integers(self.nvec)).astype(self.dtype)

    def contains(self, x) -> bool:
        if isinstance(x, (list, tuple)):
            x = np.asarray(x)
        if not isinstance(x, np.ndarray) or x.dtype.kind not in "iu" or x.shape != self.shape:
            return False
        return bool(np.all(self.start <= x) and np.all(x < self.start + self.nvec))

    def __repr__(self):
        return f"MultiDiscrete({self.nvec})"

    def __eq__(self, other):
        return isinstance(other, _MultiDiscrete) and np.array_equal(self.nvec, other.nvec)


if HAVE_GYMNASIUM:  # pragma: no cover
    Space = _gym_spaces.Space
    Discrete = _gym_spaces.Discrete
    Box = _gym_spaces.Box
    MultiDiscrete = _gym_spaces.MultiDiscrete
else:
    Space = _Space
    Discrete = _Discrete
    Box = _Box
    MultiDiscrete = _MultiDiscrete


def from_core(d: dict):
    """The space of a _core space dict ({"kind": "discrete", "n"} or {"kind": "box", "shape", "low", "high"})."""
    if d["kind"] == "discrete":
        return Discrete(int(d["n"]))
    return Box(low=d["low"], high=d["high"], shape=d["shape"], dtype=np.float32)


def batch(space, n: int):
    """The space of n stacked elements of space (Gymnasium's batch_space for Discrete and Box)."""
    if isinstance(space, Discrete):
        return MultiDiscrete(np.full((n,), int(space.n), dtype=np.int64))
    return Box(
        low=np.broadcast_to(space.low, (n, *space.shape)),
        high=np.broadcast_to(space.high, (n, *space.shape)),
        shape=(n, *space.shape),
        dtype=space.dtype,
    )
