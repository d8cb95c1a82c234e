"""The avoidance switch: on by time, or by binary detection with hysteresis; the bearing-rate threat test."""

import math

from numba import njit

from .laws import filter_bearing
from .layout import layout

NEVER = 0.0
TIME = 1.0  # on for t_on <= t < t_off
DETECTION = 2.0  # on while a recent bearing exists (the sensor's acquire/release ranges give the hysteresis)

SWITCH = layout("Switch", "mode t_on t_off latched coast_time threat_rate threat_tau")
"""mode; t_on, t_off [s]; latched (1: stays on); coast_time [s]: a bearing is valid this long after its
capture; threat_rate [rad/s]: detection counts only while |filtered lambda_dot| <= this (0: off);
threat_tau [s]: the threat filter's time constant."""

THREAT_MEMORY = (-math.inf, 0.0, 0.0, 0.0)  # the threat filter's state, as filter_bearing's


@njit(cache=True)
def update_switch(t, seen, on, sw):
    """Next switch state (1.0 on, 0.0 off) from the switch tuple ``sw`` (layout :data:`SWITCH`).

    Detection mode is LOS-only: ``seen`` says whether the sensor holds a valid bearing (and, when the
    threat test is on, a near-constant one). It switches on when seen and, unless latched, off when not.
    """
    mode = sw[SWITCH.mode]
    if mode == TIME:
        return 1.0 if (t >= sw[SWITCH.t_on] and t < sw[SWITCH.t_off]) else 0.0
    if mode == DETECTION:
        if on == 0.0:
            return 1.0 if seen != 0.0 else 0.0
        if sw[SWITCH.latched] == 0.0 and seen == 0.0:
            return 0.0
        return 1.0
    return 0.0


@njit(cache=True)
def threat_test(bearing, stamp, threat, sw):
    """Bearing-rate threat test: (new filter state, confirmed).

    Confirmed while the filtered |lambda_dot| is at most SWITCH.threat_rate (a constant bearing means
    a collision course), after three bearings; always confirmed when the test is off.
    """
    limit = sw[SWITCH.threat_rate]
    if limit <= 0.0:
        return threat, True
    last_stamp, last_bearing, rate, count = filter_bearing(bearing, stamp, threat[0], threat[1], threat[2], threat[3], sw[SWITCH.threat_tau])
    return (last_stamp, last_bearing, rate, count), count >= 3.0 and abs(rate) <= limit
