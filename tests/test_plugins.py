"""Laws users write: registered from outside the package (a Python call, an entry point), flown by
run, campaign and compare, and bit for bit the same as the built-in law they reproduce."""

import json
import os
import re
from pathlib import Path

import numpy as np
import pytest
from numba import njit

import losca
from losca import Law, Param, ScenarioError, load_scenario, make_law, parse_law, register_law, simulate
from losca.core.engine import RECORD_COLUMNS, SUMMARY
from losca.evaluation.campaign import plan_campaign, read_shard, run_campaign, shard_path
from losca.evaluation.compare import compare_laws
from losca.evaluation.encounters import campaign_from_dict, load_campaign_spec
from losca.scenarios import _builtin_files
from tests.conftest import losca_cli, losca_cli_in_a_new_process
from tests.plugin_law import ABEAM, FAULTY, HARD_OVER_SUM, NAN, PAPER_AGAIN

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module", autouse=True)
def registered():
    for law in (ABEAM, PAPER_AGAIN):
        register_law(law, replace=True)


def test_user_law_equals_the_builtin_bit_for_bit(scenario1):
    for speed in (10.0, 23.0):
        ours = simulate(scenario1, obstacle_speed=speed, law="tests-paper")
        builtin = simulate(scenario1, obstacle_speed=speed, law="paper")
        for name in RECORD_COLUMNS:
            assert ours.data[name].tobytes() == builtin.data[name].tobytes(), name


def test_user_law_in_campaign_and_compare_equals_the_builtin(tmp_path):
    spec = load_campaign_spec("straight-line-v1")
    data = spec.model_dump(mode="json")
    data["id"] = "user-law-v1"
    data["avoidance"]["law"] = "tests-paper"
    data["shard_size"] = 300
    ours = run_campaign(plan_campaign(campaign_from_dict(data), 300, 4), tmp_path / "ours")
    data["avoidance"]["law"] = "paper"
    theirs = run_campaign(plan_campaign(campaign_from_dict(data), 300, 4), tmp_path / "theirs")
    a = read_shard(shard_path(tmp_path / "ours", 0), ours.plan.fingerprint, 0, 300)
    b = read_shard(shard_path(tmp_path / "theirs", 0), theirs.plan.fingerprint, 0, 300)
    assert a.keys() == b.keys() and all(a[k].tobytes() == b[k].tobytes() for k in a)
    assert ours.summary["risk_ratio"] == theirs.summary["risk_ratio"] > 0
    results = compare_laws(spec, [make_law("paper"), make_law("tests-paper"), make_law("abeam")], None, 400, 2)
    assert results[0].summary == results[1].summary
    assert 0.0 <= results[2].summary["risk_ratio"] < 1.0  # the abeam law avoids something


def test_every_law_and_sensor_flies_a_scenario(scenario1):
    for name in losca.law_names():
        for sensor in ("ideal", "camera-good", "camera-poor"):
            result = simulate(scenario1, obstacle_speed=10.0, law=name, sensor=sensor)
            assert np.isfinite(result.min_distance) and result.law == name and result.sensor == sensor


def test_registration_checks_the_signature():
    @njit
    def peeking(t, psi_r, v_r, rel_x, rel_y, stamp, valid, active, params, memory):
        return 0.0, memory

    with pytest.raises(ScenarioError, match=r"a 'los' command takes \(t, psi_r, v_r, bearing, stamp, valid, active, params, memory\)"):
        register_law(Law("peeking", peeking))
    with pytest.raises(ScenarioError, match="must be a numba.njit function"):
        register_law(Law("plain", lambda t, psi_r, v_r, bearing, stamp, valid, active, params, memory: (0.0, memory)))
    with pytest.raises(ScenarioError, match="is registered already"):
        register_law(Law("paper", PAPER_AGAIN.command, params=PAPER_AGAIN.params, memory=PAPER_AGAIN.memory))
    with pytest.raises(ScenarioError, match="needs low <= default <= high"):
        register_law(Law("bounds", ABEAM.command, params={"k": Param(20.0, 0.0, 10.0), "offset": ABEAM.params["offset"]}, memory=ABEAM.memory))



@pytest.mark.parametrize(
    "change, message",
    [
        ({"params": [1.0]}, r"law wrong: params must be a dict of name to losca.Param \(got list\)"),
        ({"params": {"k": 1.0}}, r"law wrong.k: must be a losca.Param \(got float 1.0\)"),
        ({"params": {"k=": Param(1.0, 0.0, 2.0)}}, r"a parameter's name must be lowercase letters, digits and '_', starting with a letter \(got 'k='\)"),
        ({"params": {"k": Param("x", 0.0, 2.0)}}, r"law wrong.k: a numeric parameter needs .* \(got low=0.0, default='x', high=2.0\)"),
        ({"params": {"k": Param(float("nan"), 0.0, 2.0)}}, r"\(got low=0.0, default=nan, high=2.0\)"),
        ({"params": {"k": Param(1.0, 0.0, 2.0, unit=None)}}, r"law wrong.k: unit must be a str \(got None\)"),
        ({"params": {"k": Param("a b", choices=("a b", "c"))}}, r"law wrong.k: choices must be a tuple of names .* \(got \('a b', 'c'\)\)"),
        ({"params": {"k": Param("a", choices=("a", "a"))}}, r"law wrong.k: choices must differ"),
        ({"memory": [0.0]}, r"law wrong: memory must be a dict of field name to initial value \(got list\)"),
        ({"memory": {"side": "left"}}, r"law wrong: memory field side must start as a number \(got str 'left'\)"),
        ({"description": 3}, r"law wrong: description must be a str \(got int 3\)"),
    ],
)
def test_registration_names_the_field_of_a_wrong_declaration(change, message):
    declaration = {"params": {}, "memory": {}, **change}
    with pytest.raises(ScenarioError, match=message):
        register_law(Law("wrong", PAPER_AGAIN.command, **declaration))
    assert "wrong" not in losca.law_names()



def test_a_declaration_in_numpy_numbers_lists_as_in_floats(monkeypatch):
    """numpy's numbers are numbers; `losca laws --json` and every output then write plain floats (a
    float32 default broke the JSON writer)."""
    import losca.flight.laws as registry

    monkeypatch.setattr(registry, "_REGISTRY", dict(registry._REGISTRY))
    offset = ABEAM.params["offset"]
    register_law(Law("numpy-abeam", ABEAM.command, params={"k": Param(np.float32(1.0), np.int64(0), np.float64(10.0)), "offset": offset},
                     memory={"side": np.float32(0.0)}))  # fmt: skip
    listed = losca_cli("laws", "--json")
    assert listed.returncode == 0 and json.loads(listed.stdout)["numpy-abeam"]["params"]["k"] == {
        "default": 1.0, "low": 0.0, "high": 10.0, "unit": "", "doc": "", "choices": []}  # fmt: skip
    chosen = make_law("numpy-abeam")  # what run, campaign and compare write into their JSON
    assert chosen.params == {"k": 1.0, "offset": offset.default} and type(chosen.params["k"]) is float

def test_a_plugin_that_does_not_register_is_named_by_every_command(tmp_path, monkeypatch, capsys):
    from importlib.metadata import EntryPoint

    import losca.flight.laws as registry
    from losca.cli import main
    from losca.errors import PluginError

    (tmp_path / "broken_laws.py").write_text("from dataclasses import replace\nfrom tests.plugin_law import PAPER_AGAIN\nNOT_A_LAW = 42\nSHADOW = replace(PAPER_AGAIN, name='paper')\n")
    (tmp_path / "unparsable_laws.py").write_text("def law(:\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    for name, value in (("_REGISTRY", {}), ("_LOADED", False), ("_PLUGIN_PROBLEMS", ())):
        monkeypatch.setattr(registry, name, value)
    points = [
        EntryPoint("abeam", "tests.plugin_law:ABEAM", "losca.laws"),
        EntryPoint("number", "broken_laws:NOT_A_LAW", "losca.laws"),
        EntryPoint("unparsable", "unparsable_laws:LAW", "losca.laws"),
        EntryPoint("absent", "no_such_module_of_laws:LAW", "losca.laws"),
    ]
    monkeypatch.setattr(registry, "entry_points", lambda group: points if group == registry.ENTRY_POINT_GROUP else [])
    expected = (
        r"law plugin number = broken_laws:NOT_A_LAW must name a losca.Law or a list of them \(got int\); fix it or remove the entry point; "
        r"law plugin unparsable = unparsable_laws:LAW does not load: SyntaxError: .*\(unparsable_laws.py, line 1\); fix it or remove the entry point; "
        r"law plugin absent = no_such_module_of_laws:LAW does not load: ModuleNotFoundError: No module named 'no_such_module_of_laws'; "
        r"fix it or remove the entry point"
    )
    for _ in range(2):  # not only the first time: no command flies the registry without them
        with pytest.raises(PluginError) as raised:
            losca.law_names()
        assert re.fullmatch(expected, str(raised.value)), str(raised.value)
    monkeypatch.chdir(tmp_path)
    for command in (["laws"], ["run", "paper-scenario-1-v1", "--out", "run"], ["campaign", "straight-line-v1", "--n", "3"]):
        assert main(command) == 2  # the plugin's line as it is, not as a fault of the scenario's avoidance.law
        out, err = capsys.readouterr()
        assert out == "" and err.count("\n") == 1 and err.startswith("error: law plugin number = broken_laws:NOT_A_LAW"), err
    assert not (tmp_path / "run").exists() and not (tmp_path / "losca-out").exists()
    assert "abeam" in registry._REGISTRY  # the plugin that loads is registered beside the report of the others

    for name, value in (("_REGISTRY", {}), ("_LOADED", False), ("_PLUGIN_PROBLEMS", ())):
        monkeypatch.setattr(registry, name, value)
    points[:] = [EntryPoint("shadow", "broken_laws:SHADOW", "losca.laws")]
    with pytest.raises(PluginError, match=r"^law plugin shadow = broken_laws:SHADOW: a law named 'paper' is registered already \(built in or by another plugin\); rename it$"):
        losca.law_names()


def _plugin_environment(tmp_path):
    """A distribution on the path whose ``losca.laws`` entry point names the law in tests/plugin_law.py."""
    site = tmp_path / "site"
    info = site / "losca_user_laws-1.0.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: losca-user-laws\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text("[losca.laws]\nabeam = tests.plugin_law:ABEAM\n")
    return {**os.environ, "PYTHONPATH": os.pathsep.join([str(site), str(ROOT)])}


def test_entry_point_law_reaches_the_cli(tmp_path):
    spec = tmp_path / "abeam.toml"
    spec.write_text(_builtin_files("campaigns")["straight-line-v1"].read_text().replace('law = "paper"\nparams = { k = 1.1 }', 'law = "abeam"\nparams = { k = 1.0 }').replace('id = "straight-line-v1"', 'id = "abeam-v1"'))
    laws, run, compare, campaign = losca_cli_in_a_new_process(
        ["laws", "--json"],
        ["run", "paper-scenario-1-v1", "--obstacle-speed", "18", "--law", "abeam:offset=2.0", "--out", "r", "--json"],
        ["compare", "straight-line-v1", "--laws", "paper,abeam", "--n", "200", "--out", "c", "--no-figures", "--json"],
        ["campaign", spec, "--n", "200", "--out", "k", "--no-figures", "--json"],
        env=_plugin_environment(tmp_path), cwd=tmp_path,
    )  # fmt: skip
    assert laws.returncode == 0, laws.stderr
    assert json.loads(laws.stdout)["abeam"]["params"]["offset"]["unit"] == "rad"
    assert run.returncode == 0, run.stderr
    summary = json.loads(run.stdout)
    expected = simulate(load_scenario("paper-scenario-1-v1"), obstacle_speed=18.0, law="abeam:offset=2.0")
    assert summary["law"] == "abeam:offset=2" and summary["min_distance"] == expected.min_distance
    assert compare.returncode == 0, compare.stderr
    assert set(json.loads(compare.stdout)) == {"paper", "abeam"}
    assert campaign.returncode == 0, campaign.stderr
    assert json.loads(campaign.stdout)["encounters"] == 200


def test_cli_law_and_sensor_flags_equal_the_scenario_file(tmp_path):
    text = _builtin_files()["paper-scenario-1-v1"].read_text()
    file = tmp_path / "biased.toml"
    file.write_text(text.replace('law = "paper"\nparams = { k = 1.1 }', 'law = "biased"\nparams = { beta = 0.5 }\nsensor = "camera-good"'))
    runs = {}
    for name, args in (("flags", ["paper-scenario-1-v1", "--law", "biased:beta=0.5", "--sensor", "camera-good"]), ("file", [str(file)])):
        proc = losca_cli("run", *args, "--obstacle-speed", "18", "--out", name, cwd=tmp_path)
        assert proc.returncode == 0, proc.stderr
        runs[name] = (tmp_path / name / "timeseries.csv").read_bytes()
    assert runs["flags"] == runs["file"]
    assert json.loads((tmp_path / "flags" / "summary.json").read_text())["law"] == "biased:beta=0.5"


def _with_the_faulty_law(monkeypatch) -> None:
    """`tests-faulty` registered for this test only."""
    import losca.flight.laws as registry

    monkeypatch.setattr(registry, "_REGISTRY", dict(registry._REGISTRY))
    register_law(FAULTY)


def _faulty_batch(scenario1, monkeypatch):
    from losca.flight.lowering import lower_scenario

    _with_the_faulty_law(monkeypatch)
    return lower_scenario(scenario1, obstacle_speed=18.0, law="tests-faulty").rows(np.zeros(3, dtype=int))


class _Refused(Exception):
    pass


@pytest.mark.parametrize("threads", [1, 2])
def test_a_law_that_raises_stops_the_shared_kernel(scenario1, monkeypatch, capfd, threads):
    """A law's step is a C callable and cannot pass an exception on: the shared kernel (shipped, no
    compilation) stops and hands the batch to the law's own kernel to raise it (``_raise_from_the_law``,
    which compiles that kernel: the slow test below); a law that never fails flies the nominal path,
    and nothing is printed on the way."""
    from losca.flight import engine
    from losca.flight.lowering import lower_scenario

    batch = _faulty_batch(scenario1, monkeypatch)
    handed = []

    def hand_over(failed, record, threads):
        handed.append((failed, record, threads))
        raise _Refused

    monkeypatch.setattr(engine, "_raise_from_the_law", hand_over)
    with pytest.raises(_Refused):
        engine.fly(batch, threads, kernel="shared")
    assert handed == [(batch, False, threads)]
    late = engine.fly(lower_scenario(scenario1, obstacle_speed=18.0, law="tests-faulty:t_fail=1e4"), threads, kernel="shared")
    unavoided = engine.fly(lower_scenario(scenario1, obstacle_speed=18.0, avoidance=False), threads)
    assert late.summaries[0, SUMMARY.steps_on] > 0  # switched on, never failing: a zero command, the nominal path (stepped, not coasted)
    assert late.distances[0] == pytest.approx(unavoided.distances[0], rel=1e-12)
    assert capfd.readouterr().err == ""


@pytest.mark.slow
@pytest.mark.parametrize("threads", [1, 2])
def test_a_law_that_raises_raises_its_own_exception_from_either_kernel(scenario1, monkeypatch, capfd, threads):
    """The law's own exception, from the shared kernel (through the law's own kernel, where its command is
    inlined) as from its own kernel, nothing printed on the way (numba compiles the law's kernel: 14 s
    of a cold run)."""
    from losca.flight.engine import fly

    batch = _faulty_batch(scenario1, monkeypatch)
    for kernel in ("shared", "specialised"):
        with pytest.raises(ValueError, match="^tests-faulty: switched on past t_fail$"):
            fly(batch, threads, kernel=kernel)
    assert capfd.readouterr().err == ""


NAN_REFUSED = r"^law 'tests-faulty:fault=nan:t_fail=0' commanded a turn rate of NaN while switched on; its command must return a number \[rad/s\]$"


def test_a_nan_command_is_refused_not_flown(scenario1, monkeypatch, tmp_path, capsys):
    """A NaN command while switched on would make the state NaN, and every distance after it compares false,
    so the minimum distance would stay at its last finite value: the shared kernel, against one intruder
    and several, refuses it instead (the law's own kernel too: the slow test below), and the CLI says so
    in one line and writes nothing."""
    from losca.cli import main
    from losca.evaluation.encounters import draw_encounters, lower
    from losca.flight.engine import fly
    from losca.flight.lowering import lower_scenario
    from losca.seeds import generator

    _with_the_faulty_law(monkeypatch)
    with pytest.raises(losca.LoscaError, match=NAN_REFUSED):
        fly(lower_scenario(scenario1, obstacle_speed=18.0, law=NAN), 1, kernel="shared")
    spec = load_campaign_spec("multi-intruder-v1")
    several = lower(spec, draw_encounters(spec, generator(1, 0), 0, 4), avoidance=True).with_law(parse_law(NAN))
    with pytest.raises(losca.LoscaError, match=NAN_REFUSED):
        fly(several, 2, kernel="shared")
    monkeypatch.chdir(tmp_path)
    assert main(["run", "paper-scenario-1-v1", "--law", NAN, "--out", "nan"]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1 and not (tmp_path / "nan").exists()


@pytest.mark.slow
def test_the_laws_own_kernel_refuses_a_nan_command(scenario1, monkeypatch):
    """The same refusal from the law's own kernel for one intruder (numba compiles it: 13.5 s of a cold run)."""
    from losca.flight.engine import fly
    from losca.flight.lowering import lower_scenario

    _with_the_faulty_law(monkeypatch)
    with pytest.raises(losca.LoscaError, match=NAN_REFUSED):
        fly(lower_scenario(scenario1, obstacle_speed=18.0, law=NAN), 1, kernel="specialised")


def _opposite_infinities(monkeypatch):
    """`tests-hard-over` registered (rule `sum`), and 8 `multi-intruder-v1` encounters flown by it."""
    import losca.flight.laws as registry
    from losca.evaluation.encounters import draw_encounters, lower
    from losca.seeds import generator

    monkeypatch.setattr(registry, "_REGISTRY", dict(registry._REGISTRY))
    register_law(HARD_OVER_SUM)
    spec = load_campaign_spec("multi-intruder-v1")
    return lower(spec, draw_encounters(spec, generator(1, 0), 0, 8), avoidance=True).with_law(make_law("tests-hard-over"))


OPPOSITE_INFINITIES = (
    r"^law 'tests-hard-over' commanded \+inf and -inf against two intruders at once, which sum to NaN under its intruders rule 'sum'; "
    r"its command must be finite under that rule \[rad/s\]$"
)


def test_an_infinite_command_saturates_and_a_sum_of_opposite_infinities_is_refused(scenario1, monkeypatch):
    """+inf saturates at the turn-rate limit (one intruder: a finite flight that turns);
    under the rule `sum`, +inf against one intruder and -inf against another are NaN, refused by the shared
    kernel (the law's own kernel for several intruders: the slow test below, which compiles it)."""
    from losca.flight.engine import fly
    from losca.flight.lowering import lower_scenario

    several = _opposite_infinities(monkeypatch)
    alone = fly(lower_scenario(scenario1, obstacle_speed=18.0, law="tests-hard-over"), 1)
    assert alone.summaries[0, SUMMARY.steps_on] > 0
    assert np.isfinite(alone.finals).all() and 0.0 < alone.distances[0] < 1e4
    with pytest.raises(losca.LoscaError, match=OPPOSITE_INFINITIES):
        fly(several, 1, kernel="shared")


@pytest.mark.slow
def test_the_laws_own_kernel_refuses_a_sum_of_opposite_infinities(monkeypatch):
    """The same refusal from the law's own kernel for several intruders (numba compiles it: 15 s of a cold run)."""
    from losca.flight.engine import fly

    with pytest.raises(losca.LoscaError, match=OPPOSITE_INFINITIES):
        fly(_opposite_infinities(monkeypatch), 1, kernel="specialised")


@njit
def _memory_too_long(t, psi_r, v_r, bearing, stamp, valid, active, params, memory):
    return 0.0, (1.0, 2.0)


@njit
def _two_params_unpacked(t, psi_r, v_r, bearing, stamp, valid, active, params, memory):
    a, b = params
    return a * b, memory


@njit
def _no_memory_returned(t, psi_r, v_r, bearing, stamp, valid, active, params, memory):
    return 0.0


BROKEN_LAWS = [
    (_memory_too_long, {"memory": {"side": 0.0}}, r"its command must return a memory of 1 float \(side\) \(got \(1\.0, 2\.0\)\)$"),
    (_two_params_unpacked, {"params": {"k": Param(1.0, 0.0, 2.0, "1/s", "gain")}},
     r"numba cannot compile its command for the kernels' arguments: .*wrong tuple length for params.*expected 2, got 1.* \(.*test_plugins\.py, line \d+\)$"),
    (_no_memory_returned, {}, r"its command must return \(omega_ca, memory\) \(got 0\.0\)$"),
]  # fmt: skip


@pytest.mark.parametrize(("command", "declaration", "reason"), BROKEN_LAWS, ids=["memory-length", "params-length", "no-memory"])
def test_a_law_that_breaks_the_interface_is_named_with_the_reason(scenario1, monkeypatch, tmp_path, capsys, command, declaration, reason):
    """A command numba cannot compile into the kernels, or one that returns the wrong shape, is answered
    with one line that names the law, the reason and the place (the CLI: that line, exit 2, nothing written)."""
    import losca.flight.laws as registry
    from losca.cli import main
    from losca.flight.engine import fly
    from losca.flight.lowering import lower_scenario

    monkeypatch.setattr(registry, "_REGISTRY", dict(registry._REGISTRY))
    register_law(Law("tests-broken", command, **declaration))
    for kernel in ("shared", "specialised"):
        with pytest.raises(losca.LoscaError, match="^law 'tests-broken': " + reason):
            fly(lower_scenario(scenario1, obstacle_speed=18.0, law="tests-broken"), 1, kernel=kernel)
    monkeypatch.chdir(tmp_path)
    assert main(["run", "paper-scenario-1-v1", "--law", "tests-broken", "--out", "broken"]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1 and not (tmp_path / "broken").exists()


def test_envelope_flies_any_law_and_sensor():
    from losca.flight.sensors import sensor_profile
    from losca.theory.envelope import empirical_worst_case

    radii, speeds = np.array([800.0]), np.array([5.0, 20.0])
    paper = empirical_worst_case(radii, speeds, 8)
    ours = empirical_worst_case(radii, speeds, 8, law=make_law("tests-paper"))
    assert np.array_equal(paper, ours)
    other = empirical_worst_case(radii, speeds, 8, law=make_law("abeam"), sensor=sensor_profile("camera-good"))
    assert other.shape == (1, 2) and np.all(np.isfinite(other))
