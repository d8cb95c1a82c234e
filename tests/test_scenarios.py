"""Scenario files: built-ins, the reconstruction, and validation messages."""

import copy
import math
import re
import tomllib

import numpy as np
import pytest

from losca import ScenarioError, builtin_ids, load_scenario, simulate
from losca.core.engine import STATE
from losca.flight.lowering import lower_scenario
from losca.geometry import closest_approach
from losca.scenarios import _builtin_files
from losca.scenarios.schema import scenario_from_dict
from tests.conftest import losca_cli


def _base():
    return tomllib.loads(_builtin_files()["paper-scenario-1-v1"].read_text())


def test_builtin_ids_are_versioned():
    assert builtin_ids() == ["paper-scenario-1-v1", "paper-scenario-2-v1"]
    for sid in builtin_ids():
        assert load_scenario(sid).id == sid


def test_user_file_loads(tmp_path):
    path = tmp_path / "mine.toml"
    path.write_text(_builtin_files()["paper-scenario-2-v1"].read_text().replace("paper-scenario-2-v1", "mine-v3"))
    assert load_scenario(path).id == "mine-v3"


def test_scenario1_reconstruction_honours_the_text(scenario1):
    assert scenario1.uav.heading == pytest.approx(0.2 + 2.05 - math.pi / 2, abs=1e-15)
    result = simulate(scenario1, obstacle_speed=10.0)
    i = int(np.argmin(np.abs(result.data["t"] - 33.0)))
    assert result.data["lambda"][i] == pytest.approx(2.05, abs=1e-9)
    assert result.data["eta"][i] == pytest.approx(0.2, abs=1e-9)
    assert result.data["d"][i] == pytest.approx(1155.0, abs=1e-6)


def test_scenario1_fast_obstacle_is_on_an_exact_collision_course(scenario1):
    assert simulate(scenario1, obstacle_speed=23.0, avoidance=False).min_distance < 1e-3


@pytest.mark.parametrize("speed", [10.0, 18.0])
def test_scenario1_slow_obstacle_heading_minimises_the_miss(scenario1, speed):
    problem = lower_scenario(scenario1, obstacle_speed=speed, avoidance=False)
    heading = problem.x0[0, STATE.psi_o]
    t1 = 33.0
    uav = np.array([23 * t1 * math.cos(scenario1.uav.heading), 23 * t1 * math.sin(scenario1.uav.heading)])
    v_r = 23 * np.array([math.cos(scenario1.uav.heading), math.sin(scenario1.uav.heading)])
    obstacle = uav + 1155 * np.array([math.cos(2.05), math.sin(2.05)])

    def miss(h):
        return closest_approach(obstacle - uav, speed * np.array([math.cos(h), math.sin(h)]) - v_r)[0]

    assert miss(heading) <= min(miss(heading + 1e-3), miss(heading - 1e-3))
    assert miss(heading) == pytest.approx(simulate(scenario1, obstacle_speed=speed, avoidance=False).min_distance, abs=1e-3)


def _mutated(change):
    data = copy.deepcopy(_base())
    change(data)
    return data


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (lambda d: d["uav"].update(speed="fast"), r"uav\.speed must be a valid number \(got 'fast'\)"),
        (lambda d: d["uav"].update(colour="red"), r"uav\.colour: unknown key"),
        (lambda d: d["uav"].update(speed=float("nan")), r"uav\.speed must be a finite number \(got nan\)"),
        (lambda d: d["simulation"].update(horizon=float("inf")), r"simulation\.horizon must be a finite number \(got inf\)"),
        (lambda d: d["obstacle"].update(speed=-3.0), r"obstacle\.speed must be greater than or equal to 0 \(got -3\.0\)"),
        (
            lambda d: d["uav"].update(speed_min=32.0, speed_max=18.0),
            r"uav\.speed_min must be <= uav\.speed_max \(got 32 > 18\)",
        ),
        (lambda d: d["avoidance"].update(params={"k": 0.0}), r"law paper\.k must lie in \[1e-06, 100\] 1/s \(got 0\.0\)"),
        (lambda d: d["avoidance"].update(params={"k": -1.1}), r"law paper\.k must lie in \[1e-06, 100\] 1/s \(got -1\.1\)"),
        (lambda d: d["avoidance"].update(k=1.1), r"avoidance\.k is the old form: write law = \"paper\" and params = \{ k = 1\.1 \}"),
        (lambda d: d["avoidance"].update(law="biased", params={"beta": 0.5, "gamma": 1.0}), r"law 'biased' has no parameter 'gamma'"),
        (lambda d: d["simulation"].update(control_rate=0.0), r"simulation\.control_rate must be greater than 0"),
        (lambda d: d["simulation"].update(control_rate=-5.0), r"simulation\.control_rate must be greater than 0 \(got -5\.0\)"),
        (lambda d: d["avoidance"]["switch"].update(kind="radar"), r"avoidance\.switch\.kind must be one of"),
        (lambda d: d["uav"].update(speed=40.0), r"uav\.speed must lie in \[uav\.speed_min, uav\.speed_max\]"),
        (lambda d: d["obstacle"]["at"].update(heading="north"), r"obstacle\.at\.heading must be a valid number or"),
        (lambda d: d.pop("uav"), r"uav: required key is missing"),
    ],
)
def test_validation_messages(change, match):
    with pytest.raises(ScenarioError, match=match):
        scenario_from_dict(_mutated(change), "case.toml")


def test_unknown_id_names_the_fix():
    with pytest.raises(ScenarioError, match=r"unknown scenario 'nope'.*built-in id"):
        load_scenario("nope")


def test_bad_toml(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("id = \n")
    with pytest.raises(ScenarioError, match="invalid TOML"):
        load_scenario(path)


def test_obstacle_speed_override_checks():
    for wrong in (-1.0, "18", True, float("nan")):
        with pytest.raises(ScenarioError, match=rf"obstacle_speed must be a number in \[0, 1000\] m/s \(got {re.escape(repr(wrong))}\)"):
            lower_scenario(load_scenario("paper-scenario-1-v1"), obstacle_speed=wrong)
    as_float32 = lower_scenario(load_scenario("paper-scenario-1-v1"), obstacle_speed=np.float32(18.0))  # numpy's numbers are numbers
    assert as_float32.obstacle.tobytes() == lower_scenario(load_scenario("paper-scenario-1-v1"), obstacle_speed=18.0).obstacle.tobytes()
    with pytest.raises(ScenarioError, match="applies to 'straight' and 'turn-schedule'"):
        lower_scenario(load_scenario("paper-scenario-2-v1"), obstacle_speed=5.0)


@pytest.mark.parametrize(
    ("text_change", "match"),
    [
        (("params = { k = 1.1 }", "params = { k = 0.0 }"), "law paper.k must lie in [1e-06, 100] 1/s (got 0.0)"),
        (("params = { k = 1.1 }", "k = 1.1"), 'avoidance.k is the old form: write law = "paper" and params = { k = 1.1 }'),
        (('law = "paper"', 'law = "paper-mirrored"'), "unknown law 'paper-mirrored'"),
        (("speed_min = 18.0", "speed_min = 33.0"), "uav.speed_min must be <= uav.speed_max"),
        (("control_rate = 100.0", "control_rate = nan"), "simulation.control_rate must be a finite number"),
        (("horizon = 300.0", 'horizon = "long"'), "simulation.horizon must be a valid number"),
        (("[uav.task]", "wind = 3.0\n[uav.task]"), "uav.wind: unknown key"),
    ],
)
def test_cli_rejects_bad_file_with_one_line_and_writes_nothing(tmp_path, text_change, match):
    path = tmp_path / "bad.toml"
    path.write_text(_builtin_files()["paper-scenario-1-v1"].read_text().replace(*text_change, 1))
    out = tmp_path / "out"
    proc = losca_cli("run", path, "--out", out, cwd=tmp_path)
    assert proc.returncode == 2
    assert match in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert "Traceback" not in proc.stderr
    assert not out.exists()
    assert list(tmp_path.iterdir()) == [path]
