"""Every input answered: exit 0 or 2, one line, no traceback, nothing written on refusal, finite outputs."""

import copy
import json
import math
import os
import subprocess
import sys
import tomllib
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from losca.cli import main
from losca.core.geometry import wrap_angle
from losca.scenarios import _builtin_files
from tests.conftest import losca_cli_in_a_new_process

SCENARIO = tomllib.loads(_builtin_files()["paper-scenario-1-v1"].read_text())
SCENARIO["simulation"]["horizon"] = 60.0  # detection at 33 s: every part flies, in a fifth of the steps
CAMPAIGN = tomllib.loads(_builtin_files("campaigns")["straight-line-v1"].read_text())
NASTY = [math.nan, math.inf, -math.inf, 1e300, -1e300, 1e12, -1.0, 0.0, "text", True, [1, 2], {"a": 1}, None]


def _paths(doc, prefix=()):
    for key, value in doc.items():
        yield (*prefix, key)
        if isinstance(value, dict):
            yield from _paths(value, (*prefix, key))


def _mutate(doc, path, action, value):
    out = copy.deepcopy(doc)
    parent = out
    for key in path[:-1]:
        parent = parent[key]
    key = path[-1]
    if action == "delete":
        del parent[key]
    elif action == "rename":
        parent[f"{key}_x"] = parent.pop(key)
    else:
        parent[key] = value
    return out


def _toml(doc) -> str:
    """A TOML writer for the mutated documents (strings, numbers, booleans, lists, tables)."""

    def value(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, float):
            return "nan" if math.isnan(v) else ("inf" if v == math.inf else "-inf" if v == -math.inf else repr(v))
        if isinstance(v, int):
            return str(v)
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        if isinstance(v, dict):
            return "{ " + ", ".join(f"{k} = {value(x)}" for k, x in v.items()) + " }"
        raise TypeError(v)

    lines, tables = [], []

    def emit(table, name):
        scalars = {k: v for k, v in table.items() if not isinstance(v, dict) or not v or name == ""}
        nested = {k: v for k, v in table.items() if isinstance(v, dict) and v and k not in scalars}
        if name:
            tables.append(f"[{name}]")
        for k, v in table.items():
            if k in nested:
                continue
            if v is None:
                continue
            (tables if name else lines).append(f"{k} = {value(v)}")
        for k, v in nested.items():
            emit(v, f"{name}.{k}" if name else k)

    top = {k: v for k, v in doc.items() if not isinstance(v, dict)}
    emit(top, "")
    for k, v in doc.items():
        if isinstance(v, dict):
            emit(v, k)
    return "\n".join(lines + tables) + "\n"


def _cli(capsys, *args):
    code = main([str(a) for a in args])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def _answered(code, err):
    assert code in (0, 2), code
    assert "Traceback" not in err
    if code == 2:
        assert len(err.strip().splitlines()) == 1 and err.startswith("error: "), err


mutation = st.tuples(st.sampled_from(["delete", "rename", "replace"]), st.sampled_from(NASTY))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.sampled_from(list(_paths(SCENARIO))), mutation)
def test_mutated_scenario_files_are_answered(tmp_path_factory, capsys, path, change):
    folder = tmp_path_factory.mktemp("scenario")
    doc = _mutate(SCENARIO, path, *change)
    file = folder / "case.toml"
    file.write_text(_toml(doc))
    out = folder / "out"
    code, stdout, err = _cli(capsys, "run", file, "--out", out, "--json")
    _answered(code, err)
    if code == 2:
        assert not out.exists()
    else:
        summary = json.loads(stdout)
        assert summary["min_distance"] is not None and math.isfinite(summary["min_distance"])


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.sampled_from(list(_paths(CAMPAIGN))), mutation)
def test_mutated_campaign_specs_are_answered(tmp_path_factory, capsys, path, change):
    folder = tmp_path_factory.mktemp("campaign")
    doc = _mutate(CAMPAIGN, path, *change)
    doc["shard_size"] = doc.get("shard_size", 50) if not isinstance(doc.get("shard_size"), int) else 50
    file = folder / "spec.toml"
    file.write_text(_toml(doc))
    out = folder / "out"
    code, stdout, err = _cli(capsys, "campaign", file, "--n", 50, "--out", out, "--json", "--no-figures")
    _answered(code, err)
    if code == 2:
        assert not out.exists()
    else:
        summary = json.loads(stdout)
        assert summary["encounters"] == 50


ARGUMENTS = {
    "--obstacle-speed": ["1e300", "-1", "nan", "inf", "abc", "5"],
    "--law": ["biased:beta=9", "pn", "paper:k=abc", "paper:k", "biased:policy=sideways", "adaptive:rate=1e-300", "mvp:protect_radius=100"],
    "--sensor": ["lidar", "camera-poor", ""],
    "--format": ["xlsx", "parquet"],
}


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.dictionaries(st.sampled_from(sorted(ARGUMENTS)), st.integers(0, 6), min_size=1, max_size=3))
def test_run_arguments_are_answered(tmp_path_factory, capsys, choice):
    folder = tmp_path_factory.mktemp("args")
    args = ["run", "paper-scenario-1-v1", "--out", folder / "out", "--json"]
    for option, k in choice.items():
        values = ARGUMENTS[option]
        args += [option, values[k % len(values)]]
    code, stdout, err = _cli(capsys, *args)
    _answered(code, err)
    if code == 0:
        assert math.isfinite(json.loads(stdout)["min_distance"])
    else:
        assert not (folder / "out").exists()


def test_out_that_is_a_file_or_under_a_file(tmp_path, capsys):
    file = tmp_path / "taken"
    file.write_text("x")
    for out in (file, file / "below"):
        for args in (["run", "paper-scenario-1-v1"], ["campaign", "straight-line-v1", "--n", "10"], ["compare", "straight-line-v1", "--n", "10"]):
            code, _, err = _cli(capsys, *args, "--out", out)
            _answered(code, err)
            assert code == 2 and "is a file, not a folder" in err
    assert file.read_text() == "x"
    (tmp_path / "dangling").symlink_to(tmp_path / "nowhere")
    (tmp_path / "loop").symlink_to(tmp_path / "loop")
    for out in (tmp_path / "dangling", tmp_path / "dangling" / "below", tmp_path / "loop"):
        code, _, err = _cli(capsys, "run", "paper-scenario-1-v1", "--out", out)
        _answered(code, err)
        assert code == 2 and "which leads to no folder; choose another --out" in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dangling", "loop", "taken"]


@pytest.mark.parametrize("value", ["0", "-2", "abc", "", "2.5"])
def test_a_thread_count_numba_cannot_take_is_one_line(tmp_path, capsys, monkeypatch, value):
    """numba's import raises on NUMBA_NUM_THREADS below 1 and replaces what it cannot read by every core,
    with a warning; the command line refuses both before anything imports numba."""
    monkeypatch.setenv("NUMBA_NUM_THREADS", value)
    out = tmp_path / "o"
    code, _, err = _cli(capsys, "run", "paper-scenario-1-v1", "--out", out)
    _answered(code, err)
    assert code == 2 and f"NUMBA_NUM_THREADS must be a whole number >= 1, the threads a batch may fly on (got {value!r})" in err
    assert not out.exists()
    monkeypatch.setenv("NUMBA_NUM_THREADS", " 3")  # numba's int() reads it
    assert _cli(capsys, "scenarios", "--json")[0] == 0


def test_more_workers_than_numba_may_start_says_where_the_limit_comes_from(tmp_path, capsys, monkeypatch):
    import numba

    monkeypatch.setattr(numba.config, "NUMBA_NUM_THREADS", 1)
    out = tmp_path / "c"
    code, _, err = _cli(capsys, "campaign", "straight-line-v1", "--n", "10", "--workers", "2", "--out", out)
    assert code == 2 and err == "error: workers must be an integer in [1, 1] (got 2): at most numba's NUMBA_NUM_THREADS (every core unless set)\n"
    assert not out.exists()


def _disk_full_after(size):
    """A writer's replacement that writes ``size`` bytes of its file, then fails as a full disk does."""

    def write(*args, **kwargs):
        target = next(a for a in (*args, *kwargs.values()) if isinstance(a, (str, os.PathLike)))
        Path(target).write_bytes(b"x" * size)
        raise OSError(28, "No space left on device")

    return write


def test_a_write_that_fails_part_way_leaves_no_file_under_its_name(tmp_path):
    from losca.jsonio import whole_file, write_json

    path = tmp_path / "summary.json"
    with pytest.raises(OSError) as failed, whole_file(path) as tmp:
        assert tmp.parent == tmp_path and tmp.suffix == ".json" and tmp.name.startswith(".")
        _disk_full_after(10)(tmp)
    assert failed.value.errno == 28 and list(tmp_path.iterdir()) == []
    assert write_json(path, {"a": 1}) == path and json.loads(path.read_text()) == {"a": 1} and list(tmp_path.iterdir()) == [path]


def test_the_temporaries_of_a_killed_writer_are_removed_and_a_running_ones_kept(tmp_path):
    """A process killed with SIGKILL while it wrote leaves its hidden temporary behind; the next write into
    that folder removes it, and leaves a running writer's, and every other file, alone."""
    from losca.jsonio import write_json

    gone = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    dead, alive = int(gone.stdout), os.getppid()
    left = [f".shard-00003.{dead}.tmp.parquet", f".summary.{dead}.tmp.json", f".timeseries.{dead}.tmp.csv"]
    kept = [f".summary.{alive}.tmp.json", f".notes.{dead}.txt", "summary.tmp.json", f".x.{dead}0000000000.tmp.json"]
    for name in left + kept:
        (tmp_path / name).write_text("partial")
    write_json(tmp_path / "tables.json", {"a": 1})
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(kept + ["tables.json"])


def test_a_full_disk_or_an_interrupt_takes_back_what_the_command_wrote(tmp_path, capsys, monkeypatch):
    import pyarrow.parquet as pq

    import losca.flight.sim as sim

    monkeypatch.setattr(sim.np, "savetxt", _disk_full_after(100))
    new, empty = tmp_path / "new", tmp_path / "empty"
    empty.mkdir()
    for out in (new, empty):
        code, _, err = _cli(capsys, "run", "paper-scenario-1-v1", "--out", out)
        assert (code, err) == (2, f"error: --out {out}: cannot write (No space left on device)\n")
    assert not new.exists() and list(empty.iterdir()) == []

    def interrupted(target, *args, **kwargs):
        Path(target).write_bytes(b"x" * 100)
        raise KeyboardInterrupt

    monkeypatch.setattr(sim.np, "savetxt", interrupted)  # Ctrl-C takes back the same way
    assert _cli(capsys, "run", "paper-scenario-1-v1", "--out", new) == (130, "", "error: interrupted\n") and not new.exists()
    monkeypatch.undo()
    written, write_table = [], pq.write_table

    def second_fails(table, where, *args, **kwargs):
        written.append(where)
        if len(written) == 2:
            _disk_full_after(100)(where)
        return write_table(table, where, *args, **kwargs)

    monkeypatch.setattr(pq, "write_table", second_fails)
    spec = tmp_path / "small.toml"
    spec.write_text(_toml({**CAMPAIGN, "id": "small-v1", "shard_size": 300}))
    out = tmp_path / "c"
    code, _, err = _cli(capsys, "campaign", spec, "--n", "700", "--out", out, "--no-figures")
    hint = "; the shards written are kept: make room and pass --resume"
    assert (code, err) == (2, f"error: --out {out}: cannot write (No space left on device){hint}\n")
    assert sorted(p.name for p in out.iterdir()) == ["campaign.json", "shards"] and [p.name for p in (out / "shards").iterdir()] == ["shard-000000.parquet"]

    def interrupted_table(table, where, *args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(pq, "write_table", interrupted_table)
    code, _, err = _cli(capsys, "campaign", spec, "--n", "700", "--out", out, "--no-figures", "--resume")
    assert (code, err) == (130, "error: interrupted; the shards written are kept: pass --resume to go on\n")
    assert [p.name for p in (out / "shards").iterdir()] == ["shard-000000.parquet"]


def test_run_refuses_a_used_folder_without_force_and_fails_on_violation(tmp_path, capsys):
    out = tmp_path / "o"
    assert _cli(capsys, "run", "paper-scenario-1-v1", "--obstacle-speed", "18", "--out", out, "--json")[0] == 0
    code, _, err = _cli(capsys, "run", "paper-scenario-1-v1", "--out", out)
    assert code == 2 and "pass --force" in err
    assert _cli(capsys, "run", "paper-scenario-1-v1", "--obstacle-speed", "18", "--out", out, "--force", "--fail-on-violation", "--json")[0] == 0
    code, stdout, _ = _cli(capsys, "run", "paper-scenario-1-v1", "--obstacle-speed", "23", "--out", out, "--force", "--fail-on-violation", "--json")
    assert code == 1 and json.loads(stdout)["safety_distance_kept"] is False  # 24.3 m < d_sf = 50 m


def test_campaign_manifest_and_shard_damage(tmp_path, capsys):
    out = tmp_path / "c"
    args = ["campaign", "straight-line-v1", "--n", "40", "--out", out, "--no-figures", "--json"]
    assert _cli(capsys, *args)[0] == 0
    manifest = (out / "campaign.json").read_bytes()
    for damage in (b"[1, 2, 3]", bytes(range(256))):
        (out / "campaign.json").write_bytes(damage)
        code, _, err = _cli(capsys, *args, "--resume")
        _answered(code, err)
        assert code == 2 and "campaign.json" in err
    (out / "campaign.json").unlink()
    (out / "campaign.json").symlink_to("/dev/zero")  # read whole, it would never end
    code, _, err = _cli(capsys, *args, "--resume")
    assert (code, err) == (2, f"error: {out / 'campaign.json'} is not a file; remove it, pass --force, or choose another --out\n")
    (out / "campaign.json").unlink()
    (out / "campaign.json").write_bytes(manifest)
    shard = out / "shards" / "shard-000000.parquet"
    reference = json.loads((out / "summary.json").read_text())
    raw = bytearray(shard.read_bytes())
    for position in (8, len(raw) // 2, len(raw) - 20):
        damaged = bytearray(raw)
        damaged[position] = 0xFF
        shard.write_bytes(bytes(damaged))
        code, stdout, err = _cli(capsys, *args, "--resume")
        assert code == 0, err
        assert json.loads(stdout)["risk_ratio"] == reference["risk_ratio"]
    shard.unlink()
    shard.mkdir()
    code, _, err = _cli(capsys, *args, "--resume")
    _answered(code, err)


def test_an_input_that_is_not_a_file_is_refused_unread(tmp_path, capsys):
    """A device such as /dev/zero would be read without end, a FIFO would wait for a writer."""
    os.mkfifo(tmp_path / "fifo.daa")
    for scenario in ("/dev/zero", tmp_path / "fifo.daa", tmp_path):
        code, _, err = _cli(capsys, "wellclear", scenario, "--config", "DO_365B_no_SUM")
        assert (code, err) == (2, f"error: scenario {str(scenario)!r} is neither bundled (H1, H1_SUM) nor a file\n")


def test_a_second_writer_is_locked_out(tmp_path, capsys):
    out = tmp_path / "c"
    out.mkdir()
    (out / ".lock").write_text(str(os.getppid()))  # a live process holds the folder
    code, _, err = _cli(capsys, "campaign", "straight-line-v1", "--n", "20", "--out", out, "--force")
    assert code == 2 and f"another losca process (pid {os.getppid()}) is writing to" in err
    for lock in ("999999999", "/dev/zero"):  # a dead process's, and a device that would be read without end: taken over
        (out / ".lock").unlink(missing_ok=True)
        if lock.startswith("/"):
            (out / ".lock").symlink_to(lock)
        else:
            (out / ".lock").write_text(lock)
        assert _cli(capsys, "campaign", "straight-line-v1", "--n", "20", "--out", out, "--force", "--json")[0] == 0
        assert not (out / ".lock").is_symlink() and not (out / ".lock").exists()


def test_dask_addresses_are_answered_before_anything_is_written(tmp_path, capsys, monkeypatch):
    import losca.evaluation.campaign as campaign

    out = tmp_path / "c"
    code, _, err = _cli(capsys, "campaign", "straight-line-v1", "--n", "20", "--dask", "nonsense", "--out", out)
    assert code == 2 and "--dask must be 'local' or a scheduler address" in err and not out.exists()
    monkeypatch.setattr(campaign, "DASK_TIMEOUT_S", 1.0)
    code, _, err = _cli(capsys, "campaign", "straight-line-v1", "--n", "20", "--dask", "tcp://127.0.0.1:1", "--out", out)
    assert code == 2 and "cannot reach the Dask scheduler at tcp://127.0.0.1:1" in err and not out.exists()


def test_numbers_at_the_edges():
    assert math.isnan(wrap_angle(math.nan))
    from losca.flight.laws import make_law

    choice = make_law("adaptive")
    command, params, memory = choice.law.command, tuple(choice.row()), tuple(choice.law.memory.values())
    for stamp in (0.0, 5e-324, 1e-300, math.inf, math.inf):
        omega, memory = command(1.0, 0.3, 23.0, 0.5, stamp, 1.0, 1.0, params, memory)
        assert math.isfinite(omega) and math.isfinite(memory[4])  # the filtered bearing rate stays finite


def test_memory_is_estimated_before_recording(capsys, tmp_path):
    text = _builtin_files()["paper-scenario-1-v1"].read_text().replace("horizon = 300.0", "horizon = 90000.0").replace("control_rate = 100.0", "control_rate = 1000.0")
    file = tmp_path / "long.toml"
    file.write_text(text.replace("time = 33.0", "time = 33.0"))
    code, _, err = _cli(capsys, "run", file, "--out", tmp_path / "o")
    assert code == 2 and "GiB (limit 2 GiB)" in err and not (tmp_path / "o").exists()


def _without(tmp_path, *packages) -> dict:
    """An environment in which importing any of ``packages`` fails, as where the extra is not installed."""
    blocker = tmp_path / "block"
    blocker.mkdir()
    (blocker / "sitecustomize.py").write_text(
        "import sys\n"
        "class Block:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        f"        if name.split('.')[0] in {packages!r}:\n"
        "            raise ImportError(name)\n"
        "sys.meta_path.insert(0, Block())\n"
    )
    return {**os.environ, "PYTHONPATH": os.pathsep.join([str(blocker), os.environ.get("PYTHONPATH", "")])}


def test_import_stays_light_and_core_install_flies_without_the_extras(tmp_path):
    probe = "import sys, losca; print(sorted(m for m in ('scipy.optimize', 'numba', 'pyarrow', 'matplotlib') if m in sys.modules))"
    loaded = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True).stdout.strip()
    assert loaded == "[]"
    env = _without(tmp_path, "pyarrow", "matplotlib", "plotly", "dask", "distributed", "jsbsim")
    refused = {"r": "plots", "p": "parquet", "c": "parquet"}
    run, certify, *answers = losca_cli_in_a_new_process(
        ["run", "paper-scenario-1-v1", "--obstacle-speed", "18", "--out", "o", "--json"],
        ["certify", "--json"],
        ["reproduce", "--out", "r"],
        ["run", "paper-scenario-1-v1", "--format", "parquet", "--out", "p"],
        ["campaign", "straight-line-v1", "--n", "10", "--out", "c"],
        env=env, cwd=tmp_path,
    )  # fmt: skip
    assert run.returncode == 0 and certify.returncode == 0, run.stderr + certify.stderr
    for proc, (out, extra) in zip(answers, refused.items()):
        assert proc.returncode == 2 and f"pip install 'losca[{extra}]'" in proc.stderr, proc.stderr
        assert not (tmp_path / out).exists()


def test_commands_that_draw_figures_need_no_matplotlib_without_them(tmp_path):
    drawn, *refused, compared = losca_cli_in_a_new_process(
        ["campaign", "straight-line-v1", "--n", "30", "--seed", "2", "--out", "c", "--no-figures", "--json"],
        ["campaign", "straight-line-v1", "--n", "30", "--out", "r"],
        ["compare", "straight-line-v1", "--laws", "paper", "--n", "30", "--out", "k"],
        ["envelope", "--headings", "4", "--out", "e"],
        ["sixdof", "paper-scenario-1-v1", "--out", "s"],
        ["compare", "straight-line-v1", "--laws", "paper", "--n", "30", "--out", "k", "--no-figures"],
        env=_without(tmp_path, "matplotlib"), cwd=tmp_path,
    )  # fmt: skip
    assert drawn.returncode == 0, drawn.stderr
    assert sorted(p.name for p in (tmp_path / "c").iterdir()) == ["campaign.json", "shards", "summary.json", "tables.md"]
    assert json.loads(drawn.stdout) == json.loads((tmp_path / "c" / "summary.json").read_text())
    for proc in refused:
        assert proc.returncode == 2 and "pip install 'losca[plots]'" in proc.stderr and "--no-figures" in proc.stderr, proc.stderr
    assert not any((tmp_path / out).exists() for out in ("r", "e", "s"))
    assert compared.returncode == 0, compared.stderr
    assert sorted(p.name for p in (tmp_path / "k").iterdir()) == ["compare.json", "compare.md"]
    assert "wrote k/compare.json, k/compare.md" in compared.stdout.replace("\n", "")


def test_an_environment_that_matplotlib_or_numba_refuses_is_one_line(tmp_path):
    """A backend matplotlib does not know in MPLBACKEND made its import raise; with NUMBA_DISABLE_JIT the
    laws were refused as "not a numba.njit function". Both in a new process, where each is read."""
    drawn, flown = losca_cli_in_a_new_process(
        ["reproduce", "--out", "r"],
        ["campaign", "straight-line-v1", "--n", "10", "--out", "c", "--no-figures"],
        env={**os.environ, "MPLBACKEND": "nonsense", "NUMBA_DISABLE_JIT": "1"}, cwd=tmp_path,
    )  # fmt: skip
    message = "error: figures: matplotlib refuses MPLBACKEND='nonsense'; unset it (losca draws with Agg)\n"
    assert (drawn.returncode, drawn.stderr) == (2, message)
    message = "error: numba's compiler is off (NUMBA_DISABLE_JIT is set): losca's laws fly only compiled; unset NUMBA_DISABLE_JIT\n"
    assert (flown.returncode, flown.stderr) == (2, message)
    assert not (tmp_path / "r").exists() and not (tmp_path / "c").exists()


def test_help_shows_units_choices_and_the_version(capsys):
    code, out, _ = _cli(capsys, "run", "--help")
    assert code == 0 and "[m/s]" in out and "ideal|camera-good|camera-poor" in out and "csv|parquet" in out
    from losca import __version__

    assert _cli(capsys, "--version") == (0, f"losca {__version__}\n", "")


def test_every_command_takes_json(capsys):
    import typer.main

    from losca.cli import app

    command = typer.main.get_command(app)
    for name, sub in command.commands.items():
        assert "--json" in {opt for p in sub.params for opt in p.opts}, name


def _api_calls():
    """(name of the argument, a call of the Python API with one argument wrong) for every public entry."""
    from losca import fly, load_scenario, lower_scenario, make_law, register_law, sensor_profile, simulate
    from losca.evaluation.campaign import plan_campaign, run_campaign
    from losca.evaluation.compare import compare_laws
    from losca.evaluation.encounters import draw_encounters, load_campaign_spec, lower
    from losca.evaluation.hindsight import hindsight_bound
    from losca.evaluation.tuning import tune
    from losca.mitll import load_model, sample_tracks
    from losca.mitll.sampling import write_tracks
    from losca.mitll.tracks import sample_initial
    from losca.report.reproduce import reproduce
    from losca.seeds import generator
    from losca.sixdof import eta_loop_margins, fly_sixdof, steady_turn_error
    from losca.theory.certificate import certify
    from losca.theory.envelope import empirical_speed_limit, empirical_worst_case
    from losca.wellclear import load_configuration
    from losca.wellclear import load_scenario as load_daa

    spec, scenario = load_campaign_spec("straight-line-v1"), load_scenario("paper-scenario-1-v1")
    paper, fwse = make_law("paper"), load_model("fwse")
    flown = simulate(scenario, obstacle_speed=18.0)
    for bad in NASTY:
        yield "out_dir", lambda: flown.write(bad)
        yield "fmt", lambda: flown.write("written", bad)
        yield "law", lambda: lower_scenario(scenario).with_law(bad)
        yield "n", lambda: write_tracks(fwse, bad, 1, 10, Path("tracks"))
        yield "scenario", lambda: load_scenario(bad)
        yield "spec", lambda: load_campaign_spec(bad)
        yield "law", lambda: simulate(scenario, law=bad)
        yield "sensor", lambda: simulate(scenario, sensor=bad)
        yield "law", lambda: make_law(bad)
        yield "register_law", lambda: register_law(bad)
        yield "threads", lambda: fly(lower_scenario(scenario), bad)
        yield "n", lambda: plan_campaign(spec, bad, 1)
        yield "seed", lambda: plan_campaign(spec, 10, bad)
        yield "seed", lambda: generator(bad, 0)
        yield "n", lambda: draw_encounters(spec, generator(1, 0), 0, bad)
        yield "n", lambda: compare_laws(spec, [paper], None, bad, 1)
        yield "seed", lambda: compare_laws(spec, [paper], None, 10, bad)
        yield "laws", lambda: compare_laws(spec, bad, None, 10, 1)
        yield "spec", lambda: compare_laws(bad, [paper], None, 10, 1)
        yield "sensor", lambda: hindsight_bound(spec, bad, 10, 1)
        yield "n", lambda: hindsight_bound(spec, None, bad, 1)
        yield "radii", lambda: empirical_worst_case(bad, [10.0], 4)
        yield "headings", lambda: empirical_worst_case([1155.0], [10.0], bad)
        yield "radius", lambda: empirical_speed_limit(bad, headings=4)
        yield "inputs", lambda: certify(bad)
        yield "configuration", lambda: load_configuration(bad)
        yield "scenario", lambda: load_daa(bad)
        yield "model", lambda: load_model(bad)
        yield "model", lambda: sample_tracks(bad, 2, 10, generator(1, 0))
        yield "rng", lambda: sample_tracks(fwse, 2, 10, bad)
        yield "prior", lambda: sample_tracks(fwse, 2, 10, generator(1, 0), prior=bad)
        yield "out", lambda: run_campaign(plan_campaign(spec, 10, 1), bad)
        yield "durations", lambda: hindsight_bound(spec, None, 10, 1, durations=bad)
        yield "box", lambda: tune("biased", bad, ["straight-line-v1"], [], 10, 2, 1)
        yield "design", lambda: tune("biased", {"beta": (0.2, 1.2)}, bad, [], 10, 2, 1)
        yield "batch", lambda: fly_sixdof(bad)
        yield "spec", lambda: plan_campaign(bad, 10, 1)
        yield "speed", lambda: steady_turn_error(speed=bad)
        yield "k", lambda: eta_loop_margins(bad, [0.1, 1.0], [1.0, 0.5])
        yield "n", lambda: sample_initial(fwse, bad, generator(1, 0))
        yield "prior", lambda: sample_initial(fwse, 2, generator(1, 0), prior=bad)
        yield "avoidance", lambda: simulate(scenario, avoidance=bad)
        yield "avoidance", lambda: lower(spec, draw_encounters(spec, generator(1, 0), 0, 2), bad)
        yield "record", lambda: fly(lower_scenario(scenario), record=bad)
        yield "replace", lambda: register_law(paper.law, replace=bad)
        yield "resume", lambda: run_campaign(plan_campaign(spec, 10, 1), "resumed", resume=bad)
        yield "horizon_cap", lambda: reproduce(Path("reproduced"), horizon_cap=bad)
    yield "scenario", lambda: simulate(None)
    yield "batch", lambda: fly(None)

    yield "sensor", lambda: sensor_profile([])


def test_the_python_api_answers_wrong_arguments_with_the_argument_named(tmp_path, monkeypatch):
    """Where a call's argument has the wrong type or value, the API raises a LoscaError that names it (a
    traceback from deep inside, an AttributeError on a float, is not an answer); NASTY values that are
    valid for an argument (0 as a seed, True as nothing) pass or are refused as the argument's own rule says."""
    from losca.errors import LoscaError

    monkeypatch.chdir(tmp_path)  # "text" is a folder name run_campaign may write to
    refused = 0
    for name, call in _api_calls():
        try:
            call()
        except LoscaError as exc:
            refused += 1
            assert name in str(exc) or "unknown" in str(exc), (name, str(exc))
            assert "\n" not in str(exc)
    assert refused >= 581


def test_a_file_with_a_byte_order_mark_reads_as_without(tmp_path):
    """Some editors start a UTF-8 file with a byte-order mark; scenario and campaign files, DAIDALUS
    configurations and scenarios read the same with one as without."""
    from losca import load_scenario
    from losca.evaluation.encounters import load_campaign_spec
    from losca.wellclear import load_configuration
    from losca.wellclear import load_scenario as load_daa

    def marked(original: Path) -> Path:
        path = tmp_path / original.name
        path.write_bytes(b"\xef\xbb\xbf" + original.read_bytes())
        return path

    scenario = _builtin_files("builtin")["paper-scenario-1-v1"]
    assert load_scenario(marked(scenario)) == load_scenario(scenario)
    spec = _builtin_files("campaigns")["straight-line-v1"]
    assert load_campaign_spec(marked(spec)) == load_campaign_spec(spec)
    data = Path(__file__).resolve().parents[1] / "src" / "losca" / "wellclear" / "data"
    conf, daa = data / "DO_365B_no_SUM.conf", data / "H1.daa"
    assert load_configuration(marked(conf)) == load_configuration(conf)
    assert load_daa(marked(daa)) == load_daa(daa)


def test_report_of_a_path_that_is_not_a_folder_says_so(tmp_path, capsys):
    file = tmp_path / "taken"
    file.write_text("x")
    code, _, err = _cli(capsys, "report", file)
    _answered(code, err)
    assert code == 2 and f"{file} is not a folder; give the --out folder of losca reproduce, campaign or compare" in err
    assert file.read_text() == "x"


def test_a_scenario_may_be_named_by_its_id():
    from losca import load_scenario, simulate

    assert simulate("paper-scenario-1-v1", obstacle_speed=18.0).min_distance == simulate(
        load_scenario("paper-scenario-1-v1"), obstacle_speed=18.0
    ).min_distance


@pytest.mark.parametrize(
    "name, wrong",
    [("x0", np.zeros((1, 3))), ("params", np.zeros((1, 0))), ("seeds", np.zeros(2, np.uint64)), ("n_steps", -1),
     ("track", np.zeros((1, 4))), ("intruders", np.zeros((1, 2, 2)))],
)  # fmt: skip
def test_a_batch_the_kernel_would_read_out_of_bounds_is_refused(name, wrong):
    """The kernel checks nothing; fly refuses a hand-made batch whose arrays do not fit their layouts."""
    from losca import fly, lower_scenario
    from losca.errors import ParameterError

    with pytest.raises(ParameterError, match=rf"batch\.{name} must"):
        fly(replace(lower_scenario("paper-scenario-1-v1"), **{name: wrong}))



@pytest.mark.parametrize(
    "group, column, value, message",
    [("x0", "y_o", np.nan, r"batch\.x0\[0\] \(y_o\) must be finite \(got nan\)"),
     ("x0", "psi_r", np.inf, r"batch\.x0\[0\] \(psi_r\) must be finite \(got inf\)"),
     ("uav", "speed", np.nan, r"batch\.uav\[0\] \(speed\) must be a number, not NaN \(got nan\)"),
     ("obstacle", "speed", np.nan, r"batch\.obstacle\[0\] \(speed\) must be a number, not NaN"),
     ("switch", "t_on", np.nan, r"batch\.switch\[0\] \(t_on\) must be a number, not NaN"),
     ("sensor", "acquire_range", np.nan, r"batch\.sensor\[0\] \(acquire_range\) must be a number, not NaN"),
     ("sensor", "latency", -0.05, r"batch\.sensor\[0\] \(latency\) must be >= 0 s \(got -0.05\)"),
     ("params", "k", np.nan, r"batch\.params\[0\] \(k\) must be a number, not NaN")],
)  # fmt: skip
def test_a_batch_with_a_nan_or_an_impossible_value_is_refused(group, column, value, message):
    """A NaN in a hand-made batch flew to a minimum distance that looked safe (1590 m for a NaN heading
    against 226 m) or to NaN with no NMAC; the only NaN a lowered batch holds pads its schedules and intruders."""
    from losca import fly, lower_scenario
    from losca.core.engine import OBSTACLE, STATE, UAV
    from losca.core.sensors import SENSOR
    from losca.core.switching import SWITCH
    from losca.errors import ParameterError

    batch = lower_scenario("paper-scenario-1-v1", obstacle_speed=18.0, sensor="camera-good")
    layouts = {"x0": STATE, "uav": UAV, "obstacle": OBSTACLE, "switch": SWITCH, "sensor": SENSOR}
    rows = getattr(batch, group).copy()
    rows[0, getattr(layouts[group], column) if group in layouts else list(batch.law.law.params).index(column)] = value
    with pytest.raises(ParameterError, match=message):
        fly(replace(batch, **{group: rows}))

@pytest.mark.parametrize(
    "args, message",
    [
        (["certify", "--cd", "nan"], "--cd must be a finite number in [1e-09, 10] (got 'nan')"),
        (["run", "paper-scenario-1-v1", "--obstacle-speed", "NaN"], "--obstacle-speed must be a finite number in [0, 1000] (got 'NaN')"),
        (["campaign", "straight-line-v1", "--n", "3", "--max-risk-ratio=nan"], "--max-risk-ratio must be a finite number >= 0 (got 'nan')"),
        (["certify", "--cd", "20"], "--cd must be less than or equal to 10 (got '20')"),
        (["reproduce", "--horizon-cap", "10"], "horizon_cap must be a number in [33, 100000] s (got 10.0)"),
    ],
)
def test_a_nan_option_is_named_as_not_a_number(tmp_path, capsys, monkeypatch, args, message):
    """A NaN fails every range check; the line says what is wrong with it, not that it exceeds the upper bound."""
    monkeypatch.chdir(tmp_path)
    code, _, err = _cli(capsys, *args)
    assert code == 2 and err == f"error: {message}\n"
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize(
    "args, message",
    [
        (["campaign"], "SPEC is required (see `losca campaign --help`)"),
        (["tune", "biased", "--param", "beta=0:1"], "--design is required (see `losca tune --help`)"),
        (["run", "paper-scenario-1-v1", "--sensor", "lidar"], "--sensor must be one of 'ideal', 'camera-good', 'camera-poor' (got 'lidar')"),
    ],
)
def test_a_missing_or_unknown_value_is_one_line_that_says_what_to_give(tmp_path, capsys, monkeypatch, args, message):
    monkeypatch.chdir(tmp_path)
    code, _, err = _cli(capsys, *args)
    assert code == 2 and err == f"error: {message}\n"
    assert not any(tmp_path.iterdir())


def test_results_show_their_headline_in_a_short_repr(tmp_path):
    """What a notebook shows for a result: its names and headline figures, each array as its shape (a
    campaign's result had a repr of 50,000 characters, a batch's 52,000, a run's 2,600 of arrays)."""
    from losca import load_scenario, make_law, simulate
    from losca.evaluation.campaign import plan_campaign, run_campaign
    from losca.evaluation.compare import compare_laws
    from losca.evaluation.encounters import draw_encounters, load_campaign_spec, lower
    from losca.flight.engine import fly
    from losca.seeds import generator

    spec = load_campaign_spec("straight-line-v1")
    run = simulate(load_scenario("paper-scenario-1-v1"), obstacle_speed=18.0)
    campaign = run_campaign(plan_campaign(spec, 40, 1), tmp_path / "c")
    batch = lower(spec, draw_encounters(spec, generator(1, 0), 0, 30), True, make_law("biased", beta=0.5))
    shown = {
        "run": (run, f"min_distance={run.min_distance!r}", "data={22 arrays of shape (30001,)}"),
        "campaign": (campaign, "CampaignPlan(spec=CampaignSpec(id='straight-line-v1', ...), n=40, seed=1)",
                     f"'risk_ratio': {campaign.summary['risk_ratio']!r}, 'risk_ratio_ci': {campaign.summary['risk_ratio_ci']!r}"),
        "compare": (compare_laws(spec, [make_law("paper")], None, 20, 1)[0], "LawResult(law='paper', full_info=False, summary={'encounters': 20,"),
        "batch": (batch, "Batch(law=LawChoice(law='biased', params={'k': 1.1, 'beta': 0.5,", "x0=array(shape=(30, 9), dtype=float64)"),
        "flown": (fly(batch), "Flown(summaries=array(shape=(30, 13), dtype=float64)", "records=None"),
    }  # fmt: skip
    for name, (result, *parts) in shown.items():
        text = repr(result)
        assert len(text) < 700, (name, len(text))
        for part in parts:
            assert part in text, (name, part, text)
