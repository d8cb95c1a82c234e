"""FULL-INFORMATION baseline: the collision-cone heading choice."""

from numba import njit

from ..core.baselines import velocity_obstacle_command
from ..flight.laws import FULL_INFO, Law
from ._common import HEADING_GAIN, PROTECT


@njit(cache=True)
def command(t, psi_r, v_r, turn_rate_max, rel_x, rel_y, obstacle_vx, obstacle_vy, active, params, memory):
    """Collision-cone command [rad/s] while active; params (protect_radius [m], heading_gain [1/s])."""
    if active == 0.0:
        return 0.0, memory
    protect, gain = params
    return velocity_obstacle_command(rel_x, rel_y, obstacle_vx, obstacle_vy, psi_r, v_r, protect, gain, turn_rate_max), memory


LAW = Law(
    "velocity-obstacle", command, FULL_INFO, "collision-cone heading choice (TRUE relative state)",
    params={"protect_radius": PROTECT, "heading_gain": HEADING_GAIN}, intruders="most-threatening",
)
