"""The outward-biased tangent law: omega_ca = -k (eta_s + s beta)."""

from numba import njit

from ..core.laws import tangent_step
from ..flight.laws import Law
from ._common import BETA, POLICY, SIDE, TANGENT_MEMORY, TAU, K, fixed_side


@njit(cache=True)
def command(t, psi_r, v_r, bearing, stamp, valid, active, params, memory):
    """omega_ca = -k (eta_s + s beta) [rad/s]: drives eta_s to -s beta, so that the range opens past a
    static obstacle; params (k [1/s], beta [rad], policy, side, tau [s])."""
    k, beta, policy, side, tau = params
    return tangent_step(t, psi_r, bearing, stamp, valid, active, memory, k, beta, 0.0, 1.0, policy, 1.0 if side == 0.0 else -1.0, tau)


LAW = Law(
    "biased", command, description="omega_ca = -k (eta_s + s beta): tangent flight tilted outward by beta",
    params={"k": K, "beta": BETA, "policy": POLICY, "side": SIDE, "tau": TAU},
    memory=TANGENT_MEMORY, continuous=fixed_side,
)  # fmt: skip
