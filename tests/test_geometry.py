"""Wrapping, eta and the relative kinematics (18)-(19)."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from losca import simulate
from losca.core.kinematics import propagate_arc
from losca.geometry import (
    avoidance_state_rate,
    closest_approach,
    distance,
    eta_angle,
    eta_mirrored,
    eta_rate,
    los_angle,
    los_rate,
    range_rate,
    wrap_angle,
)
from tests.conftest import with_rate

angles = st.floats(-50.0, 50.0)
coords = st.floats(-5e3, 5e3)


@given(angles)
def test_wrap_range_and_congruence(a):
    w = wrap_angle(a)
    assert -math.pi < w <= math.pi
    assert math.isclose(math.cos(w), math.cos(a), abs_tol=1e-9) and math.isclose(math.sin(w), math.sin(a), abs_tol=1e-9)


def test_wrap_boundaries():
    assert wrap_angle(math.pi) == math.pi
    assert wrap_angle(-math.pi) == math.pi
    assert wrap_angle(3 * math.pi) == pytest.approx(math.pi)
    assert wrap_angle(0.0) == 0.0


@given(coords, coords, coords, coords, angles, angles, coords, coords)
def test_eta_invariant_under_rotation_and_translation(xr, yr, xo, yo, psi, theta, tx, ty):
    if math.hypot(xo - xr, yo - yr) < 1e-3:
        return
    eta = eta_angle(psi, los_angle(xr, yr, xo, yo))
    c, s = math.cos(theta), math.sin(theta)

    def move(x, y):
        return c * x - s * y + tx, s * x + c * y + ty

    xr2, yr2 = move(xr, yr)
    xo2, yo2 = move(xo, yo)
    eta2 = eta_angle(psi + theta, los_angle(xr2, yr2, xo2, yo2))
    assert abs(wrap_angle(eta2 - eta)) < 1e-7
    assert -math.pi < eta2 <= math.pi


@given(angles, angles)
def test_mirrored_eta_is_eta_minus_pi(psi, lam):
    assert abs(wrap_angle(eta_mirrored(psi, lam) - (eta_angle(psi, lam) - math.pi))) < 1e-12


def test_eta_zero_means_obstacle_on_the_left():
    # Obstacle due north, UAV heading east: LOS is 90 deg left of the velocity.
    assert eta_angle(0.0, los_angle(0.0, 0.0, 0.0, 100.0)) == pytest.approx(0.0)
    # Flying straight at it: eta = pi/2 > 0 closes the range on a static obstacle.
    assert eta_angle(math.pi / 2, math.pi / 2) == pytest.approx(math.pi / 2)
    assert range_rate(math.pi / 2, 20.0, math.pi / 2, 0.0, 0.0) == pytest.approx(-20.0)


def test_closest_approach():
    assert closest_approach([100.0, 0.0], [-10.0, 0.0]) == pytest.approx((0.0, 10.0))
    assert closest_approach([100.0, 30.0], [-10.0, 0.0]) == pytest.approx((30.0, 10.0))
    assert closest_approach([100.0, 0.0], [10.0, 0.0]) == pytest.approx((100.0, 0.0))


def _midpoint_rates_against_finite_differences(result, dt, d_d=40.0):
    d = result.data
    i = np.arange(len(d["t"]) - 1)
    mid = {}
    for who, speed, rate in (("r", d["v_r"], d["omega_r"]), ("o", d["v_o"], d["omega_o"])):
        x, y, psi = np.vectorize(propagate_arc)(d[f"x_{who}"][i], d[f"y_{who}"][i], d[f"psi_{who}"][i], speed[i], rate[i], dt / 2)
        mid[who] = (x, y, psi)
    lam = np.vectorize(los_angle)(mid["r"][0], mid["r"][1], mid["o"][0], mid["o"][1])
    dist = np.hypot(mid["o"][0] - mid["r"][0], mid["o"][1] - mid["r"][1])
    eta = np.vectorize(eta_angle)(mid["r"][2], lam)
    args = (eta, dist, d["v_r"][i], mid["r"][2], d["v_o"][i], mid["o"][2])
    lam_fd = np.array([wrap_angle(v) for v in np.diff(d["lambda"])]) / dt
    eta_fd = np.array([wrap_angle(v) for v in np.diff(d["eta"])]) / dt
    d_fd = np.diff(d["d"]) / dt
    assert np.abs(np.vectorize(los_rate)(*args) - lam_fd).max() < 1e-6
    assert np.abs(np.vectorize(eta_rate)(*args, d["omega_r"][i]) - eta_fd).max() < 1e-6
    assert np.abs(np.vectorize(range_rate)(eta, d["v_r"][i], mid["r"][2], d["v_o"][i], mid["o"][2]) - d_fd).max() < 1e-5
    x1_dot, x2_dot = np.vectorize(avoidance_state_rate)(eta / d_d, 1.0 / dist, d_d, *args[2:], d["omega_r"][i])
    assert np.abs(x1_dot - eta_fd / d_d).max() < 1e-7
    x2_fd = np.diff(1.0 / d["d"]) / dt
    assert np.abs(x2_dot - x2_fd).max() < 1e-5 * np.abs(x2_fd).max()


@pytest.mark.parametrize("speed", [0.0, 18.0, 23.0])
def test_relative_kinematics_against_finite_differences(scenario1, speed):
    """Eqs. (18)-(19) at hold midpoints against central differences of a simulated run (O(dt^2))."""
    scenario = with_rate(scenario1, 1000.0).model_copy(
        update={"simulation": with_rate(scenario1, 1000.0).simulation.model_copy(update={"horizon": 120.0})}
    )
    result = simulate(scenario, obstacle_speed=speed)
    _midpoint_rates_against_finite_differences(result, 1e-3)


def test_relative_kinematics_attacker(scenario2):
    result = simulate(with_rate(scenario2, 1000.0))
    _midpoint_rates_against_finite_differences(result, 1e-3)


def test_distance():
    assert distance(0.0, 0.0, 3.0, 4.0) == 5.0
