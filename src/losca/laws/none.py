"""No avoidance: the unavoided arm of every campaign."""

from numba import njit

from ..flight.laws import Law


@njit(cache=True)
def command(t, psi_r, v_r, bearing, stamp, valid, active, params, memory):
    """omega_ca = 0 [rad/s]."""
    return 0.0, memory


LAW = Law("none", command, description="no avoidance (baseline)", continuous=True)
