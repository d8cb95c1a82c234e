"""The cold start as a new user meets it, for docs/performance.md (a benchmark, never a test).

    python benchmarks/cold_start.py [--rounds 2] [COMMIT ...]

For each commit (default: HEAD), alternating over the rounds: a fresh clone of this repository, a new
virtual environment, ``pip install -q '.[plots]'`` (README's first command, with a shared pip cache so
that downloads do not enter the figure), then ``losca reproduce`` twice with an empty losca cache
(``XDG_CACHE_HOME``). Prints the wall times of the install, the first and the second ``reproduce``.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _timed(args: list[str], cwd: Path, env: dict) -> float:
    start = time.perf_counter()
    subprocess.run(args, cwd=cwd, env=env, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def measure(commit: str, pip_cache: Path) -> dict:
    """Install and first runs of ``commit`` from a fresh clone (seconds)."""
    with tempfile.TemporaryDirectory() as scratch:
        clone, cache = Path(scratch) / "clone", Path(scratch) / "cache"
        subprocess.run(["git", "clone", "-q", str(ROOT), str(clone)], check=True)
        subprocess.run(["git", "checkout", "-q", commit], cwd=clone, check=True)
        env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
        env.update(XDG_CACHE_HOME=str(cache), PIP_CACHE_DIR=str(pip_cache))
        venv = [sys.executable, "-m", "venv", ".venv"]
        install = _timed(venv, clone, env) + _timed([".venv/bin/pip", "install", "-q", ".[plots]"], clone, env)
        first = _timed([".venv/bin/losca", "reproduce", "--out", "first"], clone, env)
        second = _timed([".venv/bin/losca", "reproduce", "--out", "second"], clone, env)
    return {"commit": commit, "install_s": install, "first_reproduce_s": first, "second_reproduce_s": second}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("commits", nargs="*", default=["HEAD"])
    parser.add_argument("--rounds", type=int, default=2)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as pip_cache:
        for round_ in range(1, args.rounds + 1):
            for commit in args.commits:
                m = measure(commit, Path(pip_cache))
                print(f"round {round_} {commit}: install {m['install_s']:.1f} s, first reproduce {m['first_reproduce_s']:.1f} s, "
                      f"second {m['second_reproduce_s']:.1f} s", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
