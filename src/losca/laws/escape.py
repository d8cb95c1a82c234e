"""A full-rate turn chosen from a table of the bearing's geometry, then biased tangent flight on the side of the drift.

The table (:data:`TABLE`) was derived on the design specs by ``benchmarks/escape_table.py``: for each
cell of the relative bearing and of the bearing's drift rate, first the turn that the hindsight bound
(:mod:`losca.evaluation.hindsight`) found to clear the most unavoided NMACs there, then, with the law
itself in the loop, the turn that left the fewest NMACs. Where the table's slow-drift cells turn the
same way whichever way the bearing drifts (:data:`COMMITTED`), the turn begins at the first bearing
instead of waiting for the drift's sign. Against several intruders its instances' commands are summed
(``intruders="sum"``, chosen on ``multi-intruder-design-v1``). See docs/laws.md, "escape".
"""

import math

import numpy as np
from numba import njit

from ..core.geometry import wrap_angle
from ..core.laws import biased_tangent, drift_decided, predicted_bearing, track_bearing
from ..flight.laws import Law, Param
from ._common import BETA, K
from .sided import LAW as SIDED
from .sided import RATE_PRIOR
from .turn import FULL_RATE

BINS = 12
"""Relative-bearing cells over (-pi, pi] (30 deg each), mirrored so that the bearing drifts counter-clockwise."""
SPLIT = 0.006
"""Drift rate [rad/s] between the table's slow and fast cells."""
TABLE = (
    (+1.0, 7),  # relative bearing [-180, -150) deg, drift slow
    (+1.0, 2),  # relative bearing [-180, -150) deg, drift fast
    (+1.0, 2),  # relative bearing [-150, -120) deg, drift slow
    (+1.0, 2),  # relative bearing [-150, -120) deg, drift fast
    (+1.0, 2),  # relative bearing [-120, -90) deg, drift slow
    (+1.0, 7),  # relative bearing [-120, -90) deg, drift fast
    (+1.0, 2),  # relative bearing [-90, -60) deg, drift slow
    (+1.0, 10),  # relative bearing [-90, -60) deg, drift fast
    (-1.0, 2),  # relative bearing [-60, -30) deg, drift slow
    (-1.0, 4),  # relative bearing [-60, -30) deg, drift fast
    (-1.0, 2),  # relative bearing [-30, 0) deg, drift slow
    (-1.0, 2),  # relative bearing [-30, 0) deg, drift fast
    (+1.0, 4),  # relative bearing [0, 30) deg, drift slow
    (-1.0, 2),  # relative bearing [0, 30) deg, drift fast
    (+1.0, 2),  # relative bearing [30, 60) deg, drift slow
    (-1.0, 2),  # relative bearing [30, 60) deg, drift fast
    (-1.0, 7),  # relative bearing [60, 90) deg, drift slow
    (-1.0, 7),  # relative bearing [60, 90) deg, drift fast
    (-1.0, 7),  # relative bearing [90, 120) deg, drift slow
    (-1.0, 7),  # relative bearing [90, 120) deg, drift fast
    (-1.0, 4),  # relative bearing [120, 150) deg, drift slow
    (-1.0, 4),  # relative bearing [120, 150) deg, drift fast
    (-1.0, 2),  # relative bearing [150, 180) deg, drift slow
    (+1.0, 2),  # relative bearing [150, 180) deg, drift fast
)
"""Per cell (2 x relative-bearing bin + fast): the turn's direction relative to the drift (+1: the way the
bearing rotates, -1: the other way, 0: no avoidance command) and its duration [s]."""

_DIRECTION = np.array([row[0] for row in TABLE])
_DURATION = np.array([float(row[1]) for row in TABLE])


def committed_turns(directions) -> np.ndarray:
    """The early turns (as :data:`COMMITTED`) of a table given by its direction column (24 values, as
    ``TABLE``'s first column): per relative-bearing cell, the slow cell's absolute direction where it
    agrees with its mirror image's, else 0."""
    out = np.zeros(BINS)
    for i in range(BINS):
        drifting_counter_clockwise = directions[2 * i]
        drifting_clockwise = -directions[2 * (BINS - 1 - i)]  # the mirror image of cell i is cell BINS - 1 - i
        if drifting_counter_clockwise == drifting_clockwise:
            out[i] = drifting_counter_clockwise
    return out


COMMITTED = committed_turns(_DIRECTION)
"""Per relative-bearing cell (not mirrored: 12 cells of 30 deg over (-pi, pi]), the turn's absolute
direction (+1: counter-clockwise, to the left) that the table's slow-drift cells give for a bearing
drifting either way, 0 where they differ: the turn that ``early = "turn"`` begins at the first bearing,
before the drift is known. A collision course drifts slowly, so these are the cells that decide an NMAC."""


@njit(cache=True)
def bearing_bin(relative):
    """The relative-bearing bin (0 to BINS - 1, 30 deg each from -pi) of a relative bearing [rad]."""
    return min(max(int((relative + math.pi) // (2.0 * math.pi / BINS)), 0), BINS - 1)


@njit(cache=True)
def table_cell(relative, rate):
    """The table's cell for a relative bearing [rad] (bearing less own heading) and a bearing rate [rad/s]."""
    return 2 * bearing_bin((1.0 if rate >= 0.0 else -1.0) * relative) + (1 if abs(rate) >= SPLIT else 0)


@njit(cache=True)
def filtered_relative(t, psi_r, lam, rate, last):
    """The filter's bearing (``lam`` [rad] at ``last`` [s], drifting at ``rate`` [rad/s]) dead-reckoned to
    ``t`` [s], less the heading ``psi_r`` [rad]: the relative bearing the table is read with."""
    return wrap_angle(predicted_bearing(t, lam, rate, last) - psi_r)


@njit(cache=True)
def table_turn(relative, rate, directions=_DIRECTION, durations=_DURATION):
    """(direction, duration [s]): the turn of a table (default :data:`TABLE`, as its two columns) for a
    relative bearing [rad] and a bearing rate [rad/s], its direction absolute (+1: counter-clockwise, to
    the left; 0: no turn)."""
    cell = table_cell(relative, rate)
    return (1.0 if rate >= 0.0 else -1.0) * directions[cell], durations[cell]


@njit(cache=True)
def command(t, psi_r, v_r, bearing, stamp, valid, active, params, memory):
    """A full-rate turn of the table's direction and duration, then omega_ca = -k (eta_s + s beta) with
    s the sign of the filtered lambda_dot [rad/s]; where the table says no turn, omega_ca = 0 (the task
    flies on, and against several intruders the others' instances take the command).

    The bearing and its rate are Kalman-filtered as in ``sided``, and the decision is taken when
    ``sided`` takes its side: once the rate is ``confidence`` standard deviations from zero or after
    ``wait`` s. With ``early`` = turn, a full-rate turn in the direction :data:`COMMITTED` gives for the
    first bearing's cell is flown from that bearing until the decision (nothing where it gives 0).
    params (k [1/s], beta [rad], sigma [rad], walk [rad^2/s^3], confidence, wait [s], early (0: turn, 1: wait)).
    """
    return fly_table(COMMITTED, _DIRECTION, _DURATION, t, psi_r, v_r, bearing, stamp, valid, active, params, memory)


@njit(cache=True)
def fly_table(committed_turns, directions, durations, t, psi_r, v_r, bearing, stamp, valid, active, params, memory):
    """:func:`command` with its early turns (``committed_turns``, as :data:`COMMITTED`) and its table (the
    two columns of :data:`TABLE`) as arguments: what ``benchmarks/escape_table.py`` flies other tables with."""
    k, beta, sigma, walk, confidence, wait, early = params
    direction, until, engaged, first, lam, rate, p00, p01, p11, last, count, committed = memory
    lam, rate, p00, p01, p11, last, count = track_bearing(bearing, stamp, lam, rate, p00, p01, p11, last, count, sigma * sigma, walk, RATE_PRIOR)
    if active == 0.0:
        return 0.0, (0.0, 0.0, 0.0, -math.inf, lam, rate, p00, p01, p11, last, count, 0.0)
    if engaged == 0.0:
        if count == 0.0 or valid == 0.0:
            return committed * FULL_RATE, (direction, until, engaged, first, lam, rate, p00, p01, p11, last, count, committed)
        if first == -math.inf:
            first = t
            if early == 0.0:
                committed = committed_turns[bearing_bin(wrap_angle(lam - psi_r))]
        if not drift_decided(t, first, count, rate, p11, confidence, wait)[1]:
            return committed * FULL_RATE, (direction, until, engaged, first, lam, rate, p00, p01, p11, last, count, committed)
        direction, duration = table_turn(filtered_relative(t, psi_r, lam, rate, last), rate, directions, durations)
        until = t + duration
        engaged = 1.0
    state = (direction, until, engaged, first, lam, rate, p00, p01, p11, last, count, committed)
    if direction == 0.0:
        return 0.0, state
    if t < until:
        return direction * FULL_RATE, state
    side = 1.0 if rate >= 0.0 else -1.0
    return biased_tangent(psi_r, predicted_bearing(t, lam, rate, last), k, side, beta), state


LAW = Law(
    "escape", command,
    description="a full-rate turn from a table of the bearing's geometry (derived on the design specs), then sided's tangent flight",
    params={
        "k": K, "beta": BETA,
        "sigma": SIDED.params["sigma"], "walk": SIDED.params["walk"], "confidence": SIDED.params["confidence"], "wait": SIDED.params["wait"],
        "early": Param("turn", choices=("turn", "wait"),
                       doc="turn: at the first bearing, begin the full-rate turn that the table's slow cells give for either drift, where they agree; "
                           "wait: command nothing until the decision"),
    },
    memory={"direction": 0.0, "until": 0.0, "engaged": 0.0, "first": -math.inf, "bearing": 0.0, "rate": 0.0,
            "p00": 0.0, "p01": 0.0, "p11": 0.0, "stamp": -math.inf, "count": 0.0, "committed": 0.0},
    intruders="sum",
)  # fmt: skip
