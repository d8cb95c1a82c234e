"""Kernels compiled while the wheel is built: where numba looks for them, and that a fresh install uses them."""

import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from numba.core.caching import UserProvidedCacheLocator

import losca.core as core
from losca.core.engine import simulate_batch
from losca.flight.laws import make_law
from losca.laws.paper import command
from losca.precompile import main

ROOT = Path(__file__).resolve().parents[1]

COMPILE_EVENTS = r"""
import json
from numba.core import event

compiled = []


class Count(event.Listener):
    def on_start(self, ev):
        pass

    def on_end(self, ev):
        compiled.append(ev.data["dispatcher"].py_func.__qualname__)


event.register("numba:compile", Count())
import numpy as np
from losca.evaluation.encounters import draw_encounters, load_campaign_spec, lower
from losca.flight import engine

spec = load_campaign_spec("straight-line-v1")
engine.fly(lower(spec, draw_encounters(spec, np.random.default_rng(0), 0, 2), avoidance=True))
first_kernels = [law for law, _ in engine._ENTRY_POINTS]
from losca.evaluation.campaign import plan_campaign, run_campaign

run_campaign(plan_campaign(spec, 50, 1), "campaign", workers=1)  # its summary reads the shards back (read-only arrays)
from losca.precompile import TARGETS
for flight in TARGETS.values():
    flight()
import losca.core
from losca.core.dispatch import _STEPS
compiled += [f"step of {key}" for key, step in _STEPS.items() if not step.cache_hits]  # a law's step compiles with no event
print(json.dumps({"compiled": compiled, "package": str(losca.core.PACKAGE), "steps": len(_STEPS), "first_kernels": first_kernels}))
"""


def test_the_shipped_folders_are_where_numba_looks(tmp_path, monkeypatch):
    from numba.core import config

    monkeypatch.setattr(config, "CACHE_DIR", str(tmp_path))
    for function, name in ((simulate_batch, "core"), (command, "laws")):
        locator = UserProvidedCacheLocator.from_function(function.py_func, function.py_func.__code__.co_filename)
        assert Path(locator.get_cache_path()) == tmp_path / core.subfolder(name)


def test_a_fresh_cache_starts_as_a_copy_of_the_shipped_kernels(tmp_path, monkeypatch):
    package = tmp_path / "losca"
    for name in core.KERNEL_FOLDERS:
        (package / name).mkdir(parents=True)
    monkeypatch.setattr(core, "PACKAGE", package)
    shipped = package / core.SHIPPED / "0123456789abcdef"
    (shipped / "core").mkdir(parents=True)
    (shipped / "core" / "engine.simulate_batch-1.py311.nbi").write_bytes(b"index")
    (shipped / "laws").mkdir()
    (shipped / "laws" / "paper.command-1.py311.1.nbc").write_bytes(b"data")
    folder = tmp_path / "cache" / "0123456789abcdef"
    core._seed(folder)
    assert sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*.nb?")) == sorted(
        [f"{core.subfolder('core')}/engine.simulate_batch-1.py311.nbi", f"{core.subfolder('laws')}/paper.command-1.py311.1.nbc"]
    )
    assert [p.name for p in folder.parent.iterdir()] == [folder.name]  # no staging folder left behind
    core._seed(folder)  # a second process that lost the race leaves the first one's copy as it was
    assert (folder / core.subfolder("core") / "engine.simulate_batch-1.py311.nbi").read_bytes() == b"index"
    assert [p.name for p in folder.parent.iterdir()] == [folder.name]
    bare = tmp_path / "cache" / "fedcba9876543210"
    core._seed(bare)
    assert bare.is_dir() and not any(bare.iterdir())


def test_the_cache_folder_follows_an_absolute_xdg_cache_home_only(tmp_path, monkeypatch):
    digest = core.source_digest()
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert core.cache_folder() == tmp_path / "losca" / "numba" / digest
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    for ignored in ("relative/cache", ""):
        monkeypatch.setenv("XDG_CACHE_HOME", ignored)
        assert core.cache_folder() == tmp_path / "home" / ".cache" / "losca" / "numba" / digest


def test_an_unknown_target_is_one_line_and_compiles_nothing(capsys):
    assert main(["everything"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["error: unknown target 'everything': choose from --ship, shared, shared-intruders, paper, theory, encounter-models, bootstrap"]


@pytest.mark.slow
def test_a_fresh_install_of_the_wheel_compiles_nothing_for_its_first_flights(tmp_path):
    build = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path / "wheel"), str(ROOT)],
        capture_output=True, text=True,
    )  # fmt: skip
    assert build.returncode == 0, build.stderr
    (wheel,) = (tmp_path / "wheel").glob("losca-*.whl")
    shipped = [n for n in zipfile.ZipFile(wheel).namelist() if n.startswith(f"losca/{core.SHIPPED}/") and n.endswith(".nbi")]
    assert any("simulate_batch" in n for n in shipped)
    target = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(target), str(wheel)], check=True)
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env.update(PYTHONPATH=str(target), XDG_CACHE_HOME=str(tmp_path / "empty-cache"))
    out = subprocess.run([sys.executable, "-c", COMPILE_EVENTS], env=env, capture_output=True, text=True, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout)
    assert Path(result["package"]).is_relative_to(target)
    assert result["compiled"] == [] and result["steps"] >= 10
    assert result["first_kernels"] == [make_law("paper").key]  # a campaign's first batch flies the shipped specialised kernel
