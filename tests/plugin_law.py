"""Laws written the way a user writes them, outside the package (see docs/laws.md)."""

import math

from numba import njit

from losca import Law, Param
from losca.core.geometry import wrap_angle
from losca.core.laws import SIDE_FIXED, tangent_step


@njit(cache=True)
def abeam_command(t, psi_r, v_r, bearing, stamp, valid, active, params, memory):
    """Turn until the obstacle sits ``offset`` off the nose, on the side it was first seen."""
    k, offset = params
    (side,) = memory
    if active == 0.0 or valid == 0.0:
        return 0.0, memory
    relative = wrap_angle(bearing - psi_r)
    if side == 0.0:
        side = 1.0 if relative >= 0.0 else -1.0
    return k * wrap_angle(relative - side * offset), (side,)


ABEAM = Law(
    "abeam", abeam_command, description="keep the obstacle `offset` off the nose, on the side first seen",
    params={"k": Param(1.0, 0.01, 10.0, "1/s", "gain"), "offset": Param(1.8, 0.0, 3.1, "rad", "relative bearing to hold")},
    memory={"side": 0.0},
)  # fmt: skip


@njit(cache=True)
def paper_again(t, psi_r, v_r, bearing, stamp, valid, active, params, memory):
    """The paper law, Eq. (7), assembled from losca's public kernels."""
    k, tau = params
    return tangent_step(t, psi_r, bearing, stamp, valid, active, memory, k, 0.0, 0.0, 1.0, SIDE_FIXED, 1.0, tau)


PAPER_AGAIN = Law(
    "tests-paper", paper_again, description="the paper law as a user law",
    params={"k": Param(1.1, 1e-6, 100.0, "1/s", "gain"), "tau": Param(0.5, 0.0, 60.0, "s", "rate filter")},
    memory={"side": 0.0, "engaged": 0.0, "stamp": float("-inf"), "bearing": 0.0, "rate": 0.0, "count": 0.0},
)  # fmt: skip


@njit(cache=True)
def faulty_command(t, psi_r, v_r, bearing, stamp, valid, active, params, memory):
    """A law with a bug once it is switched on past ``t_fail``: it raises, or (``fault`` = nan) commands NaN.
    One law for both faults, so that the tests compile one kernel specialised to it, not two."""
    fault, t_fail = params
    if active != 0.0 and t > t_fail:
        if fault == 1.0:
            return math.nan, memory
        raise ValueError("tests-faulty: switched on past t_fail")
    return 0.0, memory


FAULTY = Law(
    "tests-faulty", faulty_command, description="raises (or commands NaN) once switched on past t_fail",
    params={
        "fault": Param("raise", choices=("raise", "nan"), doc="what it does past t_fail"),
        "t_fail": Param(40.0, 0.0, 1e4, "s", "when the fault starts"),
    },
)  # fmt: skip
NAN = "tests-faulty:fault=nan:t_fail=0"
"""The faulty law commanding NaN from its first step switched on."""


@njit(cache=True)
def hard_over_command(t, psi_r, v_r, bearing, stamp, valid, active, params, memory):
    """Full turn away from each intruder as an infinite rate: +inf for one on the left, -inf for one on the right."""
    if active == 0.0:
        return 0.0, memory
    return (math.inf if math.sin(bearing - psi_r) < 0.0 else -math.inf), memory


HARD_OVER_SUM = Law("tests-hard-over", hard_over_command, description="an infinite command away from each intruder", intruders="sum")
