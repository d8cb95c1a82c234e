"""Compile the kernels a first command flies into numba's on-disk cache, ahead of that command.

    python -m losca.precompile          # into this machine's cache (an editable install, say)
    python -m losca.precompile --ship   # into the package's _kernels folder (what the wheel build runs)

``pip install .`` runs ``--ship`` while it builds the wheel (``setup.py``): the compiled kernels travel
in the wheel, and the first ``losca`` command after the install starts its cache from them
(:mod:`losca.core`) instead of compiling. numba keys every cached kernel by the content of its source,
its argument types, numba's and Python's versions and the CPU, so kernels compiled for anything else
are not used: they are then compiled at their first call, as without this step.

Each target is compiled in a process of its own, all at once.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile

import numpy as np

__all__ = ["TARGETS", "main"]


def _shared(spec_name: str) -> None:
    from .evaluation.encounters import draw_encounters, load_campaign_spec, lower
    from .flight.engine import compiled_kernel
    from .flight.laws import law_names, make_law

    spec = load_campaign_spec(spec_name)
    batch = lower(spec, draw_encounters(spec, np.random.default_rng(0), 0, 1), avoidance=True)
    for name in law_names():
        compiled_kernel(batch.with_law(make_law(name)), specialised=False)


def _shared_one() -> None:
    """The kernel every law shares against one intruder and every built-in law's step: what a first
    flight of any built-in law flies (``run``, ``reproduce``, ``compare``, a campaign's first shards)."""
    from .flight.sim import simulate
    from .scenarios import load_scenario

    simulate(load_scenario("paper-scenario-1-v1"), obstacle_speed=18.0)
    _shared("straight-line-v1")


def _shared_several() -> None:
    """The kernel every law shares against several intruders (``multi-intruder-v1``)."""
    _shared("multi-intruder-v1")


def _paper() -> None:
    """The paper law's kernel specialised to it (no further intruders), and the draws' kernels: what every
    paper-law batch against one intruder flies once it is in the cache (``losca.flight.engine.fly``)."""
    from .evaluation.encounters import draw_encounters, load_campaign_spec, lower
    from .flight.engine import compiled_kernel

    spec = load_campaign_spec("straight-line-v1")
    compiled_kernel(lower(spec, draw_encounters(spec, np.random.default_rng(0), 0, 2), avoidance=True), specialised=True)


def _theory() -> None:
    """The Lyapunov rate's kernels that ``certify --falsify`` and ``envelope`` search the certificate's
    boundary with (:mod:`losca.theory.falsify`)."""
    from .theory.falsify import falsify

    falsify(mode="strict", grid=(7, 5, 2))


def _encounter_models() -> None:
    """The encounter models' track walk (:mod:`losca.mitll.tracks`): what a first ``mitll-*`` campaign and
    ``losca tracks`` sample with."""
    from .mitll.model import load_model
    from .mitll.tracks import sample_tracks

    sample_tracks(load_model("fwse"), 2, 5, np.random.default_rng(0))


def _bootstrap() -> None:
    """The bootstrap's ordered sums (:mod:`losca.core.bootstrap`): every campaign's, ``compare``'s and
    ``bound``'s intervals, the multinomial one (unit weights) and the weighted one."""
    from .evaluation.metrics import ContributionCounts, risk_estimate

    rng = np.random.default_rng(0)
    for weights in (np.ones(100), rng.lognormal(size=100)):
        counts = ContributionCounts()
        counts.add(rng.random(100) < 0.1, rng.random(100) < 0.2, weights)
        risk_estimate(counts, rng, 10)  # its effective sample size takes a weighted_sum too


TARGETS = {
    "shared": _shared_one,
    "shared-intruders": _shared_several,
    "paper": _paper,
    "theory": _theory,
    "encounter-models": _encounter_models,
    "bootstrap": _bootstrap,
}
"""What is compiled ahead: name -> the function that compiles it."""


def _compile_all() -> int:
    children = [subprocess.Popen([sys.executable, "-m", "losca.precompile", name]) for name in TARGETS]
    return max(child.wait() for child in children)


def _ship() -> int:
    with tempfile.TemporaryDirectory() as cache:
        os.environ["XDG_CACHE_HOME"] = cache
        os.environ.pop("NUMBA_CACHE_DIR", None)
        status = _compile_all()
        if status != 0:
            return status
        from .core import KERNEL_FOLDERS, PACKAGE, SHIPPED, cache_folder, subfolder

        compiled = cache_folder()
        shutil.rmtree(PACKAGE / SHIPPED, ignore_errors=True)  # a reused build folder: only this build's kernels
        for name in KERNEL_FOLDERS:
            if (compiled / subfolder(name)).is_dir():
                shutil.copytree(compiled / subfolder(name), PACKAGE / SHIPPED / compiled.name / name, dirs_exist_ok=True)
    return 0


def main(argv: list[str] | None = None) -> int:
    """Compile ahead.

    Parameters
    ----------
    argv : list of str, optional
        ``["--ship"]``: every target, into the package's ``_kernels`` folder; names of :data:`TARGETS`:
        those, in this process; empty: every target, into this machine's cache. Default: ``sys.argv[1:]``.

    Returns
    -------
    int
        The exit status (0: compiled; 2: an unknown target, nothing compiled).
    """
    names = sys.argv[1:] if argv is None else argv
    if names == ["--ship"]:
        return _ship()
    if not names:
        return _compile_all()
    unknown = [name for name in names if name not in TARGETS]
    if unknown:
        print(f"error: unknown target {unknown[0]!r}: choose from --ship, {', '.join(TARGETS)}", file=sys.stderr)
        return 2
    for name in names:
        TARGETS[name]()
    return 0


if __name__ == "__main__":
    sys.exit(main())
