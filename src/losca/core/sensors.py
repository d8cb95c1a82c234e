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

from .geometry import los_angle, wrap_angle
from .laws import saturate
from .layout import layout
from .random import next_normal, next_uniform

SENSOR = layout(
    "Sensor", "noise bias focal_px pan_limit slew_rate half_fov frame_dt latency dropout burst acquire_range release_range half_vfov"
)
"""noise, bias [rad] (1 sigma, on the camera azimuth); focal_px (0: no quantisation); pan_limit [rad];
slew_rate [rad/s]; half_fov [rad]; frame_dt [s] (0: every control step); latency [s]; dropout
(stationary dropped fraction); burst (mean dropout burst [frames]); acquire_range, release_range [m]
(slant range); half_vfov: half the vertical field of view about the horizon [rad] (pi/2: no limit)."""

@njit(cache=True)
def is_ideal(sen):
    """True when the sensor returns the exact bearing at every step while it tracks."""
    return (
        sen[SENSOR.noise] == 0.0 and sen[SENSOR.bias] == 0.0 and sen[SENSOR.focal_px] == 0.0 and sen[SENSOR.frame_dt] == 0.0
        and sen[SENSOR.latency] == 0.0 and sen[SENSOR.dropout] == 0.0 and sen[SENSOR.half_fov] >= math.pi
        and sen[SENSOR.half_vfov] >= 0.5 * math.pi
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
def track(tracked, gimbal, azimuth_body, elevation, d, sen):
    """Detection with range hysteresis and field of view: returns (tracked, gimbal pan).

    Untracked, the camera acquires a target within the acquire range SENSOR.acquire_range and within its field of
    regard (pan limit plus half field of view, and the vertical field of view), pointing the gimbal at it;
    tracked, it loses the target beyond the release range SENSOR.release_range or out of the camera's
    field of view. ``d`` is the slant range [m], ``elevation`` the target's angle above the horizon [rad]
    (the gimbal pans only; the camera looks along the horizon of the level UAV).
    """
    pan = sen[SENSOR.pan_limit]
    half = sen[SENSOR.half_fov]
    seen = abs(elevation) <= sen[SENSOR.half_vfov]
    if tracked == 0.0:
        if d <= sen[SENSOR.acquire_range] and abs(azimuth_body) <= pan + half and seen:
            return 1.0, saturate(azimuth_body, -pan, pan)
        return 0.0, gimbal
    if d > sen[SENSOR.release_range] or abs(wrap_angle(azimuth_body - gimbal)) > half or not seen:
        return 0.0, gimbal
    return 1.0, gimbal


@njit(cache=True)
def slew(gimbal, azimuth_body, sen, dt):
    """Gimbal pan after one control period, rate-limited toward the target, within the pan limit."""
    pan = sen[SENSOR.pan_limit]
    target = saturate(azimuth_body, -pan, pan)
    step = sen[SENSOR.slew_rate] * dt
    return gimbal + saturate(wrap_angle(target - gimbal), -step, step)


@njit(cache=True)
def frame(rng, bad, lam, psi_r, gimbal, sen):
    """One camera frame of a tracked target: (rng, bad, bearing or NaN when dropped).

    Dropouts follow a two-state (Gilbert) chain whose stationary bad fraction is SENSOR.dropout and whose
    mean bad-burst length is SENSOR.burst frames (1: independent dropouts).
    """
    p = sen[SENSOR.dropout]
    if p > 0.0:
        burst = max(sen[SENSOR.burst], 1.0)
        rng, draw = next_uniform(rng)
        if bad == 0.0:
            bad = 1.0 if draw < p / (burst * (1.0 - p)) else 0.0
        else:
            bad = 0.0 if draw < 1.0 / burst else 1.0
        if bad != 0.0:
            return rng, bad, math.nan
    noise = 0.0
    if sen[SENSOR.noise] > 0.0:
        rng, n = next_normal(rng)
        noise = sen[SENSOR.noise] * n
    azimuth = wrap_angle(lam - psi_r - gimbal) + sen[SENSOR.bias] + noise
    u = pixel_from_azimuth(azimuth, sen[SENSOR.focal_px])
    return rng, bad, bearing_from_pixel(u, gimbal, psi_r, sen[SENSOR.focal_px])


@njit(cache=True)
def queue_depth(sen, dt):
    """Slots the latency queue needs: every frame captured within one latency, and two to spare."""
    if is_ideal(sen):
        return 1
    return int(math.ceil(sen[SENSOR.latency] / max(sen[SENSOR.frame_dt], dt))) + 2


SENSOR_MEMORY = (0.0, 0.0, 0.0, 0.0, 0, 0, math.nan, -math.inf)
"""tracked, gimbal pan [rad], dropout chain state, next frame time [s], queue head, queue length,
delivered bearing [rad], its capture time [s] (-inf: none yet); the noise stream is carried apart."""


@njit(cache=True, inline="always")
def sense(t, dt, x_r, y_r, psi_r, x_o, y_o, d, dz, uses_bearing, sen, ideal, state, rng, queue_t, queue_b, queue_s):
    """One control step of the sensor: detect, slew, capture a frame, deliver what the latency releases.

    The true horizontal range ``d`` and height difference ``dz`` (target minus UAV) [m] only decide
    whether a bearing exists (slant acquire/release ranges, vertical field of view); they never leave
    this function; the bearing is the horizontal LOS angle. ``queue_*`` (length :func:`queue_depth`) hold captured bearings in flight.

    Returns
    -------
    tuple
        (new state, layout :data:`SENSOR_MEMORY`; new noise-stream state; the delivered bearing [rad];
        its capture time [s]; True while nothing is tracked or in flight, so that nothing can change).
    """
    tracked, gimbal, bad, next_frame, head, length, bearing, stamp = state
    depth = queue_t.shape[0]
    slant = d if dz == 0.0 else math.sqrt(d * d + dz * dz)
    if uses_bearing and (tracked != 0.0 or slant <= sen[SENSOR.acquire_range]):
        lam = los_angle(x_r, y_r, x_o, y_o)
        azimuth = wrap_angle(lam - psi_r)
        elevation = 0.0 if dz == 0.0 else math.atan2(dz, d)
        tracked, gimbal = track(tracked, gimbal, azimuth, elevation, slant, sen)
        if tracked != 0.0:
            if ideal:
                bearing, stamp = lam, t
            else:
                gimbal = slew(gimbal, azimuth, sen, dt)
                if t >= next_frame:
                    frame_dt = sen[SENSOR.frame_dt]
                    next_frame = max(next_frame + frame_dt, t - frame_dt) if frame_dt > 0.0 else t
                    rng, bad, measured = frame(rng, bad, lam, psi_r, gimbal, sen)
                    if measured == measured and length < depth:
                        slot = (head + length) % depth
                        queue_t[slot] = t + sen[SENSOR.latency]
                        queue_b[slot] = measured
                        queue_s[slot] = t
                        length += 1
    while length > 0 and queue_t[head] <= t:
        bearing, stamp = queue_b[head], queue_s[head]
        head = (head + 1) % depth
        length -= 1
    idle = tracked == 0.0 and length == 0
    return (tracked, gimbal, bad, next_frame, head, length, bearing, stamp), rng, bearing, stamp, idle
