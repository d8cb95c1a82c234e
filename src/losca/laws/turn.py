"""Open loop: a full-rate turn for a fixed time from the switch-on, then the heading reached is held.

It reads no bearing: what it turns is fixed before the encounter. The hindsight bound
(:mod:`losca.evaluation.hindsight`) flies a family of these and keeps, for every encounter, the best.
"""

import math

from numba import njit

from ..core.geometry import wrap_angle
from ..flight.laws import Law, Param

FULL_RATE = 1e3
"""The turn's command [rad/s]: above any turn-rate limit, so the engine's saturation makes it a full-rate turn."""


@njit(cache=True)
def command(t, psi_r, v_r, bearing, stamp, valid, active, params, memory):
    """omega_ca = +-FULL_RATE [rad/s] (saturated to the limit) for ``duration`` s from the switch-on, then
    k wrap(psi_hold - psi_r) with psi_hold the heading at the first step after the turn, which holds it
    to within omega_tr / k; params (side, duration [s], k [1/s])."""
    side, duration, k = params
    start, hold = memory
    if active == 0.0:
        return 0.0, memory
    if start == -math.inf:
        start = t
    if t - start < duration:
        return (FULL_RATE if side == 0.0 else -FULL_RATE), (start, math.nan)
    if math.isnan(hold):
        hold = psi_r
    return k * wrap_angle(hold - psi_r), (start, hold)


LAW = Law(
    "turn", command, description="open loop: a full-rate turn for `duration` s from the switch-on, then the heading reached is held",
    params={
        "side": Param("left", doc="direction of the turn", choices=("left", "right")),
        "duration": Param(10.0, 0.0, 1e4, "s", "time turning at the full rate from the switch-on"),
        "k": Param(10.0, 1e-3, 1e3, "1/s", "gain that holds the heading reached"),
    },
    memory={"start": float("-inf"), "hold": math.nan},
)  # fmt: skip
