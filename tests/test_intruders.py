"""Several intruders at once: per-intruder kinematics, bearing tracks and law instances, the combination
rules, per-intruder metrics, and the multi-intruder campaign."""

import dataclasses
import math

import numpy as np
import pytest

from losca import ParameterError, ScenarioError
from losca.core.engine import SUMMARY
from losca.evaluation.campaign import plan_campaign, read_shard, run_campaign, shard_path
from losca.evaluation.encounters import campaign_from_dict, draw_encounters, load_campaign_spec, lower
from losca.flight.engine import fly, run_batch
from losca.flight.laws import get_law, law_names, register_law
from losca.flight.lowering import lower_scenario
from losca.flight.reference import simulate_reference
from losca.flight.sim import simulate
from losca.scenarios.schema import scenario_from_dict
from losca.seeds import generator

OBSTACLE = {"kind": "straight", "x": 1500.0, "y": 300.0, "heading": math.pi, "speed": 15.0}


def _scenario(intruders=(), law="paper", sensor="ideal", acquire=1000.0, obstacle=OBSTACLE, horizon=120.0):
    return scenario_from_dict({
        "id": "several-v1", "simulation": {"horizon": horizon, "control_rate": 50.0},
        "uav": {"speed": 23.0, "task": {"kind": "straight"}}, "obstacle": obstacle,
        "intruders": [dict(i) for i in intruders],
        "avoidance": {"law": law, "sensor": sensor, "switch": {"kind": "detection", "acquire_range": acquire}},
    })  # fmt: skip


def _twin():
    return {key: OBSTACLE[key] for key in ("x", "y", "heading", "speed")}


def test_a_twin_intruder_flies_exactly_as_the_obstacle():
    """Same initial state, ideal sensor: the same minimum distance to both, bit for bit; the run equals the
    obstacle alone to rounding (alone, quiet stretches are coasted in one exact hold)."""
    alone = simulate(_scenario())
    twin = simulate(_scenario([_twin()]))
    assert twin.min_distance_each[0] == twin.min_distance_each[1]
    assert twin.min_distance == pytest.approx(alone.min_distance, abs=1e-6)
    assert np.abs(twin.data["x_r"] - alone.data["x_r"]).max() < 1e-6
    assert alone.min_distance_each == [alone.min_distance] and "min_distance_each" not in alone.summary()


def test_an_unseen_intruder_changes_nothing_and_its_distance_is_the_closed_form():
    """Without avoidance both fly straight: each intruder's minimum distance is the closed-form closest
    approach of the linear relative motion (stated: 1e-6 m)."""
    far = {"x": 4000.0, "y": -2500.0, "heading": 2.0, "speed": 12.0}
    crossing = {"x": 2000.0, "y": -900.0, "heading": 1.9, "speed": 20.0}
    flown = simulate(_scenario([far, crossing]), avoidance=False)
    for k, intruder in enumerate((OBSTACLE, far, crossing)):
        r = np.array([intruder["x"], intruder["y"]])
        v = intruder["speed"] * np.array([math.cos(intruder["heading"]), math.sin(intruder["heading"])]) - np.array([23.0, 0.0])
        s = min(max(-(r @ v) / (v @ v), 0.0), 120.0)
        assert flown.min_distance_each[k] == pytest.approx(float(np.linalg.norm(r + s * v)), abs=1e-6)
    assert flown.min_distance == min(flown.min_distance_each)
    alone = simulate(_scenario())
    with_far = simulate(_scenario([far]))
    assert with_far.min_distance == pytest.approx(alone.min_distance, abs=1e-6)  # never within 1000 m: never seen


def test_quiet_stretches_with_intruders_coast_to_the_stepped_run():
    """Before any intruder is acquired every vehicle flies straight: the stretch is one exact hold, and the
    recorded run and each intruder's minimum distance equal step-by-step flight to rounding."""
    from losca.core.engine import RECORD_COLUMNS, RUN

    far = {"x": 4000.0, "y": -2500.0, "heading": 2.0, "speed": 12.0}
    crossing = {"x": 2000.0, "y": -900.0, "heading": 1.9, "speed": 20.0}
    coasting = lower_scenario(_scenario([far, crossing]))
    stepping = dataclasses.replace(coasting, run=coasting.run.copy())
    stepping.run[:, RUN.coast] = 0.0
    a, b = fly(coasting, threads=1, record=True), fly(stepping, threads=1, record=True)
    assert a.summaries[0, SUMMARY.holds] < b.summaries[0, SUMMARY.holds] - 500  # the obstacle is acquired after about 13 s (650 steps)
    np.testing.assert_allclose(a.distances, b.distances, rtol=0, atol=1e-6)
    for k, name in enumerate(RECORD_COLUMNS):
        np.testing.assert_allclose(a.records[0, :, k], b.records[0, :, k], rtol=1e-9, atol=1e-6, err_msg=name)


def test_each_intruder_has_its_own_detection():
    """The obstacle stays beyond the acquire range; a further intruder closing in switches avoidance on."""
    distant = dict(OBSTACLE, x=-5000.0, y=5000.0, speed=0.0)
    threat = {"x": 2500.0, "y": 0.0, "heading": math.pi, "speed": 10.0}
    quiet = simulate(_scenario(obstacle=distant))
    assert quiet.avoidance_intervals == []
    flown = simulate(_scenario([threat], obstacle=distant))
    start = flown.avoidance_intervals[0][0]
    assert start == pytest.approx((2500.0 - 1000.0) / 33.0, abs=0.05)  # closing at 33 m/s from 2500 m to 1000 m
    assert flown.min_distance_each[1] > 100.0 and flown.min_distance_each[1] < 2500.0


def test_the_most_threatening_intruder_is_the_one_flown_against():
    """"most-threatening" (the velocity obstacle's rule): a wide crosser, acquired after a collision-course
    threat and drifting fast in bearing, is not the most threatening until the threat has passed: up to
    the threat's closest approach the run flies exactly as against the threat alone (to rounding)."""
    threat = {"x": 2000.0, "y": 0.0, "heading": math.pi, "speed": 10.0}
    wide = dict(OBSTACLE, x=2600.0, y=-900.0, heading=2.2, speed=20.0)
    alone = simulate(_scenario(law="velocity-obstacle", obstacle={"kind": "straight", **threat}))
    both = simulate(_scenario([threat], law="velocity-obstacle", obstacle=wide))
    assert both.min_distance_each[1] == pytest.approx(alone.min_distance, abs=1e-6)
    until = both.data["t"] <= alone.time_of_min_distance
    assert np.abs(both.data["y_r"] - alone.data["y_r"])[until].max() < 1e-6
    assert both.avoidance_intervals[0][0] == alone.avoidance_intervals[0][0]


def test_first_engaged_flies_against_the_first_acquired_intruder_throughout():
    """Under "first-engaged" (the paper law's rule) the instance switched on first keeps the command while it
    commands a turn: against a collision-course threat acquired first and a wide crosser acquired later,
    the whole run flies as against the threat alone (to rounding)."""
    threat = {"x": 2000.0, "y": 0.0, "heading": math.pi, "speed": 10.0}
    wide = dict(OBSTACLE, x=2600.0, y=-900.0, heading=2.2, speed=20.0)
    alone = simulate(_scenario(obstacle={"kind": "straight", **threat}))
    both = simulate(_scenario([threat], obstacle=wide))
    assert both.avoidance_intervals[0][0] == alone.avoidance_intervals[0][0]
    assert np.abs(both.data["y_r"] - alone.data["y_r"]).max() < 1e-6
    assert both.min_distance_each[1] == pytest.approx(alone.min_distance, abs=1e-6)


def test_summing_laws_sum_and_selecting_laws_select():
    """MVP sums its instances' resolutions (as BlueSky): against a twin its command differs from the
    obstacle alone; the paper law selects one instance, so a twin changes nothing."""
    conflict = dict(OBSTACLE, y=60.0)
    twin = {key: conflict[key] for key in ("x", "y", "heading", "speed")}
    for law, changes in (("mvp", True), ("paper", False)):
        alone = simulate(_scenario(law=law, obstacle=conflict))
        both = simulate(_scenario([twin], law=law, obstacle=conflict))
        first = np.argmax(alone.data["omega_ca"] != 0.0)
        assert alone.data["omega_ca"][first] != 0.0
        if changes:
            assert both.data["omega_ca"][first] == pytest.approx(2.0 * alone.data["omega_ca"][first], rel=1e-12)
        else:
            assert np.abs(both.data["omega_ca"] - alone.data["omega_ca"]).max() < 1e-6, law


def test_intruders_have_their_own_noise_streams():
    """camera-good: a twin intruder's bearings carry another noise draw, so its instance of `sided` decides
    its side at another instant; while the obstacle's instance still holds heading the twin's command
    applies, and the run departs from the obstacle-alone run (with the ideal sensor it does not: above)."""
    alone = simulate(_scenario(law="sided", sensor="camera-good"))
    twin = simulate(_scenario([_twin()], law="sided", sensor="camera-good"))
    assert np.abs(twin.data["omega_ca"] - alone.data["omega_ca"]).max() > 1e-3
    assert abs(twin.min_distance - alone.min_distance) < 50.0


def test_the_6dof_run_and_the_reference_refuse_further_intruders():
    batch = lower_scenario(_scenario([_twin()]))
    with pytest.raises(ParameterError, match="further intruders"):
        simulate_reference(batch)
    pytest.importorskip("jsbsim")
    from losca.sixdof import fly_sixdof

    with pytest.raises(ParameterError, match="further intruders"):
        fly_sixdof(batch)


def test_scenario_and_spec_limits():
    with pytest.raises(ScenarioError, match="intruders"):
        _scenario([_twin()] * 8)
    data = load_campaign_spec("multi-intruder-v1").model_dump()
    data["encounter"]["intruders"] = {"low": 4, "high": 2}
    with pytest.raises(ScenarioError, match=r"intruders.low must be <= encounter.intruders.high \(got 4 > 2\)"):
        campaign_from_dict(data)
    data["encounter"]["intruders"] = {"low": 2, "high": 9}
    with pytest.raises(ScenarioError, match="intruders.high"):
        campaign_from_dict(data)
    manoeuvring = load_campaign_spec("manoeuvring-v1").model_dump()
    manoeuvring["encounter"]["intruders"] = {"low": 2, "high": 3}
    with pytest.raises(ScenarioError, match="needs obstacle.kind = 'straight'"):
        campaign_from_dict(manoeuvring)


def test_multi_intruder_draws_and_per_encounter_metrics():
    spec = load_campaign_spec("multi-intruder-v1")
    draws = draw_encounters(spec, generator(3, 0), 0, 4000)
    count = draws.extra["intruders"]
    assert set(np.unique(count)) == {2, 3, 4, 5}
    assert np.abs(np.bincount(count)[2:] / 4000 - 0.25).max() < 0.03
    assert (np.isnan(draws.intruders[:, :, 0]).sum(axis=1) == 5 - count).all()
    draws = draw_encounters(spec, generator(3, 1), 0, 1000)  # 1,000 flown (the shares above need the 4,000)
    count = draws.extra["intruders"]
    unavoided = run_batch(lower(spec, draws, False))
    each = unavoided.min_distance_each
    assert each.shape == (1000, 5) and (np.isnan(each).sum(axis=1) == 5 - count).all()
    assert np.array_equal(np.nanmin(each, axis=1), unavoided.min_distance)
    nmac = unavoided.min_distance < spec.nmac_distance
    first = unavoided.first_nmac_intruder
    assert ((first >= 0) == nmac).all()
    rows = np.nonzero(nmac)[0]
    assert (each[rows, first[rows]] < spec.nmac_distance).all()
    # Straight flight without avoidance: every intruder's miss is the drawn one (the obstacle's too).
    present = ~np.isnan(draws.intruders[:, :, 1])
    drawn = np.abs(np.column_stack([draws.miss_distance, draws.intruders[:, :, 1]]))
    assert np.allclose(each[:, 0], drawn[:, 0], atol=1e-6)
    assert np.allclose(each[:, 1:][present], drawn[:, 1:][present], atol=1e-6)


def test_multi_intruder_campaign_one_worker_equals_two(tmp_path):
    spec = load_campaign_spec("multi-intruder-v1").model_copy(update={"shard_size": 150})
    plan = plan_campaign(spec, 400, 7)
    run_campaign(plan, tmp_path / "w1", workers=1)
    run_campaign(plan, tmp_path / "w2", workers=2)
    assert (tmp_path / "w1" / "summary.json").read_bytes() == (tmp_path / "w2" / "summary.json").read_bytes()
    for i, _, c in plan.shards:
        a = read_shard(shard_path(tmp_path / "w1", i), plan.fingerprint, i, c)
        b = read_shard(shard_path(tmp_path / "w2", i), plan.fingerprint, i, c)
        assert a.keys() == b.keys() and {"intruders", "first_nmac_intruder_with", "min_distance_with_4"} <= a.keys()
        assert all(a[k].tobytes() == b[k].tobytes() for k in a)


def test_summary_first_nmac_intruder_is_minus_one_where_not_evaluated():
    flown = fly(lower_scenario(_scenario()))
    assert flown.summaries[0, SUMMARY.first_nmac_intruder] == -1.0


def test_every_law_declares_a_known_intruders_rule():
    """LOS-only laws select the first-engaged instance but escape, which sums as MVP does; the velocity
    obstacle ranks (as documented in docs/laws.md); an unknown rule is refused at registration, naming the rules."""
    rules = {name: get_law(name).intruders for name in law_names()}
    assert {rules[n] for n in ("paper", "mirrored", "biased", "adaptive", "sided", "none")} == {"first-engaged"}
    assert rules["velocity-obstacle"] == "most-threatening" and rules["mvp"] == "sum" and rules["escape"] == "sum"
    with pytest.raises(ScenarioError, match="intruders must be one of first-engaged, most-threatening, sum"):
        register_law(dataclasses.replace(get_law("paper"), name="paper-nearest", intruders="nearest"))
