"""Weighted sums and the weighted bootstrap's replicates (:mod:`losca.evaluation.metrics`), in one fixed order.

A product of arrays with ``@`` goes to BLAS, whose order of summation is that of the kernel it picks for
the CPU (and of its version): the same draws would then give other last bits on another machine.
:func:`ordered_dot` sums in an order of its own, so every weighted sum of losca is taken in the same
order wherever it runs. The replicate loops release the GIL (a summary's estimates run on threads). No
validation here.
"""

import numpy as np
from numba import njit

BLOCK = 128
"""Terms a block of :func:`ordered_dot` sums in eight interleaved partial sums (a multiple of 8)."""


@njit(cache=True, inline="always")
def _block_dot(x, y, start, count):
    """sum of x[i] * y[i] over [start, start + count): term i into partial sum i mod 8 for the first
    count - count % 8 terms, the partial sums combined as ((s0 + s1) + (s2 + s3)) + ((s4 + s5) + (s6 + s7)),
    then the last count % 8 terms in order."""
    s0 = s1 = s2 = s3 = s4 = s5 = s6 = s7 = 0.0
    stop = start + count - count % 8
    for i in range(start, stop, 8):
        s0 += x[i] * y[i]
        s1 += x[i + 1] * y[i + 1]
        s2 += x[i + 2] * y[i + 2]
        s3 += x[i + 3] * y[i + 3]
        s4 += x[i + 4] * y[i + 4]
        s5 += x[i + 5] * y[i + 5]
        s6 += x[i + 6] * y[i + 6]
        s7 += x[i + 7] * y[i + 7]
    total = ((s0 + s1) + (s2 + s3)) + ((s4 + s5) + (s6 + s7))
    for i in range(stop, start + count):
        total += x[i] * y[i]
    return total


@njit(cache=True)
def ordered_dot(x, y, start, count):
    """sum of x[i] * y[i] for i in [start, start + count), in a fixed order: blocks of :data:`BLOCK` terms
    (:func:`_block_dot`), added in order with Neumaier's compensation. Rounding error at most about 20 eps of
    the sum of |x[i] y[i]|, whatever the count."""
    total = 0.0
    compensation = 0.0
    for first in range(start, start + count, BLOCK):
        block = _block_dot(x, y, first, min(BLOCK, start + count - first))
        t = total + block
        if abs(total) >= abs(block):
            compensation += (total - t) + block
        else:
            compensation += (block - t) + total
        total = t
    return total + compensation


@njit(cache=True, nogil=True)
def column_sums(counts, columns):
    """out[r, c] = :func:`ordered_dot` of counts[r] and columns[c] (counts (R, G), columns (C, G))."""
    out = np.empty((counts.shape[0], columns.shape[0]))
    for r in range(counts.shape[0]):
        for c in range(columns.shape[0]):
            out[r, c] = ordered_dot(counts[r], columns[c], 0, columns.shape[1])
    return out


@njit(cache=True, nogil=True)
def sparse_replicates(rng, n, events, quiet_weights, weight_column, size):
    """``size`` bootstrap replicates of n encounters, each the column sums of what it resamples: how many of
    its n fall among the encounters with an event (``rng.binomial``), which of those (``rng.integers``,
    their columns ``events`` (C, E)), and which of the others (``rng.integers``, their weights
    ``quiet_weights``, summed into column ``weight_column``); the draws are numpy's, in this order, from
    ``rng`` (a ``numpy.random.Generator``, advanced as numpy's own calls would). Returns (size, C)."""
    n_columns, n_events = events.shape
    out = np.zeros((size, n_columns))
    picked = np.zeros(n_events)
    quiet = np.empty(n)
    ones = np.ones(n)
    for r in range(size):
        m = rng.binomial(n, n_events / n) if n_events else 0
        if m:
            picked[:] = 0.0
            for e in rng.integers(0, n_events, m):
                picked[e] += 1.0
            for c in range(n_columns):
                out[r, c] = ordered_dot(picked, events[c], 0, n_events)
        if n - m and quiet_weights.size:
            draws = rng.integers(0, quiet_weights.size, n - m)
            for i in range(n - m):
                quiet[i] = quiet_weights[draws[i]]
            out[r, weight_column] += ordered_dot(quiet, ones, 0, n - m)
    return out
