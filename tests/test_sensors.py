"""Sensor statistics measured from generated streams, the camera model, the coast policy."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from losca import ScenarioError
from losca.core.sensors import bearing_from_pixel, frame, pixel_from_azimuth
from losca.evaluation.encounters import draw_encounters, load_campaign_spec, lower
from losca.flight.laws import make_law
from losca.flight.sensors import PROFILES, SensorSpec, sensor_profile, sensor_rows
from losca.flight.sim import fly_single


def _sensor_tuple(spec: SensorSpec):
    return tuple(sensor_rows(spec, 1e3, 1e3))


def _frames(spec: SensorSpec, n: int, lam=0.3, seed=1):
    sen = _sensor_tuple(spec)
    rng, bad, out = np.uint64(seed), 0.0, np.empty(n)
    for i in range(n):
        rng, bad, out[i] = frame(rng, bad, lam, 0.1, 0.2, sen)
        rng = np.uint64(rng)  # numba hands the uint64 state back as a Python int
    return out


def test_noise_and_bias_statistics():
    spec = SensorSpec(noise_deg=0.5, bias_deg=0.2)
    b = _frames(spec, 40_000)
    err = np.degrees(b - 0.3)
    assert err.mean() == pytest.approx(0.2, abs=0.01)
    assert err.std() == pytest.approx(0.5, rel=0.02)


def test_dropout_fraction_and_burst_length():
    spec = SensorSpec(dropout=0.15, burst_length=3.0)
    dropped = np.isnan(_frames(spec, 200_000))
    assert dropped.mean() == pytest.approx(0.15, abs=0.01)
    edges = np.diff(np.concatenate([[0], dropped.astype(np.int8), [0]]))
    runs = np.flatnonzero(edges == -1) - np.flatnonzero(edges == 1)
    assert runs.mean() == pytest.approx(3.0, rel=0.05)
    independent = np.isnan(_frames(SensorSpec(dropout=0.02), 200_000))
    assert independent.mean() == pytest.approx(0.02, abs=0.002)


def test_quantisation_to_pixels():
    spec = SensorSpec(image_width_px=640, half_fov_deg=30.0)
    f = spec.focal_px
    assert f == pytest.approx(320 / math.tan(math.radians(30)))
    b = _frames(spec, 10)
    expected = bearing_from_pixel(float(round(f * math.tan(0.3 - 0.1 - 0.2))), 0.2, 0.1, f)
    np.testing.assert_array_equal(b, expected)
    assert abs(b[0] - 0.3) <= 0.5 * math.atan(1 / f) + 1e-12


def test_camera_model_round_trip():
    f = 800.0
    for azimuth in (-0.5, 0.0, 0.123, 0.7):
        u = f * math.tan(azimuth)
        assert bearing_from_pixel(u, 0.4, 1.0, f) == pytest.approx(azimuth + 1.4)
        assert pixel_from_azimuth(azimuth, f) == round(u)


def _stream(profile: str, law):
    spec = load_campaign_spec("straight-line-v1")
    draws = draw_encounters(spec, np.random.default_rng(3), 0, 6)
    batch = lower(spec, draws, True, law, PROFILES[profile])
    return [fly_single(batch, j)[0] for j in range(6)]


def test_latency_and_frame_rate_from_runs():
    ages, gaps = [], []
    for data in _stream("camera-good", make_law("paper", k=1e-6)):  # a barely turning UAV keeps the target in view
        ok = np.isfinite(data["bearing"])
        ages.append((data["t"] - data["bearing_stamp"])[ok])
        gaps.append(np.diff(np.unique(data["bearing_stamp"][ok])))
    age = np.concatenate(ages)
    assert age.min() == pytest.approx(0.05, abs=0.02 + 1e-9)  # latency, to a control period (50 Hz)
    gap = np.concatenate(gaps)
    small = gap[gap < 0.2]  # consecutive frames (dropouts make longer gaps)
    assert 1.0 / small.mean() == pytest.approx(30.0, rel=0.05)


def test_narrow_fixed_camera_loses_an_abeam_target():
    """camera-poor looks +-60 deg about the nose; tangent flight puts the obstacle abeam."""
    fresh = []
    for data in _stream("camera-poor", make_law("paper")):
        on = data["switch"] != 0
        if on.any():
            later = data["t"] > data["t"][on][0] + 60.0
            if later.any():
                fresh.append(np.mean(data["t"][later] - data["bearing_stamp"][later] <= 1.0))
    assert fresh and max(fresh) < 0.1


bearings = st.one_of(st.floats(-10, 10), st.just(math.nan))


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(bearings, st.floats(0.0, 0.5), st.booleans()), min_size=1, max_size=40), st.sampled_from(["paper", "mirrored", "biased", "adaptive"]))
def test_missing_or_nan_bearings_never_give_nan_commands(stream, name):
    choice = make_law(name)
    command, params, memory = choice.law.command, tuple(choice.row()), tuple(choice.law.memory.values())
    t, stamp = 0.0, -math.inf
    for bearing, step, on in stream:
        t += step
        stamp = t if step > 0 else stamp
        omega, memory = command(t, 0.3, 23.0, bearing, stamp, 1.0 if t - stamp <= 1.0 else 0.0, 1.0 if on else 0.0, params, memory)
        assert math.isfinite(omega)
        assert abs(omega) <= choice.params["k"] * (math.pi + 1.5 * (1 + choice.params.get("gain", 0.0))) + 1e-9


def test_profiles_and_errors():
    assert set(PROFILES) == {"ideal", "camera-good", "camera-poor"}
    good = sensor_profile("camera-good")
    assert (good.noise_deg, good.frame_rate_hz, good.latency_s, good.dropout) == (0.5, 30.0, 0.05, 0.02)
    poor = sensor_profile("camera-poor")
    assert (poor.noise_deg, poor.frame_rate_hz, poor.latency_s, poor.dropout, poor.half_fov_deg) == (2.0, 10.0, 0.2, 0.15, 60.0)
    with pytest.raises(ScenarioError, match="unknown sensor profile 'lidar'"):
        sensor_profile("lidar")
