import contextlib
import io
import json
import os
import subprocess
import sys

import pytest
from hypothesis import settings

from losca import load_scenario


def _one_core_per_worker() -> None:
    """Each pytest-xdist worker on a core of its own, with ``NUMBA_NUM_THREADS`` still every core (tests
    fly two threads where they ask for them): what a test starts (threads, forked figure workers, Dask
    workers, new interpreters) then shares that core instead of taking turns with the other workers'
    tests (docs/performance.md, "The test suite, later on 2026-12-25"). ``reproduce`` then sees one core and draws in its own
    process; tests/test_cli.py draws on forked workers."""
    worker = os.environ.get("PYTEST_XDIST_WORKER")
    if worker is None or not hasattr(os, "sched_setaffinity"):
        return
    cores = sorted(os.sched_getaffinity(0))
    if len(cores) > 1:
        os.environ.setdefault("NUMBA_NUM_THREADS", str(len(cores)))
        os.sched_setaffinity(0, {cores[int(worker.removeprefix("gw")) % len(cores)]})


_one_core_per_worker()
settings.register_profile("losca", deadline=None)
settings.load_profile("losca")
"""Property tests have no per-example deadline: the first example of a kernel compiles it (seconds on a
cold numba cache)."""


@pytest.fixture(autouse=True)
def flown_as_in_a_new_process(monkeypatch):
    """Each test starts with no encounter-steps flown and numba's cache not yet asked, as a command in a new
    process does: ``fly``'s ``auto`` kernel then switches to a law's specialised kernel within a test only
    (``tests/test_engine.py`` checks the switch), not wherever earlier tests in the same worker happened
    to pass ``SPECIALISE_AFTER`` (which compiled that law's kernel, 5-8 s, in whichever test came next)."""
    from losca.flight import engine

    monkeypatch.setattr(engine, "_FLOWN", {})
    monkeypatch.setattr(engine, "_AT_HAND", {})


def losca_cli(*args, cwd=None) -> subprocess.CompletedProcess:
    """The command line in this process (``losca.cli.main`` in ``cwd``): the exit code, stdout and stderr
    that ``python -m losca ARGS`` prints there, without a new interpreter's start (1-1.5 s of imports and
    kernel loads each); ``tests/test_cli.py`` checks that both give the same. Tests whose point is the
    process itself (its environment, a kill, what it imports) start one."""
    from losca.cli import main

    stdout, stderr = io.StringIO(), io.StringIO()
    here = os.getcwd()
    if cwd is not None:
        os.chdir(cwd)
    try:
        with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
            code = main([str(arg) for arg in args])
    finally:
        os.chdir(here)
    return subprocess.CompletedProcess(["losca", *map(str, args)], code, stdout.getvalue(), stderr.getvalue())


NEW_PROCESS = """
import contextlib, io, json, sys
from losca.cli import main
answers = []
for args in json.loads(sys.argv[1]):
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        code = main(args)
    answers.append([code, stdout.getvalue(), stderr.getvalue()])
sys.stdout.write(json.dumps(answers))
"""


def losca_cli_in_a_new_process(*commands, env=None, cwd=None) -> list[subprocess.CompletedProcess]:
    """Each of ``commands`` (argument lists) through ``losca.cli.main``, one after the other in one new
    interpreter with environment ``env`` in ``cwd``: for tests whose point is what a new process finds
    (an entry point, a missing extra), at one interpreter's start for all of them."""
    lists = [[str(arg) for arg in args] for args in commands]
    proc = subprocess.run([sys.executable, "-c", NEW_PROCESS, json.dumps(lists)], capture_output=True, text=True, env=env, cwd=cwd)
    if proc.returncode != 0:
        raise AssertionError(f"the new process failed ({proc.returncode}): {proc.stderr}")
    return [subprocess.CompletedProcess(["losca", *args], code, out, err) for args, (code, out, err) in zip(lists, json.loads(proc.stdout))]


@pytest.fixture(scope="session")
def short_reproduction(tmp_path_factory):
    """``losca reproduce --horizon-cap 60``'s folder and stdout, once per test process (tests/test_cli.py
    reads it, tests/test_report.py adds its report.html)."""
    out = tmp_path_factory.mktemp("reproduce")
    proc = losca_cli("reproduce", "--out", str(out), "--horizon-cap", "60", cwd=out)
    assert proc.returncode == 0, proc.stderr
    return out, proc.stdout


@pytest.fixture(scope="session")
def scenario1():
    return load_scenario("paper-scenario-1-v1")


@pytest.fixture(scope="session")
def scenario2():
    return load_scenario("paper-scenario-2-v1")


def with_rate(scenario, rate):
    return scenario.model_copy(update={"simulation": scenario.simulation.model_copy(update={"control_rate": rate})})


def run(batch):
    """Fly a one-row batch with recording: a result with data, min_distance, time_of_min_distance, avoidance_intervals."""
    from types import SimpleNamespace

    from losca.core.engine import SUMMARY
    from losca.flight.sim import avoidance_intervals, fly_single

    data, summary = fly_single(batch)
    return SimpleNamespace(
        data=data,
        min_distance=float(summary[SUMMARY.min_distance]),
        time_of_min_distance=float(summary[SUMMARY.time_of_min_distance]),
        avoidance_intervals=avoidance_intervals(data["t"], data["switch"]),
    )


SIDE, RATE = 0, 4  # fields of the tangent family's memory (losca.laws._common.TANGENT_MEMORY)


def command_after(name, psi, bearings, t=None, dt=0.1, coast_time=1.0, **params):
    """Feed bearings (one per ``dt`` s) to law ``name`` through its declared interface, the switch
    turning on at the last one; evaluate at ``t`` (default: the last bearing's time). Returns
    (omega_ca, memory)."""
    from losca.flight.laws import make_law

    choice = make_law(name, **params)
    command, values, memory = choice.law.command, tuple(choice.row()), tuple(choice.law.memory.values())
    stamp = -float("inf")
    for i, b in enumerate(bearings):
        stamp = dt * i
        last = i == len(bearings) - 1
        now = stamp if (not last or t is None) else t
        valid = 1.0 if now - stamp <= coast_time else 0.0
        omega, memory = command(now, psi, 23.0, b, stamp, valid, 1.0 if last else 0.0, values, memory)
    return omega, memory
