"""Outward-biased tangent flight on the side the bearing drifts to, decided from a bearing-rate filter."""

import math

from numba import njit

from ..core.geometry import HALF_PI, wrap_angle
from ..core.laws import biased_tangent, drift_decided, predicted_bearing, track_bearing
from ..flight.laws import Law, Param
from ._common import BETA, K

RATE_PRIOR = 0.2
"""Standard deviation of the bearing rate before the second bearing [rad/s]: a tenth of the largest
turn rate the law can command is the order of the rates seen at detection."""


@njit(cache=True)
def command(t, psi_r, v_r, bearing, stamp, valid, active, params, memory):
    """omega_ca = -k (eta_s + s beta) [rad/s] with s the sign of the filtered lambda_dot.

    The bearing and its rate are Kalman-filtered (:func:`~losca.core.laws.track_bearing`). When the switch
    turns on, the law holds heading until the rate is ``confidence`` standard deviations from zero and
    then keeps the obstacle on the side it is drifting to (it passes behind a crossing obstacle and
    widens a miss that would happen anyway, never dragging the obstacle across); a bearing still
    constant after ``wait`` seconds is a collision course, on which an obstacle seen on the right is
    crossing to the left (and the reverse): the law turns toward it, to pass behind. The side is
    kept while the switch stays on. params (k [1/s], beta [rad], sigma [rad], walk [rad^2/s^3],
    confidence, wait [s]).
    """
    k, beta, sigma, walk, confidence, wait, behind = params
    side, engaged, first, lam, rate, p00, p01, p11, last, count = memory
    lam, rate, p00, p01, p11, last, count = track_bearing(bearing, stamp, lam, rate, p00, p01, p11, last, count, sigma * sigma, walk, RATE_PRIOR)
    if active == 0.0:
        return 0.0, (side, 0.0, -math.inf, lam, rate, p00, p01, p11, last, count)
    if count == 0.0 or valid == 0.0:
        return 0.0, (side, engaged, first, lam, rate, p00, p01, p11, last, count)
    if first == -math.inf:
        first = t
    predicted = predicted_bearing(t, lam, rate, last)
    if engaged == 0.0:
        drifting, decided = drift_decided(t, first, count, rate, p11, confidence, wait)
        if not decided:
            return 0.0, (side, engaged, first, lam, rate, p00, p01, p11, last, count)
        relative = wrap_angle(predicted - psi_r)
        if drifting:
            side = 1.0 if rate > 0.0 else -1.0
        elif abs(relative) >= behind:
            side = 1.0 if relative <= 0.0 else -1.0
        else:
            left = abs(wrap_angle(psi_r - (predicted - HALF_PI)) + beta)
            right = abs(wrap_angle(psi_r - (predicted + HALF_PI)) - beta)
            side = 1.0 if left <= right else -1.0
        engaged = 1.0
    omega = biased_tangent(psi_r, predicted, k, side, beta)
    return omega, (side, engaged, first, lam, rate, p00, p01, p11, last, count)


LAW = Law(
    "sided", command, description="biased tangent flight on the side the filtered bearing drifts to (passes behind, never drags across)",
    params={
        "k": K, "beta": BETA,
        "sigma": Param(math.radians(0.5), 1e-6, 0.5, "rad", "bearing noise the filter assumes (1 sigma)"),
        "walk": Param(1e-5, 1e-12, 1.0, "rad^2/s^3", "spectral density of the bearing acceleration in the filter"),
        "confidence": Param(3.0, 0.0, 10.0, "", "standard deviations of the filtered rate that decide the side"),
        "wait": Param(2.0, 0.0, 60.0, "s", "longest wait for a drifting bearing"),
        "behind": Param(0.5, 0.0, 3.15, "rad", "a constant bearing at least this far off the nose is passed behind, a nearer one by the shorter turn"),
    },
    memory={"side": 0.0, "engaged": 0.0, "first": -math.inf, "bearing": 0.0, "rate": 0.0, "p00": 0.0, "p01": 0.0, "p11": 0.0,
            "stamp": -math.inf, "count": 0.0},
)  # fmt: skip
