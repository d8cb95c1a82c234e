"""Bearing-sensor specs and built-in profiles; the camera model (re-exported from the kernels).

A sensor never outputs range: it reports bearings (inertial LOS angles) with a time stamp, or nothing.
The pieces compose; each is optional (defaults: the ideal sensor, exact and omnidirectional at every
control step):

- binary detection: acquire within the acquire range, lose beyond the release range (the switch's);
- a camera on a gimbal: field of view, pan limit, slew rate; acquisition within the field of regard;
- Gaussian bearing noise and bias (on the camera azimuth), quantisation to whole pixels;
- frame rate (bearings held between frames), latency (delivered late, stamped at capture);
- dropouts: a two-state chain with a stationary dropped fraction and a mean burst length.

Coast policy (in the laws): a missing bearing never becomes a NaN command. The law dead-reckons the
last bearing with its filtered rate for at most ``coast_time`` past the sensor's own frame period and
latency, then commands omega_ca = 0 (hold heading) until a bearing returns.
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import Field, model_validator

from ..core.layout import pack
from ..core.sensors import SENSOR, bearing_from_pixel, pixel_from_azimuth
from ..errors import ScenarioError
from ..spec import Spec

__all__ = ["PROFILES", "SensorSpec", "bearing_from_pixel", "pixel_from_azimuth", "sensor_profile", "sensor_rows"]


class SensorSpec(Spec):
    """A bearing sensor (angles in degrees here, SI inside); every field optional.

    Attributes
    ----------
    name : str
        Label in outputs.
    noise_deg : float
        Gaussian bearing noise, 1 sigma, on the camera azimuth [deg].
    bias_deg : float
        Constant bearing bias [deg].
    image_width_px : int, optional
        Image width [px]: bearings are quantised to whole pixels of a pinhole camera (None: not).
    half_fov_deg : float
        Half field of view [deg] (180: omnidirectional).
    half_vfov_deg : float
        Half the vertical field of view about the horizon [deg] (90: no limit). The gimbal pans only, so
        an intruder more than this far above or below the UAV's horizon is not seen.
    pan_limit_deg : float
        Gimbal pan limit [deg] (0: fixed camera).
    slew_rate_deg_s : float, optional
        Gimbal slew rate [deg/s] (None: instantaneous).
    frame_rate_hz : float, optional
        Frame rate [Hz] (None: a bearing every control step).
    latency_s : float
        Delivery latency [s]; bearings keep their capture time stamp.
    dropout : float
        Stationary fraction of dropped frames, in [0, 1).
    burst_length : float
        Mean dropout burst length [frames] (1: independent dropouts).
    """

    name: str = "custom"
    noise_deg: float = Field(default=0.0, ge=0.0, le=180.0)
    bias_deg: float = Field(default=0.0, ge=-180.0, le=180.0)
    image_width_px: int | None = Field(default=None, ge=2, le=100_000)
    half_fov_deg: float = Field(default=180.0, gt=0.0, le=180.0)
    half_vfov_deg: float = Field(default=90.0, gt=0.0, le=90.0)
    pan_limit_deg: float = Field(default=180.0, ge=0.0, le=180.0)
    slew_rate_deg_s: float | None = Field(default=None, gt=0.0, le=1e5)
    frame_rate_hz: float | None = Field(default=None, gt=0.0, le=1e4)
    latency_s: float = Field(default=0.0, ge=0.0, le=60.0)
    dropout: float = Field(default=0.0, ge=0.0, le=0.99)
    burst_length: float = Field(default=1.0, ge=1.0, le=1e4)

    @model_validator(mode="after")
    def _pixels(self) -> SensorSpec:
        if self.image_width_px is not None and self.half_fov_deg >= 90.0:
            raise ValueError(f"sensor.image_width_px needs sensor.half_fov_deg < 90 (got {self.half_fov_deg:g})")
        return self

    @property
    def focal_px(self) -> float:
        """Pinhole focal length [px], 0 without quantisation."""
        if self.image_width_px is None:
            return 0.0
        return (self.image_width_px / 2.0) / math.tan(math.radians(self.half_fov_deg))

    @property
    def delay(self) -> float:
        """Oldest age of a bearing in normal operation: a frame period plus the latency [s]."""
        return (0.0 if self.frame_rate_hz is None else 1.0 / self.frame_rate_hz) + self.latency_s


PROFILES = {
    "ideal": SensorSpec(name="ideal"),
    "camera-good": SensorSpec(
        name="camera-good", noise_deg=0.5, image_width_px=1920, half_fov_deg=30.0, half_vfov_deg=18.0, slew_rate_deg_s=90.0,
        frame_rate_hz=30.0, latency_s=0.05, dropout=0.02,
    ),
    "camera-poor": SensorSpec(
        name="camera-poor", noise_deg=2.0, image_width_px=640, half_fov_deg=60.0, half_vfov_deg=52.4, pan_limit_deg=0.0,
        frame_rate_hz=10.0, latency_s=0.2, dropout=0.15, burst_length=3.0,
    ),
}  # fmt: skip


def sensor_profile(name: str | SensorSpec) -> SensorSpec:
    """A built-in sensor profile.

    Parameters
    ----------
    name : str or SensorSpec
        ``ideal``, ``camera-good`` or ``camera-poor``; a :class:`SensorSpec` is returned as is.

    Returns
    -------
    SensorSpec
    """
    if isinstance(name, SensorSpec):
        return name
    if not isinstance(name, str):
        raise ScenarioError(f"sensor must be a profile name ({', '.join(PROFILES)}) or a SensorSpec (got {type(name).__name__} {name!r})")
    if name not in PROFILES:
        raise ScenarioError(f"unknown sensor profile {name!r}: choose one of {', '.join(PROFILES)}")
    return PROFILES[name]


def sensor_rows(sensor: SensorSpec, acquire_range, release_range) -> np.ndarray:
    """Kernel rows (layout :data:`~losca.core.sensors.SENSOR`, SI) of a sensor.

    Parameters
    ----------
    sensor : SensorSpec
        The sensor.
    acquire_range, release_range : float or ndarray
        The detector's acquire and release ranges [m] (scalars or one per encounter).

    Returns
    -------
    ndarray
        One row, or one per encounter.
    """
    return pack(
        SENSOR,
        {
            "noise": math.radians(sensor.noise_deg),
            "bias": math.radians(sensor.bias_deg),
            "focal_px": sensor.focal_px,
            "pan_limit": math.radians(sensor.pan_limit_deg),
            "slew_rate": math.inf if sensor.slew_rate_deg_s is None else math.radians(sensor.slew_rate_deg_s),
            "half_fov": math.radians(sensor.half_fov_deg),
            "frame_dt": 0.0 if sensor.frame_rate_hz is None else 1.0 / sensor.frame_rate_hz,
            "latency": sensor.latency_s,
            "dropout": sensor.dropout,
            "burst": sensor.burst_length,
            "acquire_range": acquire_range,
            "release_range": release_range,
            "half_vfov": math.radians(sensor.half_vfov_deg),
        },
    )
