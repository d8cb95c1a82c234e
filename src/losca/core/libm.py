"""numpy's transcendental functions on arrays, element by element, through the C maths library.

numpy evaluates ``sin``, ``cos``, ``arctan2``, ``log`` (and ``exp``) with SIMD loops of its own on CPUs
that have AVX-512 (numpy/numpy#23523), and those differ from the C library's in the last bit: the same
draws would then lower to other initial states, and fly to other bits, on another CPU. These loops call
the C library for every element, as ``math`` does and as numba's ``math`` functions do in the kernels,
so the lowering and the kernels take their angles from one implementation wherever they run. numba
would vectorise these loops only with Intel's SVML installed (the ``icc_rt`` package), which losca's
results do not assume (docs/develop.md, "Determinism"). No validation here.
"""

import math

import numpy as np
from numba import njit


@njit(cache=True)
def _cos(x, out):
    for i in range(x.size):
        out[i] = math.cos(x[i])


@njit(cache=True)
def _sin(x, out):
    for i in range(x.size):
        out[i] = math.sin(x[i])


@njit(cache=True)
def _arctan2(y, x, out):
    for i in range(x.size):
        out[i] = math.atan2(y[i], x[i])


@njit(cache=True)
def _log(x, out):
    for i in range(x.size):
        out[i] = math.log(x[i])


def _unary(loop, x) -> np.ndarray:
    x = np.ascontiguousarray(x, dtype=np.float64)
    out = np.empty_like(x)
    loop(x.reshape(-1), out.reshape(-1))
    return out


def cos(x) -> np.ndarray:
    """cos of every element (an array of any shape, as float64)."""
    return _unary(_cos, x)


def sin(x) -> np.ndarray:
    """sin of every element."""
    return _unary(_sin, x)


def log(x) -> np.ndarray:
    """Natural log of every element (positive; no check here)."""
    return _unary(_log, x)


def arctan2(y, x) -> np.ndarray:
    """atan2(y, x) of every pair of elements (y and x broadcast to one shape) [rad], in [-pi, pi]."""
    y, x = np.broadcast_arrays(np.asarray(y, dtype=np.float64), np.asarray(x, dtype=np.float64))
    y, x = np.ascontiguousarray(y), np.ascontiguousarray(x)
    out = np.empty_like(x)
    _arctan2(y.reshape(-1), x.reshape(-1), out.reshape(-1))
    return out


def wrapped(angle) -> np.ndarray:
    """Every angle [rad] wrapped to [-pi, pi] as atan2(sin a, cos a), a zero as +0: the bits of numpy's
    ``angle(exp(1j a))`` where numpy calls the C library (``1j * a`` drops the sign of a zero, and the
    complex exp of an imaginary argument is (cos a, sin a) exactly)."""
    return arctan2(sin(angle), cos(angle)) + 0.0
