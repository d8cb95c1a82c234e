"""The paper's law with the side chosen at activation (shortest turn by default)."""

from numba import njit

from ..core.laws import tangent_step
from ..flight.laws import Law, Param
from ._common import POLICY_DOC, SIDE_DOC, TANGENT_MEMORY, TAU, K, fixed_side


@njit(cache=True)
def command(t, psi_r, v_r, bearing, stamp, valid, active, params, memory):
    """omega_ca = -k eta_s [rad/s]; params (k [1/s], policy, side, tau [s])."""
    k, policy, side, tau = params
    return tangent_step(t, psi_r, bearing, stamp, valid, active, memory, k, 0.0, 0.0, 1.0, policy, 1.0 if side == 0.0 else -1.0, tau)


LAW = Law(
    "mirrored", command, description="omega_ca = -k eta_s with the side chosen at activation",
    params={
        "k": K, "policy": Param("shortest", doc=POLICY_DOC, choices=("fixed", "shortest", "pass-behind")),
        "side": Param("right", doc=SIDE_DOC, choices=("left", "right")), "tau": TAU,
    },
    memory=TANGENT_MEMORY, continuous=fixed_side,
)  # fmt: skip
