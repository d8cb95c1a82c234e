"""FULL-INFORMATION baseline: modified voltage potential, heading only, as BlueSky."""

from numba import njit

from ..core.baselines import mvp_command
from ..flight.laws import FULL_INFO, Law
from ._common import HEADING_GAIN, PROTECT


@njit(cache=True)
def command(t, psi_r, v_r, turn_rate_max, rel_x, rel_y, obstacle_vx, obstacle_vy, active, params, memory):
    """MVP command [rad/s] while active; params (protect_radius [m], heading_gain [1/s])."""
    if active == 0.0:
        return 0.0, memory
    protect, gain = params
    return mvp_command(rel_x, rel_y, obstacle_vx, obstacle_vy, psi_r, v_r, protect, gain, turn_rate_max), memory


LAW = Law(
    "mvp", command, FULL_INFO, "modified voltage potential, heading only, as BlueSky (TRUE relative state)",
    params={"protect_radius": PROTECT, "heading_gain": HEADING_GAIN}, intruders="sum",
)
