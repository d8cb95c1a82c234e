"""The per-second walk of an encounter model's transition network, compiled (see :mod:`losca.mitll.tracks`).

Tables are flattened: variable slot k of ``nexts`` has its cumulative weights (q x r, row-major) at
``flat[offsets[k]:]``, its r in ``sizes[k]`` and its parents in ``parents[k]`` (ascending, -1 padded).
Every uniform draw is passed in (``uniforms``), in the order the vectorised sampler draws them, so the
results are the same bits.
"""

import numpy as np
from numba import njit


@njit(cache=True)
def _configuration(parents, bins, values):
    j = 0
    for a in range(parents.shape[0] - 1, -1, -1):
        p = parents[a]
        if p >= 0:
            j = j * bins[p] + values[p]
    return j


@njit(cache=True)
def _bin(flat, offset, r, j, u):
    base = offset + j * r
    threshold = (1.0 - u) * flat[base + r - 1]
    count = 0
    for b in range(r):
        if flat[base + b] < threshold:
            count += 1
    return min(count, r - 1)


@njit(cache=True)
def transition_walk(state, frozen, nexts, parents, offsets, sizes, flat, bins, dynamic, rates, edge_offsets, edges, initial_values, uniforms):
    """Walk every track's transition network for ``uniforms.shape[0]`` seconds.

    Parameters
    ----------
    state : int64 (n, n_t)
        Bins of every transition variable (the ``(t)`` slots hold the initial bins); updated in place.
    frozen : bool
        Condition on the initial bins every second (the MIT LL quirk) instead of the current ones.
    nexts, parents, offsets, sizes, flat : arrays
        The ``(t+1)`` variables in topological order and their tables (module docstring).
    bins : int64 (n_t,)
        Bins per transition variable.
    dynamic : int64 (m, 3)
        Per dynamic variable: its initial-network index, its ``(t)`` and ``(t+1)`` slots.
    rates : float64 (m,)
        Within-bin re-draw probability per second.
    edge_offsets, edges : arrays
        Bin edges of dynamic variable d at ``edges[edge_offsets[d]:]``.
    initial_values : float64 (m, n)
        Continuous values at second 0.
    uniforms : float64 (T, len(nexts) + 2 m, n)
        Each second: one draw per ``(t+1)`` variable, then (re-draw test, value) per dynamic variable.

    Returns
    -------
    float64 (m, n, T + 1)
        The continuous dynamic values, second by second.
    """
    n = state.shape[0]
    m = dynamic.shape[0]
    k = nexts.shape[0]
    seconds = uniforms.shape[0]
    out = np.empty((m, n, seconds + 1))
    initial = state.copy()
    for row in range(n):
        for d in range(m):
            out[d, row, 0] = initial_values[d, row]
        for s in range(seconds):
            for a in range(k):
                i = nexts[a]
                source = initial[row] if frozen else state[row]
                j = _configuration(parents[a], bins, source)
                state[row, i] = _bin(flat, offsets[a], sizes[a], j, uniforms[s, a, row])
            for d in range(m):
                now, nxt = dynamic[d, 1], dynamic[d, 2]
                value = out[d, row, s]
                b = state[row, nxt]
                if state[row, nxt] != state[row, now] or uniforms[s, k + 2 * d, row] < rates[d]:
                    lo = edges[edge_offsets[d] + b]
                    hi = edges[edge_offsets[d] + b + 1]
                    value = 0.0 if lo < 0.0 < hi else lo + (hi - lo) * uniforms[s, k + 2 * d + 1, row]
                out[d, row, s + 1] = value
                state[row, now] = state[row, nxt]
    return out
