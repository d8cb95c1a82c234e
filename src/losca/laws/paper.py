"""The paper's law, Eq. (7): omega_ca = -k eta, the obstacle kept on the left."""

from numba import njit

from ..core.laws import SIDE_FIXED, tangent_step
from ..flight.laws import Law
from ._common import TANGENT_MEMORY, TAU, K


@njit(cache=True)
def command(t, psi_r, v_r, bearing, stamp, valid, active, params, memory):
    """omega_ca = -k eta [rad/s], eta of Eq. (3) on the dead-reckoned bearing; params (k [1/s], tau [s])."""
    k, tau = params
    return tangent_step(t, psi_r, bearing, stamp, valid, active, memory, k, 0.0, 0.0, 1.0, SIDE_FIXED, 1.0, tau)


LAW = Law(
    "paper", command, description="omega_ca = -k eta, Eq. (7): obstacle kept on the left",
    params={"k": K, "tau": TAU}, memory=TANGENT_MEMORY, continuous=True,
)  # fmt: skip
