"""The avoidance switch: on by time, or by binary detection with hysteresis."""

from numba import njit

from .layout import (
    P_LATCHED,
    P_R_ACQ,
    P_R_REL,
    P_SWITCH,
    P_T_OFF,
    P_T_ON,
    SW_LATCHED,
    SW_MODE,
    SW_R_ACQ,
    SW_R_REL,
    SW_T_OFF,
    SW_T_ON,
    SWITCH_DETECTION,
    SWITCH_TIME,
)


@njit(cache=True)
def switch_params(p):
    """The switch's parameter tuple (indices SW_*) from the parameter vector."""
    return (p[P_SWITCH], p[P_T_ON], p[P_T_OFF], p[P_R_ACQ], p[P_R_REL], p[P_LATCHED])


@njit(cache=True)
def update_switch(t, detected_range, on, sw):
    """Next switch state (1.0 on, 0.0 off) from the switch tuple ``sw``.

    ``detected_range`` feeds only the binary detector (acquire at d <= R_acq, release at d > R_rel);
    it never reaches the avoidance law.
    """
    mode = int(sw[SW_MODE])
    if mode == SWITCH_TIME:
        return 1.0 if (t >= sw[SW_T_ON] and t < sw[SW_T_OFF]) else 0.0
    if mode == SWITCH_DETECTION:
        if on == 0.0:
            return 1.0 if detected_range <= sw[SW_R_ACQ] else 0.0
        if sw[SW_LATCHED] == 0.0 and detected_range > sw[SW_R_REL]:
            return 0.0
        return 1.0
    return 0.0
