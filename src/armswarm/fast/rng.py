"""The planners' seeded random numbers, compiled: xorshift64* on a one-element uint64 state."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def rng_next(state: np.ndarray) -> float:
    """A uniform float in [0, 1) from xorshift64* (``state``: one uint64, updated in place)."""
    x = state[0]
    x ^= x >> np.uint64(12)
    x ^= x << np.uint64(25)
    x ^= x >> np.uint64(27)
    state[0] = x
    return float((x * np.uint64(2685821657736338717)) >> np.uint64(11)) * (1.0 / 9007199254740992.0)
