"""The law family on hand-checkable geometries, full-info baselines, and `losca compare`."""

import json
import math

import pytest

from losca import ScenarioError
from losca.core.baselines import mvp_command, velocity_obstacle_command
from losca.evaluation.compare import compare_laws
from losca.evaluation.encounters import load_campaign_spec
from losca.flight.laws import get_law, law_names, make_law, parse_law, parse_laws
from tests.conftest import RATE, SIDE, command_after, losca_cli


def _command(name, psi, bearings, **params):
    """Feed bearings (one per 0.1 s) to a law switched on at the last one; return (omega_ca, memory)."""
    return command_after(name, psi, bearings, **params)


def test_paper_law_keeps_the_obstacle_on_the_left():
    omega, state = _command("paper", 0.2, [math.pi / 2])
    assert omega == pytest.approx(-1.1 * 0.2) and state[SIDE] == 1.0


def test_mirrored_fixed_keeps_it_on_the_right():
    omega, state = _command("mirrored", 0.1, [-math.pi / 2], policy="fixed")
    assert omega == pytest.approx(-1.1 * 0.1) and state[SIDE] == -1.0


def test_shortest_turn_side():
    # Obstacle 30 deg right of the nose: keeping it on the right (eta' = -60 deg, a 60 deg left turn)
    # beats keeping it on the left (eta = 120 deg).
    omega, state = _command("mirrored", 0.0, [-math.radians(30)], policy="shortest")
    assert state[SIDE] == -1.0 and omega == pytest.approx(1.1 * math.radians(60))


def test_pass_behind_side_from_the_bearing_rate():
    _, drifting_left = _command("mirrored", 0.0, [0.10, 0.11, 0.12], policy="pass-behind")
    _, drifting_right = _command("mirrored", 0.0, [0.10, 0.09, 0.08], policy="pass-behind")
    assert drifting_left[SIDE] == 1.0 and drifting_right[SIDE] == -1.0
    assert drifting_left[RATE] == pytest.approx(0.1, rel=1e-9)


def test_biased_law_equilibrium_opens_the_range():
    beta = 0.4
    # eta = -beta is the equilibrium: no command, and a static obstacle's range grows at V sin(beta).
    psi = math.pi / 2 - beta - math.pi / 2
    omega, _ = _command("biased", psi, [math.pi / 2], beta=beta)
    assert omega == pytest.approx(0.0, abs=1e-12)
    eta = psi - (math.pi / 2 - math.pi / 2)
    assert -23.0 * math.sin(eta) == pytest.approx(23.0 * math.sin(beta))


def test_adaptive_law_raises_the_bias_on_a_constant_bearing():
    steady, _ = _command("adaptive", 0.0, [math.pi / 2] * 3, beta=0.3, gain=2.0, rate=0.01)
    drifting, _ = _command("adaptive", 0.0, [math.pi / 2, math.pi / 2 + 0.01, math.pi / 2 + 0.02], beta=0.3, gain=2.0, rate=0.01)
    assert steady == pytest.approx(-1.1 * 0.3 * 3.0)
    assert abs(drifting) < abs(steady)


def test_coast_policy_dead_reckons_then_holds_heading():
    soon, _ = command_after("paper", 1.0 - math.pi / 2 + 0.06, (1.0, 1.01), t=0.6)  # bearing dead-reckoned to 1.06
    late, _ = command_after("paper", 0.0, (1.0, 1.01), t=1.2)  # older than the coast time: hold heading
    assert soon == pytest.approx(0.0, abs=1e-9) and late == 0.0


def _sided(psi, bearings, dt=0.1, **params):
    """Feed bearings (one per ``dt`` s) to the sided law, switched on from the first; (omega_ca, memory) after each."""
    from losca.flight.laws import make_law

    choice = make_law("sided", **params)
    command, values, memory = choice.law.command, tuple(choice.row()), tuple(choice.law.memory.values())
    out = []
    for i, bearing in enumerate(bearings):
        omega, memory = command(dt * i, psi, 23.0, bearing, dt * i, 1.0, 1.0, values, memory)
        out.append((omega, memory))
    return out


def test_sided_law_keeps_the_obstacle_on_the_side_it_drifts_to():
    k, beta = 1.1, 0.7
    for drift, side in ((0.01, 1.0), (-0.01, -1.0)):  # 0.1 rad/s, far above the filter's noise
        bearings = [0.5 + drift * i for i in range(6)]
        out = _sided(0.0, bearings)
        assert out[0][0] == 0.0 and out[0][1][1] == 0.0  # one bearing: no rate yet, heading held
        omega, memory = out[-1]
        assert memory[0] == side and memory[1] == 1.0
        assert memory[4] == pytest.approx(drift / 0.1, rel=0.05)
        predicted = memory[3]  # evaluated at the bearing's own stamp
        eta = math.atan2(math.sin(0.0 - (predicted - side * math.pi / 2)), math.cos(0.0 - (predicted - side * math.pi / 2)))
        assert omega == pytest.approx(-k * eta - k * side * beta, rel=1e-12)


def test_sided_law_on_a_constant_bearing_waits_then_passes_behind_or_turns_short():
    constant = [-1.0] * 31  # 57 deg right of the nose for 3 s: a collision course, the obstacle crossing to the left
    out = _sided(0.0, constant, wait=2.0)
    assert all(omega == 0.0 and memory[1] == 0.0 for omega, memory in out[:20])  # 0 to 1.9 s: heading held
    assert out[20][1][1] == 1.0 and out[20][1][0] == 1.0  # at 2 s: obstacle kept on the left, the turn toward it
    assert out[20][0] < 0.0  # a right turn
    ahead = _sided(0.0, [-0.2] * 31, wait=2.0)  # 11 deg right, inside `behind` = 0.5 rad: the shorter turn, to the left
    assert ahead[20][1][0] == -1.0 and ahead[20][0] > 0.0


def test_full_info_baselines_on_a_head_on_collision():
    for command in (velocity_obstacle_command, mvp_command):
        omega = command(1000.0, 0.0, -20.0, 0.0, 0.0, 23.0, 150.0, 1.0, 0.2)
        assert omega != 0.0 and abs(omega) <= 0.2
        assert command(1000.0, 500.0, -20.0, 0.0, 0.0, 23.0, 150.0, 1.0, 0.2) == 0.0  # no conflict
        assert command(-1000.0, 0.0, -20.0, 0.0, 0.0, 23.0, 150.0, 1.0, 0.2) == 0.0  # already past


def test_registry_and_parsing():
    assert {n for n in law_names() if get_law(n).full_info} >= {"velocity-obstacle", "mvp"}
    assert not get_law("none").full_info and not get_law("paper").full_info
    assert parse_law("biased:beta=0.4:policy=shortest").params["beta"] == 0.4
    assert [law.name for law in parse_laws("all")] == law_names()
    assert [law.label for law in parse_laws("paper,biased,biased:beta=0.7,mvp")] == ["paper", "biased", "mvp"]
    with pytest.raises(ScenarioError, match=r"law biased.beta must lie in \[0, 1.5\] rad \(got 9.0\)"):
        parse_law("biased:beta=9")
    with pytest.raises(ScenarioError, match="has no parameter 'gamma'"):
        parse_law("paper:gamma=1")
    with pytest.raises(ScenarioError, match="unknown law 'pn'"):
        parse_law("pn")
    with pytest.raises(ScenarioError, match="law parameter 'beta' is given twice"):
        parse_law("biased:beta=0.5:beta=0.6")
    for typo, position in (("paper,,sided", 2), ("paper,sided,", 3), (",paper", 1)):
        with pytest.raises(ScenarioError, match=rf"law {position} is empty"):
            parse_laws(typo)
    with pytest.raises(ScenarioError, match="must name at least one law"):
        parse_laws(" ")


def test_biased_law_beats_the_paper_risk_ratio_fourfold():
    spec = load_campaign_spec("straight-line-v1")
    paper, biased = compare_laws(spec, [make_law("paper"), make_law("biased")], None, 3000, 11)
    assert paper.summary["risk_ratio"] > 0.02
    assert biased.summary["risk_ratio"] <= 0.25 * paper.summary["risk_ratio"]


def test_compare_cli_json(tmp_path):
    args = ["straight-line-v1", "--laws", "paper,mvp", "--sensor", "camera-good", "--n", "300", "--out", "c", "--json"]
    proc = losca_cli("compare", *args, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert set(data) == {"paper", "mvp"}
    for law, full in (("paper", False), ("mvp", True)):
        assert {"risk_ratio", "risk_ratio_ci", "full_info"} <= set(data[law]) and data[law]["full_info"] is full
    assert (tmp_path / "c" / "pareto.png").exists() and (tmp_path / "c" / "compare.md").exists()
    laws = losca_cli("laws", "--json")
    assert json.loads(laws.stdout)["biased"]["params"]["beta"]["default"] == 0.7
    bad = losca_cli("compare", "straight-line-v1", "--laws", "pn", cwd=tmp_path)
    assert bad.returncode == 2 and "unknown law 'pn'" in bad.stderr
