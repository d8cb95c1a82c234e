"""Strict Lemma 1, design search, numerical falsification and the envelope."""

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from losca import ParameterError
from losca.theory.certificate import CertificateInputs, certify, lyapunov_matrices
from losca.theory.design import design_search
from losca.theory.envelope import REGIONS, compute_envelope, empirical_worst_case
from losca.theory.falsify import boundary_max_rate, falsify
from tests.conftest import losca_cli


@settings(max_examples=200, deadline=None)
@given(
    k=st.floats(0.5, 10.0),
    vr_min=st.floats(10.0, 25.0),
    spread=st.floats(0.0, 20.0),
    where=st.floats(0.0, 1.0),
    dd=st.floats(5.0, 500.0),
    dsf=st.floats(5.0, 200.0),
    btr=st.floats(0.0, 0.05),
    cd_frac=st.floats(0.05, 0.99),
    divisor=st.floats(2.5, 100.0),
    eta0=st.floats(0.0, 0.5),
    radius=st.floats(50.0, 1e5),
    speed=st.floats(0.0, 5.0),
)
def test_strict_is_never_more_permissive(k, vr_min, spread, where, dd, dsf, btr, cd_frac, divisor, eta0, radius, speed):
    base = CertificateInputs(
        k=k, vr_min=vr_min, vr_max=vr_min + spread, vr=vr_min + where * spread, dd=dd, dsf=dsf, btr=btr,
        lambda_v_divisor=divisor, eta0=eta0, detection_radius=radius, obstacle_speed=speed,
    )  # fmt: skip
    try:
        paper_default = certify(base, "paper")
    except ParameterError:  # no c_d > 0 satisfies (16): nothing to compare
        return
    shared = replace(base, cd=cd_frac * paper_default.c_d_max, lambda_v=paper_default.lambda_v)
    paper, strict = certify(shared, "paper"), certify(shared, "strict")
    if strict.holds:
        assert paper.holds
    for name, condition in strict.conditions.items():
        if condition.holds:
            assert paper.conditions[name].holds, name
    assert strict.obstacle_speed_max <= paper.obstacle_speed_max + 1e-12
    assert strict.min_detection_radius >= paper.min_detection_radius * (1 - 1e-12)
    assert strict.guaranteed_distance >= paper.guaranteed_distance * (1 - 1e-12)


def test_strict_takes_w_at_the_worst_speed():
    strict = certify(CertificateInputs(), "strict")
    grid = [np.linalg.eigvalsh(lyapunov_matrices(1.1, v, 18.0, 40.0)[1])[0] for v in np.linspace(18.0, 32.0, 141)]
    assert strict.eig_W[0] == pytest.approx(min(grid), rel=1e-12)
    assert strict.worst_vr == 18.0
    assert strict.lambda_v == pytest.approx(min(grid) / (20 * strict.eig_P[1]))
    assert strict.k_min == pytest.approx(max((2 * 32 / 40) / math.sqrt(4 * 32 / 18 - 1), 1.0))


def test_strict_level_set_lies_inside_the_ball():
    strict = certify(CertificateInputs(), "strict")
    P = np.array(strict.P)
    theta = np.linspace(0, 2 * np.pi, 721)
    u = np.stack([np.cos(theta), np.sin(theta)])
    rho = np.sqrt(strict.level / np.einsum("in,ij,jn->n", u, P, u))
    assert rho.max() <= strict.omega_radius * (1 + 1e-12)
    assert rho.max() == pytest.approx(strict.omega_radius, rel=1e-9)  # touches along P's smallest eigenvector


def test_paper_numbers_still_reproduce_in_paper_mode():
    c = certify(CertificateInputs(cd=0.3033), "paper")
    assert round(c.lambda_v, 4) == 0.0116 and round(c.obstacle_speed_max, 4) == 0.4430


def _rate_by_simulation(cert, ce, dt=1e-4):
    """Finite difference of the set function along the simulator's own trajectory (ZOH kernel)."""
    from losca.core import engine as K
    from losca.core import switching
    from losca.core.layout import pack
    from losca.flight.engine import Batch, fly
    from losca.flight.laws import make_law
    from losca.flight.sensors import sensor_profile, sensor_rows

    d_d, eta, d = cert.inputs.dd, ce.eta, ce.distance
    lam = 1.0
    psi_r = eta + lam - math.pi / 2
    state = {name: 0.0 for name in K.STATE._fields}
    state.update(psi_r=psi_r, x_o=d * math.cos(lam), y_o=d * math.sin(lam), psi_o=psi_r + ce.relative_heading)
    x0 = pack(K.STATE, state)
    v = ce.uav_speed
    uav = {name: 0.0 for name in K.UAV._fields} | {"speed": v, "speed_min": v, "speed_max": v, "turn_rate_max": 0.2, "turn_rate": ce.tracking_rate}
    run = {name: 0.0 for name in K.RUN._fields} | {"dt": dt, "stop_range": math.inf}
    obstacle = {name: 0.0 for name in K.OBSTACLE._fields} | {"kind": K.OBSTACLE_STRAIGHT, "speed": ce.obstacle_speed}
    switch = {name: 0.0 for name in switching.SWITCH._fields} | {"mode": switching.TIME, "t_off": math.inf, "coast_time": 1.0}
    law = make_law("paper", k=cert.inputs.k)
    rows = [pack(g, values)[None, :] for g, values in ((K.STATE, state), (K.RUN, run), (K.UAV, uav), (K.OBSTACLE, obstacle), (switching.SWITCH, switch))]
    batch = Batch(
        law, rows[0], rows[1], rows[2], rows[3], rows[4], sensor_rows(sensor_profile("ideal"), math.inf, math.inf)[None, :],
        law.row()[None, :], np.zeros((1, 0)), np.zeros((1, 0)), 1, np.zeros(1, dtype=np.uint64),
    )  # fmt: skip
    x1 = fly(batch).finals[0]
    P = np.array(cert.P)

    def value(x):
        s = K.STATE
        dx, dy = x[s.x_o] - x[s.x_r], x[s.y_o] - x[s.y_r]
        e = math.remainder(x[s.psi_r] - (math.atan2(dy, dx) - math.pi / 2), 2 * math.pi)
        z = np.array([e / d_d, 1 / math.hypot(dx, dy)])
        return float(z @ z) if cert.mode == "paper" else float(z @ P @ z)

    return (value(x1) - value(x0)) / dt


def test_falsification_finds_a_planted_counterexample():
    """A claim of 20 m/s at the nominal speed is false; the reported point must really have V_dot > 0."""
    inputs = CertificateInputs(vr=23.0, vr_min=18.0, vr_max=32.0)
    result = falsify(inputs, "strict", claimed_obstacle_speed=20.0)
    assert result.counterexamples and result.max_rate > 0
    worst = max(result.counterexamples, key=lambda c: c.rate)
    assert worst.obstacle_speed in (0.0, 20.0)
    assert _rate_by_simulation(result.certificate, worst) == pytest.approx(worst.rate, rel=1e-2)


def test_falsification_bound_at_the_nominal_speed_is_tight():
    result = falsify(CertificateInputs(), "strict")
    v = result.numerical_obstacle_speed_max_nominal_vr
    assert v is not None and v > result.certificate.obstacle_speed_max  # Remark 2's conservatism, measured
    cert, nominal = result.certificate, (23.0, 23.0)
    assert boundary_max_rate(cert, v * 0.99, 0.2, uav_speeds=nominal)[0] < 0
    assert boundary_max_rate(cert, v * 1.01, 0.2, uav_speeds=nominal)[0] >= 0
    assert result.numerical_obstacle_speed_max is None  # over V_r in [18, 32] even a static obstacle breaks it
    assert boundary_max_rate(cert, 0.0, 0.2)[1][0][1][2] > 28.0  # ... at the fast end of the speed range


def test_the_bisections_early_answer_is_the_full_searchs():
    """The bisection for the largest invariant V_o stops its search at the first point that does not
    decrease; it must answer as the full search does. On a coarse grid at the nominal V_r the answer
    turns at about 1.96 m/s, where the grid's cells alone turn only at 3.93 m/s: at 2.5 m/s only the
    refinement finds the rate >= 0. Over [V_r,min, V_r,max] even a static obstacle breaks the set."""
    from losca.theory.falsify import _decreases_on_boundary, _searches

    cert, nominal, coarse = certify(CertificateInputs(), "strict"), (23.0, 23.0), (11, 9, 2)
    for speed, uav_speeds, invariant in ((1.9, nominal, True), (2.5, nominal, False), (4.5, nominal, False), (0.0, None, False)):
        assert (boundary_max_rate(cert, speed, 0.2, coarse, uav_speeds=uav_speeds)[0] < 0) is invariant
        assert _decreases_on_boundary(cert, speed, 0.2, coarse, uav_speeds) is invariant, (speed, uav_speeds)
    assert _searches(cert, 2.5, 0.2, coarse, 8, nominal)[0][0][0] < 0  # the grid alone would say invariant


def test_design_optimum_passes_every_condition():
    inputs = CertificateInputs(eta0=0.2, detection_radius=1155.0)
    for mode in ("paper", "strict"):
        result = design_search(inputs, mode)
        best = result.best
        assert best is not None
        again = certify(replace(inputs, k=best.k, dd=best.dd, cd=best.cd, lambda_v=best.lambda_v), mode)
        assert again.holds
        assert again.obstacle_speed_max == pytest.approx(best.objective)
        default = certify(inputs, mode)
        assert best.objective >= (default.obstacle_speed_max if default.holds else 0.0)


def test_design_for_detection_radius():
    inputs = CertificateInputs(eta0=0.2, obstacle_speed=1.0)
    best = design_search(inputs, "paper", "radius", grid=(6, 8, 5, 4)).best
    assert best is not None
    again = certify(replace(inputs, k=best.k, dd=best.dd, cd=best.cd, lambda_v=best.lambda_v, detection_radius=best.objective * 1.0001), "paper")
    assert again.holds


def test_envelope_regions():
    env = compute_envelope(radii=np.array([150.0, 1155.0, 5000.0]), speeds=np.array([0.0, 0.3, 10.0, 30.0]), headings=8)
    assert set(env.regions) == set(REGIONS)
    assert not np.any(env.regions["strict"] & ~env.regions["paper"])
    assert env.regions["paper"][1, 0] and not env.regions["paper"][1, 2]
    assert env.regions["empirical"][2, 0] and not env.regions["empirical"][2, 3]
    assert np.all(np.diff(env.worst_min_distance[:, 0]) > 0)  # detecting a static obstacle earlier helps


def test_a_cells_worst_distance_does_not_depend_on_the_rest_of_the_grid():
    """R = 5000 m, V_o = 4 m/s: the closest approach of its worst heading comes after the horizon its own
    CPA times would give, so flown alone to a horizon taken from its grid it reported 3752 m against
    3513 m beside a 24 m/s cell."""
    radii, speeds = np.array([5000.0]), np.array([4.0, 24.0])
    together = empirical_worst_case(radii, speeds, headings=8)
    alone = empirical_worst_case(radii, speeds[:1], headings=8)
    assert alone[0, 0] == together[0, 0]
    assert 3400.0 < alone[0, 0] < 3600.0


def test_cli_strict_side_by_side_json():
    import json

    proc = losca_cli("certify", "--mode", "strict", "--json")
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert data["mode"] == "strict" and data["worst_vr"] == 18.0
    assert set(data["side_by_side"]) == {"paper", "strict"}
    assert data["side_by_side"]["paper"]["obstacle_speed_max"] > data["side_by_side"]["strict"]["obstacle_speed_max"]
    bad = losca_cli("certify", "--mode", "loose")
    assert bad.returncode == 2 and "--mode must be one of 'paper', 'strict' (got 'loose')" in bad.stderr


def test_cli_falsify_json():
    import json

    proc = losca_cli("certify", "--mode", "strict", "--falsify", "--json")
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert "numerical_obstacle_speed_max" in data and isinstance(data["counterexamples"], list)
    assert data["counterexamples"] and data["numerical_obstacle_speed_max"] is None


def test_cli_envelope_smoke(tmp_path):
    import json

    proc = losca_cli("envelope", "--headings", "4", "--out", str(tmp_path / "e"), "--json")
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert set(data["regions"]) == set(REGIONS)
    assert (tmp_path / "e" / "envelope.png").exists()
    limits = data["obstacle_speed_limit_at_radius"]
    assert limits["paper"] == pytest.approx(0.443, abs=1e-3) and limits["strict"] is None
