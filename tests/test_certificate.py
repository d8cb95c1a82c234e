"""Lemma 1 against the paper's published numbers (Section 4.1)."""

import json

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from losca import ParameterError
from losca.theory.certificate import CertificateInputs, certify, lyapunov_matrices
from tests.conftest import losca_cli


def test_lambda_v_matches_paper():
    assert certify().lambda_v == pytest.approx(0.0116, abs=5e-5)


def test_cd_max_is_just_above_paper_value():
    c = certify()
    assert 0.3033 < c.c_d_max < 0.3036
    assert c.conditions["(16)"].holds


def test_obstacle_speed_bound_matches_paper():
    c = certify(CertificateInputs(cd=0.3033, btr=0.0))
    assert c.obstacle_speed_max == pytest.approx(0.4430, abs=5e-5)


def test_gain_lower_bound_is_one():
    c = certify()
    assert c.k_min == 1.0
    assert c.conditions["gain"].holds and c.conditions["gain"].margin == pytest.approx(0.1)


def test_initial_state_of_scenario_1_is_in_omega_v():
    c = certify(CertificateInputs(cd=0.3033, eta0=0.2, detection_radius=1155.0))
    assert c.x0 == pytest.approx([0.2 / 40, 1 / 1155])
    assert c.conditions["(8)"].holds
    assert c.x0_norm < 0.3033 / 40
    assert c.holds


def test_guaranteed_distance_and_condition_10():
    c = certify(CertificateInputs(cd=0.3033))
    assert c.guaranteed_distance == pytest.approx(40 / 0.3033)
    assert c.conditions["(10)"].margin == pytest.approx(1 / 50 - 0.3033 / 40)


def test_smallest_detection_radius_is_on_the_boundary_of_omega_v():
    c = certify(CertificateInputs(cd=0.3033, eta0=0.2))
    on_boundary = certify(CertificateInputs(cd=0.3033, eta0=0.2, detection_radius=c.min_detection_radius))
    assert on_boundary.x0_norm == pytest.approx(on_boundary.omega_radius, rel=1e-12)


def test_tracking_bound_shrinks_obstacle_speed():
    free = certify(CertificateInputs(cd=0.3033, btr=0.0)).obstacle_speed_max
    bounded = certify(CertificateInputs(cd=0.3033, btr=0.001)).obstacle_speed_max
    assert bounded < free


def test_too_fast_obstacle_fails_condition_11():
    c = certify(CertificateInputs(cd=0.3033, obstacle_speed=10.0))
    assert not c.conditions["(11)"].holds
    assert c.conditions["(11)"].margin == pytest.approx(c.obstacle_speed_max - 10.0)
    assert not c.holds


@given(
    k=st.floats(0.1, 10),
    vr_min=st.floats(5, 30),
    extra=st.floats(0, 20),
    dd=st.floats(1, 500),
)
def test_lyapunov_identity(k, vr_min, extra, dd):
    vr = vr_min + extra
    P, W = lyapunov_matrices(k, vr, vr_min, dd)
    A = np.array([[-k, -vr / dd], [vr / dd, 0.0]])
    np.testing.assert_allclose(A.T @ P + P @ A, -W, atol=1e-9 * max(1.0, np.abs(W).max()))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"k": 0.0}, r"k must be > 0 \(got 0\)"),
        ({"vr_min": 30.0, "vr_max": 20.0}, r"vr_min must be <= vr_max \(got 30 > 20\)"),
        ({"dd": float("nan")}, r"dd must be a finite number"),
        ({"btr": -1.0}, r"btr must be >= 0 \(got -1\)"),
    ],
)
def test_invalid_inputs(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        CertificateInputs(**kwargs)


def test_cli_json_keys():
    out = losca_cli("certify", "--cd", "0.3033", "--json")
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    for key in ("lambda_v", "c_d", "c_d_max", "k_min", "obstacle_speed_max", "guaranteed_distance", "conditions"):
        assert key in data
    assert data["obstacle_speed_max"] == pytest.approx(0.4430, abs=5e-5)
    assert all(set(v) >= {"holds", "margin"} for v in data["conditions"].values())


def test_cli_bad_flag_exits_2():
    out = losca_cli("certify", "--k", "-1")
    assert out.returncode == 2
    assert "--k must be greater than or equal to 0.000001 (got '-1')" in out.stderr
    assert "Traceback" not in out.stderr
