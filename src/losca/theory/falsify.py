"""Numerical falsification of Lemma 1: search the boundary of the claimed invariant set for V_dot >= 0.

The search runs over the boundary point x (polar angle theta in (0, pi): 1/d > 0), the relative heading
psi_o - psi_r, V_r in [V_r,min, V_r,max], V_o in [0, V_o,max] and |omega_tr| <= b_tr, under the exact
nonlinear dynamics (19) with the saturated law omega_r = sat(omega_tr - k eta, +-b). The rate is affine in
V_o and monotone in omega_tr, so those two take their end points; theta, psi_o - psi_r and V_r are sampled
on a grid and the best points refined by bounded local optimisation (scipy).

Paper mode tests the ball ||x|| = c_d/d_d (d/dt ||x||^2, the condition for the ball to be invariant);
strict mode tests the level set x'Px = lambda_min(P) (c_d/d_d)^2 (V_dot).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.optimize import minimize

from .. import defaults as D
from ..core.lyapunov import boundary_rate, grid_max_rate
from ..errors import ParameterError
from .certificate import Certificate, CertificateInputs, certify

__all__ = ["Counterexample", "Falsification", "boundary_max_rate", "falsify"]


@dataclass(frozen=True)
class Counterexample:
    """A boundary point and disturbance at which the set function does not decrease."""

    x1: float
    x2: float
    eta: float
    distance: float
    relative_heading: float
    uav_speed: float
    obstacle_speed: float
    tracking_rate: float
    rate: float


@dataclass(frozen=True)
class Falsification:
    mode: str
    certificate: Certificate
    claimed_obstacle_speed: float
    max_rate: float
    counterexamples: tuple[Counterexample, ...]
    numerical_obstacle_speed_max: float | None
    numerical_obstacle_speed_max_nominal_vr: float | None
    turn_rate_max: float
    grid: tuple[int, int, int] = (181, 121, 5)

    def to_dict(self) -> dict:
        return {
            "mode": self.mode,
            "claimed_obstacle_speed": self.claimed_obstacle_speed,
            "max_rate": self.max_rate,
            "counterexamples": [vars(c) for c in self.counterexamples],
            "numerical_obstacle_speed_max": self.numerical_obstacle_speed_max,
            "numerical_obstacle_speed_max_nominal_vr": self.numerical_obstacle_speed_max_nominal_vr,
            "turn_rate_max": self.turn_rate_max,
            "grid": list(self.grid),
            "certificate": self.certificate.to_dict(),
        }


def _set_matrices(cert: Certificate) -> tuple[float, float, float, float, bool]:
    P = np.array(cert.P)
    return float(P[0, 0]), float(P[0, 1]), float(P[1, 1]), float(cert.level), cert.mode == "paper"


def _searches(cert: Certificate, obstacle_speed: float, turn_rate_max: float, grid, refine: int, uav_speeds):
    """The grid's best cells, best first, and a function that refines one of them to a local maximum."""
    c = cert.inputs
    v_lo, v_hi = (c.vr_min, c.vr_max) if uav_speeds is None else uav_speeds
    p11, p12, p22, level, ball = _set_matrices(cert)
    n_theta, n_phi, n_v = grid
    thetas = np.linspace(0.0, math.pi, n_theta + 2)[1:-1]
    phis = np.linspace(-math.pi, math.pi, n_phi, endpoint=False)
    speeds = np.linspace(v_lo, v_hi, n_v if v_hi > v_lo else 1)
    v_os = np.array(sorted({0.0, float(obstacle_speed)}))
    rates = np.array(sorted({-c.btr, c.btr}))
    args = (p11, p12, p22, level, ball, c.dd, c.k, turn_rate_max)
    starts = []
    for v_o in v_os:
        for w in rates:
            for theta_block in np.array_split(thetas, refine):
                best, arg = grid_max_rate(theta_block, phis, speeds, np.array([v_o]), np.array([w]), *args)
                starts.append((best, arg))
    starts.sort(key=lambda item: -item[0])

    def refined(start) -> tuple[float, tuple]:
        best, (theta, phi, v_r, v_o, w) = start

        def negative(z):
            return -boundary_rate(z[0], z[1], z[2], v_o, w, *args)[0]

        result = minimize(
            negative, x0=[theta, phi, v_r], method="L-BFGS-B",
            bounds=[(1e-9, math.pi - 1e-9), (-math.pi - 0.1, math.pi + 0.1), (v_lo, v_hi)],
        )  # fmt: skip
        point = tuple(result.x) if -result.fun >= best else (theta, phi, v_r)
        return max(best, -float(result.fun)), (*point, v_o, w)

    return starts[: 2 * refine], refined


def boundary_max_rate(
    cert: Certificate,
    obstacle_speed: float,
    turn_rate_max: float,
    grid: tuple[int, int, int] = (181, 121, 5),
    refine: int = 8,
    uav_speeds: tuple[float, float] | None = None,
) -> tuple[float, list[tuple[float, tuple]]]:
    """Largest rate on the set boundary for V_o in [0, obstacle_speed] and V_r in ``uav_speeds``
    (default [V_r,min, V_r,max]); also the refined local maxima. A coarse grid per (V_o, omega_tr)
    corner, then bounded local optimisation from the ``2 refine`` best grid cells."""
    starts, refined = _searches(cert, obstacle_speed, turn_rate_max, grid, refine, uav_speeds)
    maxima = sorted((refined(start) for start in starts), key=lambda item: -item[0])
    return maxima[0][0], maxima


def _decreases_on_boundary(cert: Certificate, obstacle_speed: float, turn_rate_max: float, grid, uav_speeds, refine: int = 8) -> bool:
    """Whether :func:`boundary_max_rate` is < 0, stopping at the first grid cell or refined maximum
    that is not (a maximum is never below its start, so the answer is the same)."""
    starts, refined = _searches(cert, obstacle_speed, turn_rate_max, grid, refine, uav_speeds)
    return starts[0][0] < 0 and all(refined(start)[0] < 0 for start in starts)


def falsify(
    inputs: CertificateInputs | None = None,
    mode: str = "strict",
    *,
    claimed_obstacle_speed: float | None = None,
    turn_rate_max: float = D.TURN_RATE_MAX,
    grid: tuple[int, int, int] = (181, 121, 5),
    tolerance: float = 1e-4,
) -> Falsification:
    """Search for counterexamples to the claimed bound and the numerically largest invariant V_o.

    Parameters
    ----------
    claimed_obstacle_speed : float, optional
        The V_o,max to falsify; default: what (11) allows in ``mode``.
    turn_rate_max : float
        Total turn-rate saturation b of Eq. (13) [rad/s].
    tolerance : float
        Bisection tolerance of the numerical V_o,max [m/s].
    """
    if not turn_rate_max > 0 or not math.isfinite(turn_rate_max):
        raise ParameterError(f"turn_rate_max must be a finite number > 0 (got {turn_rate_max!r})")
    cert = certify(inputs, mode)
    claimed = cert.obstacle_speed_max if claimed_obstacle_speed is None else float(claimed_obstacle_speed)
    if not claimed >= 0 or not math.isfinite(claimed):
        raise ParameterError(f"claimed_obstacle_speed must be a finite number >= 0 (got {claimed!r})")
    return _falsified(cert.inputs, mode, claimed, float(turn_rate_max), tuple(grid), float(tolerance))


@lru_cache(maxsize=32)
def _falsified(inputs: CertificateInputs, mode: str, claimed: float, turn_rate_max: float, grid: tuple[int, int, int], tolerance: float) -> Falsification:
    """:func:`falsify` on checked arguments, once per process for each (``losca envelope`` asks twice)."""
    cert = certify(inputs, mode)
    top, maxima = boundary_max_rate(cert, claimed, turn_rate_max, grid)
    counterexamples = []
    seen = set()
    for value, (theta, phi, v_r, v_o, w) in maxima:
        if value < 0:
            continue
        key = (round(theta, 3), round(math.remainder(phi, 2 * math.pi), 2), round(v_o, 6), w)
        if key in seen:
            continue
        seen.add(key)
        rate, x1, x2 = boundary_rate(theta, phi, v_r, v_o, w, *_set_matrices(cert)[:4], cert.mode == "paper", cert.inputs.dd, cert.inputs.k, turn_rate_max)
        counterexamples.append(
            Counterexample(x1, x2, x1 * cert.inputs.dd, 1.0 / x2, math.remainder(phi, 2 * math.pi), v_r, v_o, w, rate)
        )

    full = _largest_invariant_speed(cert, turn_rate_max, grid, tolerance, None, claimed)
    nominal = _largest_invariant_speed(cert, turn_rate_max, grid, tolerance, (cert.inputs.vr, cert.inputs.vr), claimed)
    return Falsification(mode, cert, claimed, top, tuple(counterexamples), full, nominal, turn_rate_max, grid)


def _largest_invariant_speed(cert, turn_rate_max, grid, tolerance, uav_speeds, start) -> float | None:
    """Bisection for the largest V_o with the set function decreasing on the whole boundary;
    None when the set is not invariant even for a static obstacle."""

    def invariant(v_o: float) -> bool:
        return _decreases_on_boundary(cert, v_o, turn_rate_max, grid, uav_speeds)

    if not invariant(0.0):
        return None
    lo, hi = 0.0, max(1.0, 2.0 * start)
    while invariant(hi):
        lo, hi = hi, 2.0 * hi
        if hi > 1e3:
            return math.inf
    while hi - lo > tolerance:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if invariant(mid) else (lo, mid)
    return lo
