"""The bearing sensor: binary detection with acquire/release range, a gimballed camera, noise, bias,
pixel quantisation, frame rate, latency and (burst) dropouts. Range is never an output.

Camera model (pinhole, one image axis): with the gimbal at pan gamma relative to the body, a target at
camera-frame azimuth a = lambda - psi_r - gamma (positive to the left) lies at pixel column
u = f_px tan(a) from the image centre. The inertial bearing recovered from a centroid u is
lambda = wrap(psi_r + gamma + atan(u / f_px)). Noise and bias are added to a before the centroid is
rounded to whole pixels (f_px > 0).
"""

import math

from numba import njit

from .geometry import wrap_angle
from .layout import (
    P_BURST,
    P_DROPOUT,
    P_FOCAL_PX,
    P_FRAME_DT,
    P_HALF_FOV,
    P_LATENCY,
    P_NOISE,
    P_PAN_LIMIT,
    P_R_ACQ,
    P_R_REL,
    P_SENSOR_BIAS,
    P_SLEW_RATE,
    SEN_BURST,
    SEN_DROPOUT,
    SEN_FRAME_DT,
    SEN_HALF_FOV,
    SEN_LATENCY,
    SEN_NOISE,
    SEN_BIAS,
    SEN_FOCAL_PX,
    SEN_PAN_LIMIT,
    SEN_R_ACQ,
    SEN_R_REL,
    SEN_SLEW_RATE,
)
from .laws import saturate
from .random import next_normal, next_uniform


@njit(cache=True)
def sensor_params(p):
    """The sensor tuple (indices SEN_*) from the parameter vector."""
    return (
        p[P_NOISE], p[P_SENSOR_BIAS], p[P_FOCAL_PX], p[P_PAN_LIMIT], p[P_SLEW_RATE], p[P_HALF_FOV],
        p[P_FRAME_DT], p[P_LATENCY], p[P_DROPOUT], p[P_BURST], p[P_R_ACQ], p[P_R_REL],
    )  # fmt: skip


@njit(cache=True)
def is_ideal(sen):
    """True when the sensor returns the exact bearing at every step while it tracks."""
    return (
        sen[SEN_NOISE] == 0.0 and sen[SEN_BIAS] == 0.0 and sen[SEN_FOCAL_PX] == 0.0 and sen[SEN_FRAME_DT] == 0.0
        and sen[SEN_LATENCY] == 0.0 and sen[SEN_DROPOUT] == 0.0 and sen[SEN_HALF_FOV] >= math.pi
    )  # fmt: skip


@njit(cache=True)
def pixel_from_azimuth(azimuth, focal_px):
    """Centroid column [px] of a target at camera azimuth ``azimuth`` [rad]; unquantised if focal_px == 0."""
    if focal_px <= 0.0:
        return azimuth
    return float(round(focal_px * math.tan(azimuth)))


@njit(cache=True)
def bearing_from_pixel(u, gimbal_pan, psi_r, focal_px):
    """Inertial LOS angle [rad] from a centroid column ``u`` [px], the gimbal pan and the UAV heading."""
    azimuth = u if focal_px <= 0.0 else math.atan(u / focal_px)
    return wrap_angle(psi_r + gimbal_pan + azimuth)


@njit(cache=True)
def track(tracked, gimbal, azimuth_body, d, sen):
    """Detection with range hysteresis and field of view: returns (tracked, gimbal pan).

    Untracked, the camera acquires a target within the acquire range SEN_R_ACQ and within its field of
    regard (pan limit plus half field of view), pointing the gimbal at it; tracked, it loses the target
    beyond the release range SEN_R_REL or out of the camera's field of view.
    """
    pan = sen[SEN_PAN_LIMIT]
    half = sen[SEN_HALF_FOV]
    if tracked == 0.0:
        if d <= sen[SEN_R_ACQ] and abs(azimuth_body) <= pan + half:
            return 1.0, saturate(azimuth_body, -pan, pan)
        return 0.0, gimbal
    if d > sen[SEN_R_REL] or abs(wrap_angle(azimuth_body - gimbal)) > half:
        return 0.0, gimbal
    return 1.0, gimbal


@njit(cache=True)
def slew(gimbal, azimuth_body, sen, dt):
    """Gimbal pan after one control period, rate-limited toward the target, within the pan limit."""
    pan = sen[SEN_PAN_LIMIT]
    target = saturate(azimuth_body, -pan, pan)
    step = sen[SEN_SLEW_RATE] * dt
    return gimbal + saturate(wrap_angle(target - gimbal), -step, step)


@njit(cache=True)
def frame(rng, bad, lam, psi_r, gimbal, sen):
    """One camera frame of a tracked target: (rng, bad, bearing or NaN when dropped).

    Dropouts follow a two-state (Gilbert) chain whose stationary bad fraction is SEN_DROPOUT and whose
    mean bad-burst length is SEN_BURST frames (1: independent dropouts).
    """
    p = sen[SEN_DROPOUT]
    if p > 0.0:
        burst = max(sen[SEN_BURST], 1.0)
        rng, draw = next_uniform(rng)
        if bad == 0.0:
            bad = 1.0 if draw < p / (burst * (1.0 - p)) else 0.0
        else:
            bad = 0.0 if draw < 1.0 / burst else 1.0
        if bad != 0.0:
            return rng, bad, math.nan
    noise = 0.0
    if sen[SEN_NOISE] > 0.0:
        rng, n = next_normal(rng)
        noise = sen[SEN_NOISE] * n
    azimuth = wrap_angle(lam - psi_r - gimbal) + sen[SEN_BIAS] + noise
    u = pixel_from_azimuth(azimuth, sen[SEN_FOCAL_PX])
    return rng, bad, bearing_from_pixel(u, gimbal, psi_r, sen[SEN_FOCAL_PX])
