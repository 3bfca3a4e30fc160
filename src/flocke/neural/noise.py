"""Fast seeded background noise for the spiking network.

A PCG32 generator (O'Neill 2014: 64-bit linear congruential state, permuted 32-bit output)
seeded from the run's generator feeds an inverse-CDF table of the standard normal
distribution (4,096 equal-probability segments, linear inside each segment, rescaled to
unit variance). The samples follow the normal distribution to within the table's
resolution and are bounded at ±3.5σ — ample for a background current — at a few
nanoseconds each, where drawing 4,700 normals per 5 ms step from numpy costs about a
twentieth of the whole tick. The state is two integers, saved in checkpoints.
"""

from __future__ import annotations

from statistics import NormalDist

import numba
import numpy as np

TABLE_BITS = 12
_MULT = np.uint64(6364136223846793005)


def normal_table(bits: int = TABLE_BITS) -> np.ndarray:
    """Φ⁻¹ at 2^bits + 1 equally spaced probabilities, scaled so the piecewise-linear law has variance 1."""
    n = 1 << bits
    p = (np.arange(n + 1) + 0.5) / (n + 1)
    t = np.array([NormalDist().inv_cdf(float(x)) for x in p])
    second_moment = np.mean((t[:-1] ** 2 + t[:-1] * t[1:] + t[1:] ** 2) / 3.0)
    return (t / np.sqrt(second_moment)).astype(np.float32)


@numba.njit(cache=True)
def fill_standard_normal(state, table, out):
    """Fills ``out`` with standard-normal samples; advances ``state`` (uint64[2]: state, increment)."""
    s = state[0]
    inc = state[1]
    shift = np.uint32(32 - TABLE_BITS)
    mask = np.uint32((1 << (32 - TABLE_BITS)) - 1)
    inv = np.float32(1.0 / (1 << (32 - TABLE_BITS)))
    for i in range(out.shape[0]):
        old = s
        s = old * _MULT + inc
        xorshifted = np.uint32(((old >> np.uint64(18)) ^ old) >> np.uint64(27))
        rot = np.uint32(old >> np.uint64(59))
        x = np.uint32((xorshifted >> rot) | (xorshifted << ((np.uint32(32) - rot) & np.uint32(31))))
        k = x >> shift
        frac = np.float32(x & mask) * inv
        lo = table[k]
        out[i] = lo + frac * (table[k + 1] - lo)
    state[0] = s


def seeded_state(rng: np.random.Generator) -> np.ndarray:
    """A PCG32 state (uint64[2]) drawn from ``rng``; the increment is odd as PCG requires."""
    a, b = rng.integers(0, 2**63, size=2, dtype=np.int64)
    return np.array([int(a), (int(b) << 1) | 1], dtype=np.uint64)
