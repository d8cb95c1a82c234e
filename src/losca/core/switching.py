"""The avoidance switch: on by time, or by binary detection with hysteresis."""

from numba import njit

from .layout import P_LATCHED, P_R_ACQ, P_R_REL, P_SWITCH, P_T_OFF, P_T_ON, SWITCH_DETECTION, SWITCH_TIME


@njit(cache=True)
def update_switch(t, detected_range, on, p):
    """Next switch state (1.0 on, 0.0 off).

    ``detected_range`` feeds only the binary detector (acquire at d <= R_acq, release at d > R_rel);
    it never reaches the avoidance law.
    """
    mode = int(p[P_SWITCH])
    if mode == SWITCH_TIME:
        return 1.0 if (t >= p[P_T_ON] and t < p[P_T_OFF]) else 0.0
    if mode == SWITCH_DETECTION:
        if on == 0.0:
            return 1.0 if detected_range <= p[P_R_ACQ] else 0.0
        if p[P_LATCHED] == 0.0 and detected_range > p[P_R_REL]:
            return 0.0
        return 1.0
    return 0.0
