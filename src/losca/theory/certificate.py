"""Lemma 1 of Cichella et al. (2017): the conditions under which omega_ca = -k eta keeps d >= d_sf.

Paper mode follows the paper's own reading: P (17), W evaluated at the nominal V_r,
lambda_v = lambda_min(W) / (divisor * lambda_max(P)), the bounds (8), (10), (11), (16) and the gain bound,
and the ball ||x|| <= c_d / d_d as Omega_v (9). Strict mode repairs the proof (see :func:`certify`).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from .. import defaults as D
from ..errors import ParameterError, is_number

__all__ = ["MODES", "CertificateInputs", "Certificate", "Condition", "certify"]

_CD_BELOW_SUPREMUM = 1e-9


@dataclass(frozen=True)
class CertificateInputs:
    """Inputs of Lemma 1 (SI units). Defaults: the paper's scenario-1 values.

    Attributes
    ----------
    k : gain of Eq. (7) [1/s]
    vr, vr_min, vr_max : nominal UAV speed and its bounds, Eq. (4) [m/s]
    dd : d_d [m];  dsf : safety distance d_sf [m];  btr : tracking turn-rate bound b_tr, Eq. (5) [rad/s]
    cd : c_d; ``None`` takes the largest value (16) allows (its supremum less a relative 1e-9)
    lambda_v : lambda_v; ``None`` takes lambda_min(W) / (lambda_v_divisor lambda_max(P)) (paper: 20)
    obstacle_speed : V_o,max to test in (11) [m/s]
    detection_radius : R of Eq. (8) [m], optional;  eta0 : eta(t0) of Eq. (8) [rad], optional
    """

    k: float = D.GAIN
    vr: float = D.UAV_SPEED
    vr_min: float = D.UAV_SPEED_MIN
    vr_max: float = D.UAV_SPEED_MAX
    dd: float = D.DD
    dsf: float = D.SAFETY_DISTANCE
    btr: float = 0.0
    cd: float | None = None
    lambda_v: float | None = None
    lambda_v_divisor: float = 20.0
    obstacle_speed: float = 0.0
    detection_radius: float | None = None
    eta0: float | None = None

    def __post_init__(self) -> None:
        for name in ("k", "vr", "vr_min", "vr_max", "dd", "dsf", "lambda_v_divisor"):
            _require(name, getattr(self, name), positive=True)
        for name in ("btr", "obstacle_speed"):
            _require(name, getattr(self, name), positive=False)
        for name in ("cd", "lambda_v", "detection_radius"):
            if getattr(self, name) is not None:
                _require(name, getattr(self, name), positive=True)
        if self.eta0 is not None and not math.isfinite(self.eta0):
            raise ParameterError(f"eta0 must be finite (got {self.eta0!r})")
        if self.vr_min > self.vr_max:
            raise ParameterError(f"vr_min must be <= vr_max (got {self.vr_min:g} > {self.vr_max:g})")
        if not self.vr_min <= self.vr <= self.vr_max:
            raise ParameterError(f"vr must lie in [vr_min, vr_max] = [{self.vr_min:g}, {self.vr_max:g}] (got {self.vr:g})")


def _require(name: str, value: float, *, positive: bool) -> None:
    if not is_number(value) or not math.isfinite(value):
        raise ParameterError(f"{name} must be a finite number (got {value!r})")
    if positive and value <= 0:
        raise ParameterError(f"{name} must be > 0 (got {value:g})")
    if not positive and value < 0:
        raise ParameterError(f"{name} must be >= 0 (got {value:g})")


@dataclass(frozen=True)
class Condition:
    """One condition of Lemma 1: ``margin`` = allowed - actual (>= 0 or > 0 when it holds)."""

    name: str
    statement: str
    holds: bool
    margin: float


@dataclass(frozen=True)
class Certificate:
    """Lemma 1 evaluated. Matrices as nested lists so that :meth:`to_dict` is JSON-ready."""

    mode: str
    inputs: CertificateInputs
    P: list[list[float]]
    W: list[list[float]]
    worst_vr: float
    eig_P: list[float]
    eig_W: list[float]
    lambda_v: float
    lambda_v_max: float
    c_d: float
    c_d_max: float
    k_min: float
    obstacle_speed_max: float
    guaranteed_distance: float
    x0: list[float] | None
    x0_norm: float | None
    x0_level: float | None
    level: float
    omega_radius: float
    min_detection_radius: float | None
    conditions: dict[str, Condition] = field(default_factory=dict)

    @property
    def holds(self) -> bool:
        """True when every evaluated condition holds: then Lemma 1 gives d(t) >= d_sf."""
        return all(c.holds for c in self.conditions.values())

    def to_dict(self) -> dict:
        out = asdict(self)
        out["conditions"] = {n: {"holds": c.holds, "margin": c.margin, "statement": c.statement} for n, c in self.conditions.items()}
        out["holds"] = self.holds
        return out


def lyapunov_matrices(k: float, vr: float, vr_min: float, dd: float) -> tuple[np.ndarray, np.ndarray]:
    """P of Eq. (17)/(21) and W with A_x^T P + P A_x = -W (Appendix A)."""
    a = dd * k / vr_min
    P = np.array([[a, 1.0], [1.0, a]])
    W = np.array([[2.0 * k * k * dd / vr_min - 2.0 * vr / dd, k], [k, 2.0 * vr / dd]])
    return P, W


MODES = ("paper", "strict")


def quadratic_form(P, x) -> float:
    """x' P x for a 2 x 2 P, written out in one order (as ``(x @ P) @ x`` reads) rather than through BLAS,
    whose kernel and so whose last bits depend on the CPU."""
    row0 = x[0] * P[0][0] + x[1] * P[1][0]
    row1 = x[0] * P[0][1] + x[1] * P[1][1]
    return float(row0 * x[0] + row1 * x[1])


def _level_set_radius(P: np.ndarray, x1: float, level: float) -> float:
    """Largest x2 > 0 with [x1, x2] P [x1, x2]' <= level (NaN if there is none)."""
    a, b, c = P[1, 1], 2.0 * P[0, 1] * x1, P[0, 0] * x1 * x1 - level
    disc = b * b - 4.0 * a * c
    if disc < 0:
        return math.nan
    top = (-b + math.sqrt(disc)) / (2.0 * a)
    return top if top > 0 else math.nan


def certify(inputs: CertificateInputs | None = None, mode: str = "paper") -> Certificate:
    """Evaluate Lemma 1 and every one of its conditions.

    Parameters
    ----------
    mode : {"paper", "strict"}
        ``paper``: the paper's reading — W at the nominal V_r, Omega_v the ball ||x|| <= c_d/d_d, (11)
        as printed. ``strict``: the invariant set is the level set Omega = {x'Px <= lambda_min(P) r^2},
        r = c_d/d_d, inside the ball; W, the gain bound and (16) at the worst V_r in [V_r,min, V_r,max];
        (8) as x(t0)'Px(t0) <= lambda_min(P) r^2; (11) as lambda_max(P) rho^2 < lambda_min(P) r^2 with
        the ultimate bound rho of (23). See docs/certificate.md.
    """
    if mode not in MODES:
        raise ParameterError(f"mode must be 'paper' or 'strict' (got {mode!r})")
    if inputs is not None and not isinstance(inputs, CertificateInputs):
        raise ParameterError(f"inputs must be None (the paper's) or a CertificateInputs (got {type(inputs).__name__} {inputs!r})")
    c = inputs or CertificateInputs()
    strict = mode == "strict"
    if strict:
        candidates = [(c.vr_min, *lyapunov_matrices(c.k, c.vr_min, c.vr_min, c.dd)), (c.vr_max, *lyapunov_matrices(c.k, c.vr_max, c.vr_min, c.dd))]
        worst_vr, P, W = min(candidates, key=lambda item: np.linalg.eigvalsh(item[2])[0])
        gain_vr = c.vr_max
    else:
        worst_vr = gain_vr = c.vr
        P, W = lyapunov_matrices(c.k, c.vr, c.vr_min, c.dd)
    eig_P = np.linalg.eigvalsh(P)
    eig_W = np.linalg.eigvalsh(W)
    lp_min, lp_max, lw_min = float(eig_P[0]), float(eig_P[-1]), float(eig_W[0])
    lambda_v_max = lw_min / (2.0 * lp_max)
    lambda_v = c.lambda_v if c.lambda_v is not None else lw_min / (c.lambda_v_divisor * lp_max)
    rhs16 = (lw_min - 2.0 * lambda_v * lp_max) / (2.0 * math.sqrt(2.0) * lp_max * c.vr_max)
    c_d_max = math.sqrt(c.dd * rhs16) if rhs16 > 0 else 0.0
    c_d = c.cd if c.cd is not None else c_d_max * (1.0 - _CD_BELOW_SUPREMUM)
    if c_d <= 0:
        raise ParameterError(f"no c_d > 0 satisfies (16) for these inputs (lambda_min(W) = {lw_min:.4g}); lower lambda_v or raise k")
    k_min = max((2.0 * gain_vr / c.dd) / math.sqrt(4.0 * gain_vr / c.vr_min - 1.0), 1.0)
    omega_radius = c_d / c.dd
    if strict:
        shrink = math.sqrt(lp_min / lp_max)
        # lambda_max(P) rho^2 < lambda_min(P) r^2, rho = (V_o c_d sqrt(1+c_d^2)/d_d^2 + b_tr/d_d)/lambda_v, Eq. (23)
        vo_max = (c_d * shrink - c.btr / lambda_v) * lambda_v * c.dd / (c_d * math.sqrt(1.0 + c_d * c_d))
        statement11 = "V_o,max c_d sqrt(1+c_d^2)/(lambda_v d_d) + b_tr/lambda_v < c_d sqrt(lambda_min(P)/lambda_max(P))"
        level = lp_min * omega_radius**2
        x2_max = omega_radius * math.sqrt(lp_min * float(np.linalg.inv(P)[1, 1]))
    else:
        vo_max = (c_d - c.btr / (2.0 * lambda_v)) * lambda_v * c.dd / (c_d * math.sqrt(1.0 + c_d * c_d))
        statement11 = "V_o,max c_d sqrt(1+c_d^2)/(lambda_v d_d) + b_tr/(2 lambda_v) < c_d"
        level = omega_radius**2
        x2_max = omega_radius

    gain_statement = "k > max((2 V_r/d_d) / sqrt(4 V_r/V_r,min - 1), 1)" + (" at V_r = V_r,max" if strict else "")
    conditions = {
        "W>0": Condition("W>0", "W positive definite" + (" at the worst V_r" if strict else ""), lw_min > 0, lw_min),
        "lambda_v": Condition(
            "lambda_v", "0 < lambda_v < lambda_min(W) / (2 lambda_max(P))", 0 < lambda_v < lambda_v_max, lambda_v_max - lambda_v
        ),
        "gain": Condition("gain", gain_statement, c.k > k_min, c.k - k_min),
        "(16)": Condition(
            "(16)",
            "c_d^2/d_d < (lambda_min(W) - 2 lambda_v lambda_max(P)) / (2 sqrt(2) lambda_max(P) V_r,max)",
            c_d * c_d / c.dd < rhs16,
            rhs16 - c_d * c_d / c.dd,
        ),
        "(10)": Condition("(10)", "c_d/d_d <= 1/d_sf", omega_radius <= 1.0 / c.dsf, 1.0 / c.dsf - omega_radius),
        "(11)": Condition("(11)", statement11, c.obstacle_speed < vo_max, vo_max - c.obstacle_speed),
    }
    x0 = x0_norm = x0_level = min_radius = None
    if c.eta0 is not None and c.detection_radius is not None:
        x0 = [c.eta0 / c.dd, 1.0 / c.detection_radius]
        x0_norm = math.hypot(*x0)
        x0_level = quadratic_form(P, x0) if strict else x0_norm**2
        statement8 = "x(t0)' P x(t0) <= lambda_min(P) (c_d/d_d)^2" if strict else "||[eta(t0)/d_d, 1/R]|| <= c_d/d_d"
        conditions["(8)"] = Condition("(8)", statement8, x0_level <= level, level - x0_level)
    if c.eta0 is not None:
        x1 = c.eta0 / c.dd
        top = _level_set_radius(P, x1, level) if strict else (math.sqrt(level - x1 * x1) if level > x1 * x1 else math.nan)
        min_radius = 1.0 / top if math.isfinite(top) else math.inf

    return Certificate(
        mode=mode,
        inputs=c,
        P=P.tolist(),
        W=W.tolist(),
        worst_vr=worst_vr,
        eig_P=eig_P.tolist(),
        eig_W=eig_W.tolist(),
        lambda_v=lambda_v,
        lambda_v_max=lambda_v_max,
        c_d=c_d,
        c_d_max=c_d_max,
        k_min=k_min,
        obstacle_speed_max=max(vo_max, 0.0),
        guaranteed_distance=1.0 / x2_max,
        x0=x0,
        x0_norm=x0_norm,
        x0_level=x0_level,
        level=level,
        omega_radius=omega_radius,
        min_detection_radius=min_radius,
        conditions=conditions,
    )
