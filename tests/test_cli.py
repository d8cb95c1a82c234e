"""The command line end to end: run, reproduce, scenarios."""

import csv
import json
import os
import subprocess
import sys

import pyarrow.parquet as pq
import pytest

from losca.core.engine import RECORD_COLUMNS
from tests.conftest import losca_cli


@pytest.mark.parametrize(
    "args",
    [
        ["run", "paper-scenario-1-v1", "--obstacle-speed", "18", "--out", "o", "--json"],
        ["run", "paper-scenario-1-v1", "--obstacle-speed", "nan", "--out", "o"],
        ["campaign", "straight-line-v1", "--n", "0"],
    ],
)
def test_the_command_line_in_process_answers_as_a_new_process(tmp_path, args):
    """What the tests' in-process ``losca_cli`` returns is what ``python -m losca`` returns: the exit
    code, stdout and stderr, and the files written."""
    inside, outside = tmp_path / "inside", tmp_path / "outside"
    inside.mkdir(), outside.mkdir()
    got = losca_cli(*args, cwd=inside)
    real = subprocess.run([sys.executable, "-m", "losca", *args], capture_output=True, text=True, cwd=outside)
    assert (got.returncode, got.stdout, got.stderr) == (real.returncode, real.stdout, real.stderr)
    written = sorted(p.relative_to(inside) for p in inside.rglob("*") if p.is_file())
    assert written == sorted(p.relative_to(outside) for p in outside.rglob("*") if p.is_file())
    assert all((inside / name).read_bytes() == (outside / name).read_bytes() for name in written)


def test_an_ascii_console_gets_escapes_and_whole_cells(tmp_path):
    """Standard output in ASCII (an old terminal, ``PYTHONIOENCODING=ascii``): a character it lacks is
    written as a backslash escape. ``losca laws`` and ``reproduce`` had ended in a UnicodeEncodeError
    on the ellipsis with which rich cut a cell too wide for the 80 columns of a console that is not a
    terminal, and ``run`` on the name of its folder (the files written, the traceback printed). A cell
    now folds onto further lines instead, in any encoding."""
    env = {**os.environ, "PYTHONIOENCODING": "ascii"}
    args = [sys.executable, "-m", "losca", "run", "paper-scenario-1-v1", "--out", "r\u00e9sum\u00e9"]
    proc = subprocess.run(args, capture_output=True, text=True, env=env, cwd=tmp_path)
    assert (proc.returncode, proc.stderr) == (0, "")
    assert proc.stdout.endswith("wrote r\\xe9sum\\xe9/timeseries.csv, r\\xe9sum\\xe9/summary.json\n")
    listed = losca_cli("laws")
    assert listed.returncode == 0 and "\u2026" not in listed.stdout and "near-constant" in listed.stdout


def test_run_writes_csv_and_summary(tmp_path):
    proc = losca_cli("run", "paper-scenario-1-v1", "--obstacle-speed", "18", "--out", "o", "--json", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(proc.stdout)
    assert {"min_distance", "time_of_min_distance", "avoidance_intervals"} <= set(summary)
    assert summary["obstacle_speed"] == 18.0
    assert summary["avoidance_intervals"] == [[33.0, 300.0]]
    assert json.loads((tmp_path / "o" / "summary.json").read_text()) == summary
    with open(tmp_path / "o" / "timeseries.csv") as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == list(RECORD_COLUMNS)
    assert len(rows) == 30001
    assert min(float(r["d"]) for r in rows) >= summary["min_distance"]


def test_run_no_avoidance_parquet(tmp_path):
    proc = losca_cli("run", "paper-scenario-2-v1", "--no-avoidance", "--format", "parquet", "--out", "o", "--json", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(proc.stdout)
    assert summary["avoidance_intervals"] == []
    table = pq.read_table(tmp_path / "o" / "timeseries.parquet")
    assert table.column_names == list(RECORD_COLUMNS)
    assert max(table.column("switch").to_pylist()) == 0.0


def test_run_bad_format(tmp_path):
    proc = losca_cli("run", "paper-scenario-1-v1", "--format", "xlsx", cwd=tmp_path)
    assert proc.returncode == 2 and "--format must be one of 'csv', 'parquet' (got 'xlsx')" in proc.stderr
    assert list(tmp_path.iterdir()) == []


def test_scenarios_lists_builtins(tmp_path):
    proc = losca_cli("scenarios", cwd=tmp_path)
    assert proc.returncode == 0
    assert "paper-scenario-1-v1" in proc.stdout and "paper-scenario-2-v1" in proc.stdout


def test_reproduce_writes_figures_summary_and_claims(short_reproduction):
    out, stdout = short_reproduction
    names = {p.name for p in out.iterdir()}
    figures = {f"fig{n:02d}_{s}.png" for n, s in [(3, "paths"), (4, "rates"), (5, "eta"), (6, "distance"), (7, "paths"), (8, "rates"), (9, "speeds"), (10, "distances")]}
    assert figures | {"summary.json", "claims.md"} <= names
    summary = json.loads((out / "summary.json").read_text())
    assert len(summary["cases"]) == 5
    assert [c["obstacle_speed"] for c in summary["cases"]] == [0.0, 10.0, 18.0, 23.0, None]
    for case in summary["cases"]:
        assert set(case) == {"scenario", "obstacle_speed", "min_distance", "time_of_min_distance", "min_distance_without_avoidance"}
        assert case["min_distance"] > 0
    assert summary["certificate"]["obstacle_speed_max"] == pytest.approx(0.4430, abs=5e-5)
    assert "Claims table" in stdout


def test_claims_agree_with_the_measured_cases(short_reproduction):
    out, _ = short_reproduction
    summary = json.loads((out / "summary.json").read_text())
    claims = {c["statement"]: c for c in summary["claims"]}
    for case in summary["cases"][:4]:
        claim = claims[f"V_o = {case['obstacle_speed']:g} m/s: the distance stays above d_sf = 50 m"]
        assert claim["verdict"] == ("holds" if case["min_distance"] >= 50.0 else "fails")
        assert f"{case['min_distance']:.1f} m" in claim["measured"]
    table = (out / "claims.md").read_text()
    assert "| verdict |" in table and "## Reconstruction" in table
    assert table.count("\n| ") >= len(summary["claims"]) + 1


def test_figures_rendered_on_forked_workers_equal_those_drawn_in_process(scenario2, tmp_path, monkeypatch):
    """`reproduce` draws its figures on every core (forked workers); the files are the ones drawn in this
    process, byte for byte, in the order asked."""
    from losca import simulate
    from losca.report import plots, reproduce

    result = simulate(scenario2.model_copy(update={"simulation": scenario2.simulation.model_copy(update={"horizon": 20.0})}))
    figures = [(plots.scenario2_speeds, (result, 20.0, tmp_path / f"forked{k}.png")) for k in range(3)]
    monkeypatch.setattr(reproduce.os, "sched_getaffinity", lambda pid: {0, 1}, raising=False)
    assert reproduce._render(figures) == [tmp_path / f"forked{k}.png" for k in range(3)]
    monkeypatch.setattr(reproduce.os, "sched_getaffinity", lambda pid: {0}, raising=False)
    (serial,) = reproduce._render([(plots.scenario2_speeds, (result, 20.0, tmp_path / "serial.png"))])
    for k in range(3):
        assert (tmp_path / f"forked{k}.png").read_bytes() == serial.read_bytes()


def test_every_figure_is_drawn_with_the_collector_paused_and_restored(scenario2, tmp_path, monkeypatch):
    """Each public figure function pauses the cyclic garbage collector while it draws and leaves it as it
    found it, enabled or not."""
    import gc
    import inspect

    from losca import simulate
    from losca.report import plots

    public = [f for name, f in inspect.getmembers(plots, inspect.isfunction) if f.__module__ == plots.__name__ and not name.startswith("_")]
    assert public and all(getattr(f, "__wrapped__", None) for f in public)
    seen = []
    save = plots._save
    monkeypatch.setattr(plots, "_save", lambda fig, path, **kw: seen.append(gc.isenabled()) or save(fig, path, **kw))
    result = simulate(scenario2.model_copy(update={"simulation": scenario2.simulation.model_copy(update={"horizon": 20.0})}))
    was = gc.isenabled()
    try:
        for enabled in (True, False):
            (gc.enable if enabled else gc.disable)()
            plots.scenario2_speeds(result, 20.0, tmp_path / f"speeds-{enabled}.png")
            assert gc.isenabled() is enabled
    finally:
        (gc.enable if was else gc.disable)()
    assert seen == [False, False]


def test_the_console_script_exits_with_mains_code_and_a_frozen_collector(monkeypatch):
    """``losca`` and ``python -m losca`` go through ``console_script``, which exits with ``main``'s code after
    ``gc.freeze()`` (the interpreter's teardown then skips traversing numba's objects); ``main`` alone
    leaves the collector as it was."""
    import gc
    import runpy
    from importlib.metadata import entry_points

    import losca.cli as cli

    assert [point.value for point in entry_points(group="console_scripts", name="losca")] == ["losca.cli:console_script"]
    called = []
    monkeypatch.setattr(cli, "console_script", lambda: called.append("console_script"))
    runpy.run_module("losca", run_name="__main__")
    assert called == ["console_script"]
    monkeypatch.undo()
    before = gc.get_freeze_count()
    assert cli.main(["scenarios"]) == 0 and gc.get_freeze_count() == before
    monkeypatch.setattr(cli, "main", lambda: 3)
    try:
        with pytest.raises(SystemExit) as exit_:
            cli.console_script()
        assert exit_.value.code == 3 and gc.get_freeze_count() > before
    finally:
        gc.unfreeze()
