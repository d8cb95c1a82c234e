"""Encounter model, batch engine, campaign determinism, resume and shard integrity."""

import json
import os
import re
import signal
import subprocess
import sys
import time
import tomllib

import numpy as np
import pytest

from losca import LoscaError, ScenarioError
from losca.core.engine import RECORD_COLUMNS, RUN, SUMMARY
from losca.evaluation.campaign import plan_campaign, read_shard, report_markdown, run_campaign, shard_path, write_shard
from losca.evaluation.encounters import builtin_campaign_ids, campaign_from_dict, draw_encounters, load_campaign_spec, lower
from losca.flight.engine import run_batch
from losca.flight.lowering import lower_scenario
from losca.flight.sim import fly_single
from losca.provenance import platform_line, platform_record
from losca.scenarios import _builtin_files
from tests.conftest import losca_cli, run


def _spec_dict(name="straight-line-v1", **changes):
    data = tomllib.loads(_builtin_files("campaigns")[name].read_text())
    for dotted, value in changes.items():
        node = data
        *parents, leaf = dotted.split(".")
        for key in parents:
            node = node[key]
        node[leaf] = value
    return data


def _small(name="straight-line-v1", **changes):
    return campaign_from_dict(_spec_dict(name, shard_size=300, id="small-v1", **changes))


def test_builtin_specs_load():
    assert builtin_campaign_ids() == [
        "crossing-v1", "fast-traffic-design-v1", "manoeuvring-v1", "mitll-fwme-v1", "mitll-fwse-v1", "mitll-rotorcraft-v1", "mitll-uncor-v1", "multi-intruder-design-v1",
        "multi-intruder-v1", "near-miss-v1",
        "pursuer-v1", "straight-line-v1",
    ]
    for sid in builtin_campaign_ids():
        assert load_campaign_spec(sid).id == sid


def test_straight_line_encounters_collide_at_120s_without_avoidance():
    spec = load_campaign_spec("straight-line-v1")
    draws = draw_encounters(spec, np.random.default_rng(3), 0, 40)
    result = run_batch(lower(spec, draws, avoidance=False))
    moving = draws.obstacle_speed > 0.5
    assert np.all(result.min_distance[moving] < 1e-6)
    np.testing.assert_allclose(result.time_of_min_distance[moving], 120.0, atol=1e-6)


def test_drawn_miss_distance_is_realised_without_avoidance():
    spec = campaign_from_dict(
        _spec_dict(**{"encounter.miss_distance": {"kind": "uniform", "low": -300.0, "high": 300.0}, "simulation.early_stop": False})
    )
    draws = draw_encounters(spec, np.random.default_rng(4), 0, 40)
    result = run_batch(lower(spec, draws, avoidance=False))
    fast = draws.obstacle_speed > 2.0
    np.testing.assert_allclose(result.min_distance[fast], np.abs(draws.miss_distance[fast]), atol=1e-6)


def test_single_run_equals_batch_row():
    for name in builtin_campaign_ids():
        spec = load_campaign_spec(name)
        draws = draw_encounters(spec, np.random.default_rng(11), 0, 6)
        for avoidance in (True, False):
            batch = lower(spec, draws, avoidance)
            rows = run_batch(batch)
            for j in range(6):
                data, summary = fly_single(batch, j)
                assert abs(summary[SUMMARY.min_distance] - rows.min_distance[j]) <= 1e-9
                assert summary[SUMMARY.steps] == rows.steps[j]
                assert data["d"].min() >= rows.min_distance[j] - 1e-9


def test_early_stop_keeps_every_nmac_verdict():
    """Early stop (past the nominal CPA, range opening beyond the release range) may miss a later,
    wider approach of the latched law, never an NMAC on this sample of 2000 encounters."""
    spec = load_campaign_spec("straight-line-v1")
    full_spec = campaign_from_dict(_spec_dict(**{"simulation.early_stop": False}))
    draws = draw_encounters(spec, np.random.default_rng(8), 0, 2000)
    for avoidance in (True, False):
        rows = run_batch(lower(spec, draws, avoidance))
        full = run_batch(lower(full_spec, draws, avoidance))
        assert np.all(rows.duration <= full.duration) and rows.duration.mean() < 0.8 * full.duration.mean()
        assert np.all(rows.min_distance >= full.min_distance - 1e-9)
        np.testing.assert_array_equal(rows.min_distance < 50.0, full.min_distance < 50.0)


def _read_all(out, plan):
    return [read_shard(shard_path(out, i), plan.fingerprint, i, c) for i, _, c in plan.shards]


def _same_shards(a, b):
    for x, y in zip(a, b):
        assert x.keys() == y.keys()
        for k in x:
            assert x[k].tobytes() == y[k].tobytes(), k


@pytest.mark.parametrize("name", ["straight-line-v1", "mitll-fwse-v1"])
def test_one_worker_equals_two(tmp_path, name):
    plan = plan_campaign(_small(name), 700, 5)
    r1 = run_campaign(plan, tmp_path / "w1", workers=1)
    run_campaign(plan, tmp_path / "w2", workers=2)
    assert (tmp_path / "w1" / "summary.json").read_bytes() == (tmp_path / "w2" / "summary.json").read_bytes()
    _same_shards(_read_all(tmp_path / "w1", plan), _read_all(tmp_path / "w2", plan))
    assert r1.summary["encounters"] == 700 and r1.computed_shards == 3


def test_a_dask_cluster_equals_local(tmp_path):
    """Both kinds of spec through one two-process cluster's scheduler address, as on a remote cluster
    (README's ``campaign ... --resume --dask local`` line runs the ``local`` path, which starts its own)."""
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        for name in ("straight-line-v1", "mitll-fwse-v1"):
            plan = plan_campaign(_small(name), 700, 5)
            run_campaign(plan, tmp_path / name / "local", workers=1)
            run_campaign(plan, tmp_path / name / "dask", dask=cluster.scheduler_address)
            local, dask = tmp_path / name / "local", tmp_path / name / "dask"
            assert (local / "summary.json").read_bytes() == (dask / "summary.json").read_bytes(), name
            _same_shards(_read_all(local, plan), _read_all(dask, plan))


SCRIPT = """
from losca.evaluation.campaign import plan_campaign, run_campaign
from losca.evaluation.encounters import load_campaign_spec

run_campaign(plan_campaign(load_campaign_spec("straight-line-v1"), 20, 1), "c", dask="local", workers=2)
"""


def test_a_script_that_starts_a_local_cluster_unguarded_is_told_the_fix(tmp_path):
    """A script run again as ``__mp_main__`` (what a new worker process does as it starts) is refused before
    it starts a cluster of its own; run as ``__main__`` it is not."""
    from losca.evaluation import campaign

    pytest.importorskip("dask.distributed")
    script = "from losca.evaluation.campaign import _dask_client\n_dask_client('local', 2)\n"
    with pytest.raises(LoscaError, match=r"a starting Dask worker is running its parent's script again: call run_campaign"):
        exec(compile(script, "script.py", "exec"), {"__name__": "__mp_main__"})
    found = {}
    exec(compile("found['worker'] = _starting_as_a_worker()", "script.py", "exec"),
         {"__name__": "__main__", "found": found, "_starting_as_a_worker": campaign._starting_as_a_worker})  # fmt: skip
    assert found == {"worker": False}


@pytest.mark.slow
def test_an_unguarded_script_with_a_local_cluster_ends_with_the_fix(tmp_path):
    """The whole story: the script's workers refuse to start a cluster each, and the script itself is told
    why its cluster did not start (it had ended in 477 lines of Dask's and multiprocessing's tracebacks)."""
    pytest.importorskip("dask.distributed")
    (tmp_path / "script.py").write_text(SCRIPT)
    proc = subprocess.run([sys.executable, "script.py"], capture_output=True, text=True, cwd=tmp_path, timeout=120)
    last = proc.stderr.strip().splitlines()[-1]
    assert proc.returncode == 1 and last.startswith("losca.errors.LoscaError: the local Dask cluster did not start (")
    assert 'from a script, call run_campaign(dask="local") under `if __name__ == "__main__":`' in last
    assert proc.stderr.count("LoscaError: a starting Dask worker is running its parent's script again") == 2
    assert not (tmp_path / "c").exists()


def test_the_local_clusters_workers_freeze_their_collector_at_exit_and_keep_quiet_on_cancels(monkeypatch):
    """``--dask local`` has each worker register ``gc.freeze`` to run when its process exits (the cluster's
    close then does not wait on the workers' teardown) and drop the warning of a shard that an interrupt
    cancels (it came before the command's one line); a cluster at an address is left as it is."""
    import atexit
    import gc
    import logging

    from losca.evaluation import campaign

    registered, ran = [], []
    monkeypatch.setattr(atexit, "register", registered.append)
    state_machine = logging.getLogger("distributed.worker.state_machine")
    monkeypatch.setattr(state_machine, "filters", [])
    campaign._prepare_local_worker()
    assert registered == [gc.freeze]
    message = "Async instruction for <Task cancelled name=\"execute('losca-1afca0e78042-0')\"> ended with CancelledError"
    for text, shown in ((message, False), ("Compute Failed", True)):
        record = logging.LogRecord(state_machine.name, logging.WARNING, __file__, 1, text, None, None)
        assert bool(state_machine.filter(record)) == shown

    class Client:
        def __init__(self, cluster, timeout=None):
            self.cluster = cluster

        def run(self, function):
            ran.append(function)

    distributed = pytest.importorskip("dask.distributed")
    monkeypatch.setattr(distributed, "Client", Client)
    monkeypatch.setattr(distributed, "LocalCluster", lambda **options: options)
    client, cluster = campaign._dask_client("local", 3)
    assert ran == [campaign._prepare_local_worker] and cluster["n_workers"] == 3 and client.cluster is cluster
    client, cluster = campaign._dask_client("tcp://127.0.0.1:8786", 1)
    assert ran == [campaign._prepare_local_worker] and cluster is None


def _inside_a_data_page(path) -> int:
    """A byte offset in the middle of the shard's largest column chunk (its encoded values, not a header)."""
    import pyarrow.parquet as pq

    group = pq.ParquetFile(path).metadata.row_group(0)
    chunk = max((group.column(k) for k in range(group.num_columns)), key=lambda c: c.total_compressed_size)
    return chunk.data_page_offset + chunk.total_compressed_size // 2


@pytest.mark.parametrize("name", ["straight-line-v1", "mitll-fwse-v1"])
def test_corrupted_and_truncated_shards_are_recomputed(tmp_path, name):
    plan = plan_campaign(_small(name), 900, 2)
    out = tmp_path / "c"
    run_campaign(plan, out, workers=1)
    reference = (out / "summary.json").read_bytes()
    first, second = shard_path(out, 0), shard_path(out, 1)
    first.write_bytes(first.read_bytes()[:-100])  # truncated
    data = bytearray(second.read_bytes())
    data[_inside_a_data_page(second)] ^= 0xFF  # one flipped byte
    second.write_bytes(bytes(data))
    result = run_campaign(plan, out, workers=1, resume=True)
    assert result.recomputed_shards == 2 and result.reused_shards == 1
    assert (out / "summary.json").read_bytes() == reference


def test_the_summary_names_the_platform_that_flew_each_shard(tmp_path):
    """A shard records the platform of the process that flew it (a Dask worker's own); the summary and its
    tables (tables.md) list each distinct one with its shards and encounters, in the order of its first shard."""
    plan = plan_campaign(_small(), 700, 5)
    out = tmp_path / "c"
    run_campaign(plan, out, workers=1)
    here = platform_record()
    assert json.loads((out / "summary.json").read_text())["flown_on"] == [{**here, "shards": 3, "encounters": 700}]
    elsewhere = {**here, "numpy_simd": "X86_V3 X86_V4", "libc": "glibc 2.28"}
    write_shard(shard_path(out, 1), read_shard(shard_path(out, 1), plan.fingerprint, 1, 300), plan.fingerprint, 1, elsewhere)
    result = run_campaign(plan, out, workers=1, resume=True)
    assert result.reused_shards == 3 and result.computed_shards == 0
    assert result.summary["flown_on"] == [{**here, "shards": 2, "encounters": 400}, {**elsewhere, "shards": 1, "encounters": 300}]
    tables = report_markdown(result.summary)
    assert f"| 2 | 400 | {platform_line(here)} |" in tables and "(SIMD: X86_V3 X86_V4)" in tables and "glibc 2.28 |" in tables


def test_resume_refuses_another_campaign(tmp_path):
    out = tmp_path / "c"
    run_campaign(plan_campaign(_small(), 300, 1), out, workers=1)
    with pytest.raises(LoscaError, match="made by another campaign.*seed 1"):
        run_campaign(plan_campaign(_small(), 300, 2), out, workers=1, resume=True)
    with pytest.raises(LoscaError, match="already holds a campaign; pass --resume"):
        run_campaign(plan_campaign(_small(), 300, 1), out, workers=1)
    with pytest.raises(LoscaError, match="nothing to resume"):
        run_campaign(plan_campaign(_small(), 300, 1), tmp_path / "empty", workers=1, resume=True)


def test_resume_refuses_a_changed_model_file(tmp_path):
    from losca.mitll.model import BUILTIN_MODELS

    model = tmp_path / "model.txt"
    source = _builtin_files("campaigns")["mitll-fwse-v1"].parents[1].parent / "mitll" / "data" / BUILTIN_MODELS["fwse"]
    model.write_bytes(source.read_bytes())
    plan = plan_campaign(_small("mitll-fwse-v1", **{"encounter.model": str(model)}), 300, 1)
    out = tmp_path / "c"
    run_campaign(plan, out, workers=1)
    before = plan.fingerprint
    model.write_bytes(source.read_bytes() + b"\n")  # still a valid model, other bytes
    changed = plan_campaign(_small("mitll-fwse-v1", **{"encounter.model": str(model)}), 300, 1)
    assert changed.fingerprint != before
    with pytest.raises(LoscaError, match="made by another campaign"):
        run_campaign(changed, out, workers=1, resume=True)


def test_resume_refuses_shards_of_another_version(tmp_path, monkeypatch):
    from losca import __version__

    out = tmp_path / "c"
    plan = plan_campaign(_small(), 300, 1)
    run_campaign(plan, out, workers=1)
    manifest = json.loads((out / "campaign.json").read_text())
    assert manifest["losca"] == __version__ and manifest["manifest"]["losca"] == __version__
    assert manifest["manifest"]["format"] == "losca-shard-3"
    manifest["losca"] = "0.1.0"
    (out / "campaign.json").write_text(json.dumps(manifest))
    message = f"made by losca '0.1.0' (format 'losca-shard-3'), this is losca {__version__}"
    with pytest.raises(LoscaError, match=re.escape(message)):
        run_campaign(plan, out, workers=1, resume=True)
    import losca.evaluation.campaign as campaign_module

    monkeypatch.setattr(campaign_module, "__version__", "9.9.9")
    assert plan.fingerprint != manifest["fingerprint"]  # the version is part of the fingerprint


def test_kill_and_resume_equals_uninterrupted(tmp_path):
    spec_path = tmp_path / "small.toml"
    text = _builtin_files("campaigns")["straight-line-v1"].read_text()
    spec_path.write_text(text.replace('id = "straight-line-v1"', 'id = "small-v1"').replace("shard_size = 10000", "shard_size = 200"))
    args = ["campaign", str(spec_path), "--n", "2000", "--seed", "9", "--workers", "1", "--no-figures"]
    assert losca_cli(*args, "--out", tmp_path / "whole").returncode == 0
    killed = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-m", "losca", *args, "--out", str(killed)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while time.time() < deadline and len(list((killed / "shards").glob("*.parquet"))) < 2:
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    written = len(list((killed / "shards").glob("*.parquet")))
    assert 2 <= written < 10, "the run must be killed part-way"
    assert not (killed / "summary.json").exists()
    assert losca_cli(*args, "--out", killed, "--resume").returncode == 0
    assert (killed / "summary.json").read_bytes() == (tmp_path / "whole" / "summary.json").read_bytes()


def test_smoke_campaign_cli(tmp_path):
    proc = losca_cli("campaign", "straight-line-v1", "--n", "1000", "--seed", "3", "--out", "c", "--json", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    s = json.loads(proc.stdout)
    for key in ("encounters", "nmac_with", "nmac_without", "risk_ratio", "risk_ratio_ci", "induced_nmac"):
        assert key in s
    assert s["encounters"] == 1000
    assert s["nmac_without"] >= 950  # exact collision courses; only near-static obstacles can be missed
    assert 0.0 < s["risk_ratio"] < 0.2
    assert s["risk_ratio_ci"][0] <= s["risk_ratio"] <= s["risk_ratio_ci"][1]
    assert sum(r["encounters"] for r in s["by_obstacle_speed"]) == 1000
    for name in ("tables.md", "risk_ratio_by_speed.png", "min_distance_cdf.png", "campaign.json"):
        assert (tmp_path / "c" / name).exists()


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"encounter.obstacle_speed": {"kind": "uniform", "low": 5.0, "high": 1.0}}, "low <= high"),
        ({"encounter.time_to_cpa": {"kind": "constant", "value": 400.0}}, "time_to_cpa must stay within simulation.horizon"),
        ({"encounter.detection_range": {"kind": "uniform", "low": -5.0, "high": 1.0}}, "detection_range must be drawn from values"),
        ({"avoidance.params": {"k": 0.0}}, r"law paper.k must lie in \[1e-06, 100\]"),
        ({"avoidance.law": "magic"}, "unknown law 'magic'"),
        ({"avoidance.sensor": "radar"}, "unknown sensor profile 'radar'"),
        ({"avoidance.colour": "red"}, "avoidance.colour: unknown key"),
        ({"encounter.detection_range": {"kind": "uniform", "low": 500.0, "high": 2000.0, "extra": 1}}, r"^spec\.toml: encounter\.detection_range\.extra: unknown key"),
        ({"encounter.miss_distance": {"kind": "constant", "value": "a"}}, r"^spec\.toml: encounter\.miss_distance\.value must be a valid number"),
        ({"simulation.control_rate": float("nan")}, "simulation.control_rate must be a finite number"),
        ({"shard_size": 0}, "shard_size must be greater than or equal to 1"),
    ],
)
def test_spec_validation(changes, match):
    with pytest.raises(ScenarioError, match=match):
        campaign_from_dict(_spec_dict(**changes), "spec.toml")


def test_cli_campaign_bad_input(tmp_path):
    proc = losca_cli("campaign", "straight-line-v1", "--n", "0", cwd=tmp_path)
    assert proc.returncode == 2 and "--n must be greater than or equal to 1 (got '0')" in proc.stderr
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("name", ["straight-line-v1", "manoeuvring-v1", "crossing-v1", "mitll-fwse-v1", "multi-intruder-v1"])
def test_coasting_equals_stepping(name):
    """Covering quiet stretches by one exact hold changes nothing but rounding (a tracked intruder's
    straight segments, several intruders and an obstacle's constant turns included), and every NMAC and
    well-clear verdict stays, the first NMAC intruder too."""
    _coasting_matches_stepping(load_campaign_spec(name))


@pytest.mark.parametrize("name", ["straight-line-v1", "manoeuvring-v1"])
def test_coasting_on_a_circle_equals_stepping(name):
    """The same with the UAV's task a constant turn (a circular nominal path), against a straight and a
    turning obstacle: a UAV that turns coasts until its switch first turns on."""
    data = load_campaign_spec(name).model_dump(mode="json")
    data["uav"]["task"]["turn_rate"] = 0.02
    _coasting_matches_stepping(campaign_from_dict(data))


def _coasting_matches_stepping(spec):
    draws = draw_encounters(spec, np.random.default_rng(21), 0, 300)
    for avoidance in (True, False):
        coasting = lower(spec, draws, avoidance)
        stepping = lower(spec, draws, avoidance)
        stepping.run[:, RUN.coast] = 0.0
        a, b = run_batch(coasting), run_batch(stepping)
        np.testing.assert_allclose(a.min_distance, b.min_distance, rtol=1e-9, atol=1e-6)
        np.testing.assert_allclose(a.time_of_min_distance, b.time_of_min_distance, rtol=0, atol=1e-6)
        np.testing.assert_allclose(a.vertical_separation, b.vertical_separation, rtol=1e-9, atol=1e-6)
        np.testing.assert_array_equal(a.steps, b.steps)
        np.testing.assert_array_equal(a.first_detection, b.first_detection)
        np.testing.assert_allclose(a.max_deviation, b.max_deviation, rtol=1e-9, atol=1e-6)
        np.testing.assert_array_equal(a.nmac, b.nmac)
        np.testing.assert_array_equal(a.lowc, b.lowc)
        np.testing.assert_array_equal(a.first_nmac_intruder, b.first_nmac_intruder)
        np.testing.assert_allclose(a.min_distance_each, b.min_distance_each, rtol=1e-9, atol=1e-6)
        assert np.array_equal(a.min_distance < 50, b.min_distance < 50)
        np.testing.assert_array_equal(b.holds, b.steps)
        assert a.holds.sum() < b.holds.sum()


def test_coasting_records_every_row(scenario1):
    coasting = lower_scenario(scenario1, obstacle_speed=18.0)
    stepping = lower_scenario(scenario1, obstacle_speed=18.0)
    stepping.run[:, RUN.coast] = 0.0
    a, b = run(coasting), run(stepping)
    for name in RECORD_COLUMNS:
        np.testing.assert_allclose(a.data[name], b.data[name], rtol=1e-9, atol=1e-7, err_msg=name)


def test_coasting_records_every_row_of_a_turning_obstacle():
    """The rows of a stretch coasted against an obstacle's turns are those of step-by-step flight."""
    from losca.flight.engine import fly

    spec = load_campaign_spec("manoeuvring-v1")
    coasting = lower(spec, draw_encounters(spec, np.random.default_rng(3), 0, 4), False)
    stepping = lower(spec, draw_encounters(spec, np.random.default_rng(3), 0, 4), False)
    stepping.run[:, RUN.coast] = 0.0
    a, b = fly(coasting, record=True), fly(stepping, record=True)
    assert a.summaries[:, SUMMARY.holds].sum() < 0.05 * b.summaries[:, SUMMARY.holds].sum()
    for j in range(4):
        ours, theirs = a.series(j), b.series(j)
        for name in RECORD_COLUMNS:
            np.testing.assert_allclose(ours[name], theirs[name], rtol=1e-9, atol=1e-7, err_msg=name)
