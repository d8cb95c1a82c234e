"""The avoidance switch: on by time, or by binary detection with hysteresis."""

from numba import njit

from .layout import (
    P_LATCHED,
    P_SWITCH,
    P_T_OFF,
    P_T_ON,
    SW_LATCHED,
    SW_MODE,
    SW_T_OFF,
    SW_T_ON,
    SWITCH_DETECTION,
    SWITCH_TIME,
)


@njit(cache=True)
def switch_params(p):
    """The switch's parameter tuple (indices SW_*) from the parameter vector."""
    return (p[P_SWITCH], p[P_T_ON], p[P_T_OFF], p[P_LATCHED])


@njit(cache=True)
def update_switch(t, seen, on, sw):
    """Next switch state (1.0 on, 0.0 off) from the switch tuple ``sw``.

    Detection mode is LOS-only: ``seen`` says whether the sensor holds a recent bearing (and, when the
    threat test is on, a near-constant one). It switches on when seen and, unless latched, off when not.
    The sensor's own acquire/release ranges give the hysteresis.
    """
    mode = int(sw[SW_MODE])
    if mode == SWITCH_TIME:
        return 1.0 if (t >= sw[SW_T_ON] and t < sw[SW_T_OFF]) else 0.0
    if mode == SWITCH_DETECTION:
        if on == 0.0:
            return 1.0 if seen != 0.0 else 0.0
        if sw[SW_LATCHED] == 0.0 and seen == 0.0:
            return 0.0
        return 1.0
    return 0.0
