"""A counter-free, per-encounter pseudo-random stream for the kernels (splitmix64).

Each encounter gets its own 64-bit seed, drawn from the campaign's ``SeedSequence``; the stream then
depends on nothing else, so the draws are the same bits for any thread count or backend.
"""

import math

import numpy as np
from numba import njit

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S11 = np.uint64(11)
_UNIT = 1.0 / 9007199254740992.0  # 2**-53


@njit(cache=True)
def next_uniform(state):
    """(new state, uniform draw in [0, 1))."""
    state = np.uint64(state) + _GOLDEN
    z = state
    z = (z ^ (z >> _S30)) * _MIX1
    z = (z ^ (z >> _S27)) * _MIX2
    z = z ^ (z >> _S31)
    return state, float(z >> _S11) * _UNIT


@njit(cache=True)
def next_normal(state):
    """(new state, standard normal draw) by Box-Muller."""
    state, u1 = next_uniform(state)
    state, u2 = next_uniform(state)
    return state, math.sqrt(-2.0 * math.log(1.0 - u1)) * math.cos(2.0 * math.pi * u2)


_JUMP = np.uint64(0x9E3779B97F4A7C15 * 2**32 % 2**64)


@njit(cache=True)
def jumped(state, streams):
    """The stream ``streams`` x 2^32 draws ahead of ``state``: splitmix64's state is a counter, so the
    streams 1, 2, ... of one seed are disjoint for runs under 2^32 draws (one per further intruder)."""
    return np.uint64(state) + _JUMP * np.uint64(streams)
