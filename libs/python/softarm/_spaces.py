"""Box: the Gymnasium ``spaces.Box`` subset softarm's environments describe themselves with.

It has ``low``, ``high``, ``shape``, ``dtype``, ``sample()``, ``contains()`` and ``seed()``,
so code written for Gymnasium's Box reads it unchanged, and softarm never needs gymnasium.
"""

import numpy as np


class Box:
    """A box of ``shape`` between ``low`` and ``high`` (arrays or scalars, inf allowed)."""

    def __init__(self, low, high, shape=None, dtype=np.float32, seed=None):
        self.dtype = np.dtype(dtype)
        if shape is None:
            shape = np.broadcast(np.asarray(low), np.asarray(high)).shape
        self.shape = tuple(int(s) for s in shape)
        self.low = np.broadcast_to(np.asarray(low, dtype=self.dtype), self.shape).copy()
        self.high = np.broadcast_to(np.asarray(high, dtype=self.dtype), self.shape).copy()
        if np.any(self.low > self.high):
            raise ValueError("Box: low must be <= high")
        self.np_random = np.random.default_rng(seed)

    def seed(self, seed=None):
        self.np_random = np.random.default_rng(seed)
        return [seed]

    def sample(self):
        """Uniform in the bounded rows, standard normal (shifted) in the unbounded ones."""
        low, high = self.low.astype(np.float64), self.high.astype(np.float64)
        bounded = np.isfinite(low) & np.isfinite(high)
        out = self.np_random.standard_normal(self.shape)
        u = self.np_random.uniform(np.where(bounded, low, 0.0), np.where(bounded, high, 1.0))
        out = np.where(bounded, u, out)
        out = np.where(np.isfinite(low) & ~np.isfinite(high), low + np.abs(out), out)
        out = np.where(~np.isfinite(low) & np.isfinite(high), high - np.abs(out), out)
        return out.astype(self.dtype)

    def contains(self, x):
        x = np.asarray(x)
        return (x.shape == self.shape and bool(np.all(np.isfinite(x) | np.isinf(self.low)))
                and bool(np.all(x >= self.low)) and bool(np.all(x <= self.high)))

    __contains__ = contains

    def is_bounded(self):
        return bool(np.all(np.isfinite(self.low)) and np.all(np.isfinite(self.high)))

    def __eq__(self, other):
        return (isinstance(other, Box) and self.shape == other.shape
                and self.dtype == other.dtype and np.array_equal(self.low, other.low)
                and np.array_equal(self.high, other.high))

    def __repr__(self):
        lo = self.low.min() if self.low.size else 0
        hi = self.high.max() if self.high.size else 0
        return f"Box({lo}, {hi}, {self.shape}, {self.dtype})"
