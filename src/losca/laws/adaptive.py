"""The biased law with more outward tilt on a near-constant bearing."""

from numba import njit

from ..core.laws import tangent_step
from ..flight.laws import Law, Param
from ._common import POLICY, SIDE, TANGENT_MEMORY, TAU, K


@njit(cache=True)
def command(t, psi_r, v_r, bearing, stamp, valid, active, params, memory):
    """omega_ca = -k (eta_s + s beta (1 + gain exp(-|lambda_dot| / rate))) [rad/s]; params (k [1/s],
    beta [rad], gain, rate [rad/s], policy, side, tau [s])."""
    k, beta, gain, rate, policy, side, tau = params
    return tangent_step(t, psi_r, bearing, stamp, valid, active, memory, k, beta, gain, rate, policy, 1.0 if side == 0.0 else -1.0, tau)


LAW = Law(
    "adaptive", command,
    description="biased, with beta (1 + gain exp(-|lambda_dot|/rate)): more outward tilt on a near-constant bearing",
    params={
        "k": K, "beta": Param(0.3, 0.0, 1.5, "rad", "base bias"), "gain": Param(1.0, 0.0, 20.0, "", "bias boost"),
        "rate": Param(0.01, 1e-6, 1.0, "rad/s", "bearing-rate scale"), "policy": POLICY, "side": SIDE, "tau": TAU,
    },
    memory=TANGENT_MEMORY,
)  # fmt: skip
