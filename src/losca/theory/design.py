"""Design search over the certificate's free parameters (d_d, c_d, lambda_v, k) for given vehicle limits.

Objectives: maximise the guaranteed obstacle speed (with (8) when a detection radius and eta(t0) are
given), or minimise the detection radius that (8) needs for a given obstacle speed. Every candidate is
evaluated by :func:`losca.certificate.certify`, the one implementation of Lemma 1; c_d is searched as a
fraction of the largest value (16) allows and lambda_v as a fraction of its upper bound
lambda_min(W)/(2 lambda_max(P)). A log grid is refined by Nelder-Mead from the best feasible points.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np
from scipy.optimize import minimize

from ..errors import ParameterError
from .certificate import Certificate, CertificateInputs, certify

__all__ = ["Design", "DesignResult", "design_search"]

OBJECTIVES = ("speed", "radius")


@dataclass(frozen=True)
class Design:
    k: float
    dd: float
    cd: float
    lambda_v: float
    objective: float
    certificate: Certificate


@dataclass(frozen=True)
class DesignResult:
    mode: str
    objective: str
    best: Design | None
    table: list[Design]
    evaluated: int

    def to_dict(self) -> dict:
        def row(d: Design) -> dict:
            return {"k": d.k, "dd": d.dd, "cd": d.cd, "lambda_v": d.lambda_v, "objective": d.objective}

        return {
            "mode": self.mode,
            "objective": self.objective,
            "best": None if self.best is None else {**row(self.best), "certificate": self.best.certificate.to_dict()},
            "table": [row(d) for d in self.table],
            "evaluated": self.evaluated,
        }


@lru_cache(maxsize=4096)
def _probe(base: CertificateInputs, mode: str, k: float, dd: float, lv_frac: float) -> Certificate:
    """The certificate at the largest c_d (16) allows, which fixes c_d's scale and lambda_v (the grid's
    c_d fractions share it)."""
    return certify(replace(base, k=k, dd=dd, cd=None, lambda_v=None, lambda_v_divisor=2.0 / lv_frac), mode)


def _candidate(base: CertificateInputs, mode: str, objective: str, k: float, dd: float, cd_frac: float, lv_frac: float):
    """Certificate of one design point, and its objective (None when infeasible)."""
    if not (0.0 < cd_frac < 1.0 and 0.0 < lv_frac < 1.0 and k > 0 and dd > 0):
        return None, None
    try:
        probe = _probe(base, mode, float(k), float(dd), float(lv_frac))
        cert = certify(replace(base, k=k, dd=dd, cd=cd_frac * probe.c_d_max, lambda_v=probe.lambda_v), mode)
    except ParameterError:
        return None, None
    needed = [c for name, c in cert.conditions.items() if not (objective == "radius" and name == "(8)")]
    if not all(c.holds for c in needed):
        return cert, None
    if objective == "speed":
        if base.detection_radius is None and dd / cert.c_d > DETECTION_RADIUS_MAX:
            return cert, None  # it would need the obstacle detected farther away than any sensor sees
        return cert, cert.obstacle_speed_max
    radius = cert.min_detection_radius
    return cert, (None if radius is None or not math.isfinite(radius) else -radius)


def design_search(
    inputs: CertificateInputs | None = None,
    mode: str = "paper",
    objective: str = "speed",
    grid: tuple[int, int, int, int] = (12, 16, 8, 6),
    keep: int = 10,
) -> DesignResult:
    """Search (k, d_d, c_d, lambda_v) for the best certified design; see the module docstring.

    ``inputs`` supplies the vehicle limits (vr, vr_min, vr_max, btr), d_sf, and for ``objective="speed"``
    optionally eta0 and detection_radius (then (8) must hold); for ``objective="radius"`` the target
    obstacle speed (``obstacle_speed`` > 0) and eta0.
    """
    base = inputs or CertificateInputs()
    if objective not in OBJECTIVES:
        raise ParameterError(f"objective must be 'speed' or 'radius' (got {objective!r})")
    if objective == "radius" and (base.eta0 is None or base.obstacle_speed <= 0):
        raise ParameterError("objective 'radius' needs eta0 and an obstacle speed > 0 (--eta0, --vo-max)")
    n_k, n_d, n_c, n_l = grid
    found: list[Design] = []
    evaluated = 0
    (k_low, k_high), (dd_low, dd_high) = GAIN_RANGE, DD_RANGE
    gains = [k for k in np.geomspace(0.3, 30.0, n_k) if k_low <= k <= k_high]
    for k in gains:
        for dd in np.geomspace(2.0, dd_high, n_d):
            for cf in np.linspace(0.05, 0.995, n_c):
                for lf in np.linspace(0.05, 0.95, n_l):
                    cert, value = _candidate(base, mode, objective, k, dd, cf, lf)
                    evaluated += 1
                    if value is not None:
                        found.append(Design(k, dd, cert.c_d, cert.lambda_v, value, cert))
    found.sort(key=lambda d: -d.objective)
    refined = []
    for start in found[:3]:
        probe = certify(replace(base, k=start.k, dd=start.dd, cd=None, lambda_v=start.lambda_v), mode)
        z0 = np.array([
            math.log(start.k), math.log(start.dd),
            _logit(start.cd / probe.c_d_max), _logit(start.lambda_v / start.certificate.lambda_v_max),
        ])  # fmt: skip

        def cost(z):
            nonlocal evaluated
            evaluated += 1
            if not (k_low <= math.exp(z[0]) <= k_high and dd_low <= math.exp(z[1]) <= dd_high):
                return math.inf
            _, value = _candidate(base, mode, objective, math.exp(z[0]), math.exp(z[1]), _expit(z[2]), _expit(z[3]))
            return -value if value is not None else math.inf

        result = minimize(cost, z0, method="Nelder-Mead", options={"xatol": 1e-6, "fatol": 1e-12, "maxiter": 600})
        z = result.x
        cert, value = _candidate(base, mode, objective, math.exp(z[0]), math.exp(z[1]), _expit(z[2]), _expit(z[3]))
        if value is not None:
            refined.append(Design(math.exp(z[0]), math.exp(z[1]), cert.c_d, cert.lambda_v, value, cert))
    ranked = sorted(refined + found, key=lambda d: -d.objective)
    best = ranked[0] if ranked else None
    if best is not None:
        best = replace(best, objective=best.objective if objective == "speed" else -best.objective)
    table = [d if objective == "speed" else replace(d, objective=-d.objective) for d in ranked[:keep]]
    return DesignResult(mode, objective, best, table, evaluated)


GAIN_RANGE = (0.1, 10.0)
"""Gains k searched [1/s]: beyond 10 1/s the law saturates the 0.2 rad/s turn rate at eta = 0.02 rad."""
DD_RANGE = (1.0, 5000.0)
"""d_d searched [m]."""
DETECTION_RADIUS_MAX = 20_000.0
"""Without a given detection radius, a design may need detection at most this far [m] (d_d / c_d)."""


def _logit(p: float) -> float:
    p = min(max(p, 1e-12), 1 - 1e-12)
    return math.log(p / (1 - p))


def _expit(z: float) -> float:
    return 1.0 / (1.0 + math.exp(-z))
