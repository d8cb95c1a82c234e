"""Campaigns: paired encounters in seeded shards, written atomically, resumable, local or on Dask.

Shard j of a campaign with seed s draws from ``SeedSequence(s, spawn_key=(j,))``; every encounter is
flown independently by the kernel, so the results are the same bits for any worker count, any backend,
and after an interruption and ``resume``. The summary is computed from the shard files in order.
"""

from __future__ import annotations

import atexit
import gc
import hashlib
import inspect
import json
import logging
import os
import re
import shutil
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import LoscaError, ParameterError, check_flag, check_integer, check_path
from ..extras import require
from ..flight.engine import THREADS_LIMIT, BatchSummary, available_threads, run_batch
from ..jsonio import check_output_folder, process_alive, whole_file, write_json
from ..provenance import platform_line, platform_record
from ..reprs import compact_repr
from ..seeds import BOOTSTRAP_KEY, generator
from ..version import __version__
from .encounters import CampaignSpec, draw_encounters, lower
from .metrics import ContributionCounts, add_binned, risk_estimate, weighted_sum

__all__ = ["CampaignPlan", "CampaignResult", "compute_shard", "plan_campaign", "run_campaign", "summarise"]

SHARD_FORMAT = "losca-shard-3"
MAX_ENCOUNTERS = 10**9
"""The largest campaign (paired encounters): about 3 days at today's speed on two cores."""
ARMS = ("with", "without")
MIN_DISTANCE_EDGES = np.concatenate([[0.0], np.geomspace(0.01, 1e5, 1401)])


@dataclass(frozen=True)
class CampaignPlan:
    """What a campaign computes (build it with :func:`plan_campaign`).

    Parameters
    ----------
    spec : CampaignSpec
        The campaign spec.
    n : int
        Paired encounters.
    seed : int
        Seed of the campaign's streams (:func:`losca.seeds.generator`).
    """

    __repr__ = compact_repr

    spec: CampaignSpec
    n: int
    seed: int

    @property
    def shard_size(self) -> int:
        return self.spec.shard_size

    @property
    def shards(self) -> Iterator[tuple[int, int, int]]:
        """(index, first encounter, count) of every shard, generated as needed."""
        size = self.shard_size
        return ((j, j * size, min(size, self.n - j * size)) for j in range((self.n + size - 1) // size))

    def manifest(self) -> dict:
        manifest = {
            "format": SHARD_FORMAT,
            "losca": __version__,
            "spec": self.spec.model_dump(mode="json"),
            "n": self.n,
            "seed": self.seed,
            "shard_size": self.shard_size,
        }
        if self.spec.from_model:
            manifest["model_sha256"] = self.spec.encounter_model.sha256
        return manifest

    @property
    def fingerprint(self) -> str:
        return hashlib.sha256(json.dumps(self.manifest(), sort_keys=True).encode()).hexdigest()


def plan_campaign(spec: CampaignSpec, n: int, seed: int) -> CampaignPlan:
    """A validated :class:`CampaignPlan`.

    Parameters
    ----------
    spec : CampaignSpec
        The campaign spec.
    n : int
        Paired encounters (>= 1).
    seed : int
        Seed (>= 0).

    Returns
    -------
    CampaignPlan
    """
    if not isinstance(spec, CampaignSpec):
        raise ParameterError(f"spec must be a CampaignSpec (load_campaign_spec) (got {type(spec).__name__} {spec!r})")
    return CampaignPlan(spec, check_integer("n", n, 1, MAX_ENCOUNTERS), check_integer("seed", seed, 0))


def compute_shard(
    spec_json: str, seed: int, index: int, start: int, count: int, threads: int | None = None, progress: Callable[[int], None] | None = None
) -> dict:
    """Draw and fly one shard, both arms on the same draws.

    Parameters
    ----------
    spec_json : str
        The spec as JSON (what crosses to a Dask worker).
    seed : int
        The campaign's seed; the shard draws from ``generator(seed, index)``.
    index : int
        Shard number.
    start, count : int
        Global number of the shard's first encounter, and its encounters.
    threads : int, optional
        Threads.
    progress : callable, optional
        Called with the number of encounters (both arms) finished, after every chunk of
        :data:`PROGRESS_CHUNK`.

    Returns
    -------
    dict of str to ndarray
        The shard's columns (draws, both arms' results).
    """
    spec = CampaignSpec.model_validate_json(spec_json)
    return fly_shard(spec, draw_shard(spec, seed, index, start, count), threads, progress)


def _shard_on_worker(spec_json: str, seed: int, index: int, start: int, count: int) -> tuple[dict, dict]:
    """:func:`compute_shard` on one thread, with the worker's :func:`~losca.provenance.platform_record`."""
    return compute_shard(spec_json, seed, index, start, count, 1), platform_record()


def draw_shard(spec: CampaignSpec, seed: int, index: int, start: int, count: int) -> tuple:
    """A shard's draws and both arms lowered (the first half of :func:`compute_shard`; arguments as there)."""
    draws = draw_encounters(spec, generator(seed, index), start, count)
    return draws, {arm: lower(spec, draws, avoidance) for arm, avoidance in zip(ARMS, (True, False))}


def fly_shard(spec: CampaignSpec, drawn: tuple, threads: int | None = None, progress: Callable[[int], None] | None = None) -> dict:
    """Fly both arms of a shard drawn by :func:`draw_shard` (the second half of :func:`compute_shard`)."""
    draws, arms = drawn
    count = len(draws.index)
    columns = draws.columns()
    flown = {arm: [] for arm in ARMS}
    for first in range(0, count, PROGRESS_CHUNK):
        chunk = slice(first, min(first + PROGRESS_CHUNK, count))
        for arm in ARMS:
            flown[arm].append(run_batch(arms[arm].rows(chunk), threads))
        if progress:
            progress(chunk.stop - chunk.start)
    for arm, avoidance in zip(ARMS, (True, False)):
        result = _joined(flown[arm])
        columns[f"min_distance_{arm}"] = result.min_distance
        columns[f"time_of_min_distance_{arm}"] = result.time_of_min_distance
        columns[f"max_deviation_{arm}"] = result.max_deviation
        columns[f"path_length_{arm}"] = result.path_length
        columns[f"duration_{arm}"] = result.duration
        if spec.from_model:
            columns[f"nmac_{arm}"] = result.nmac
            columns[f"lowc_{arm}"] = result.lowc
            columns[f"vertical_separation_{arm}"] = result.vertical_separation
        if draws.intruders is not None:
            columns[f"first_nmac_intruder_{arm}"] = result.first_nmac_intruder
            for k in range(result.min_distance_each.shape[1]):
                columns[f"min_distance_{arm}_{k}"] = result.min_distance_each[:, k]
        if avoidance:
            columns["time_in_avoidance"] = result.time_in_avoidance
            columns["first_detection"] = result.first_detection
            columns["extra_path_length"] = result.extra_path_length
    return columns


PROGRESS_CHUNK = 2_000
"""Encounters flown between two progress reports within a shard."""


def _joined(parts: list[BatchSummary]) -> BatchSummary:
    return BatchSummary(**{name: np.concatenate([getattr(p, name) for p in parts]) for name in BatchSummary.__dataclass_fields__})


def _checksum(columns: dict) -> str:
    digest = hashlib.sha256()
    for name in sorted(columns):
        digest.update(name.encode())
        digest.update(np.ascontiguousarray(columns[name]).tobytes())
    return digest.hexdigest()


def shard_path(out: Path, index: int) -> Path:
    return out / "shards" / f"shard-{index:06d}.parquet"


def write_shard(path: Path, columns: dict, fingerprint: str, index: int, platform: dict) -> None:
    """Write atomically: a temporary file in the same folder, then a rename. ``platform``: the
    :func:`~losca.provenance.platform_record` of the process that flew it."""
    metadata = {
        "losca.format": SHARD_FORMAT,
        "losca.fingerprint": fingerprint,
        "losca.shard": str(index),
        "losca.rows": str(len(columns["index"])),
        "losca.checksum": _checksum(columns),
        "losca.flown_on": json.dumps(platform, sort_keys=True),
    }
    pa = require("pyarrow", "campaign shards")
    pq = require("pyarrow.parquet", "campaign shards")
    table = pa.table(columns).replace_schema_metadata(metadata)
    path.parent.mkdir(parents=True, exist_ok=True)
    with whole_file(path) as tmp:
        pq.write_table(table, tmp)
        with open(tmp, "rb") as f:
            os.fsync(f.fileno())
        if path.is_dir():
            shutil.rmtree(path)  # a folder where a shard belongs: replaced like any damaged shard


def read_shard(path: Path, fingerprint: str, index: int, count: int) -> dict | None:
    """The shard's columns, or None if it is missing, truncated, corrupted or from another campaign."""
    found = read_shard_flown(path, fingerprint, index, count)
    return None if found is None else found[0]


def read_shard_flown(path: Path, fingerprint: str, index: int, count: int) -> tuple[dict, dict] | None:
    """The shard's columns and the platform record it was written with (:func:`write_shard`), or None
    as :func:`read_shard`."""
    if not path.is_file():
        return None
    pq = require("pyarrow.parquet", "campaign shards")
    try:
        table = pq.read_table(path)
    except Exception:  # a damaged shard is recomputed, whatever the decoder raises
        return None
    meta = {k.decode(): v.decode() for k, v in (table.schema.metadata or {}).items()}
    columns = {name: table.column(name).to_numpy() for name in table.column_names}
    expected = {"losca.fingerprint": fingerprint, "losca.shard": str(index), "losca.rows": str(count)}
    if any(meta.get(k) != v for k, v in expected.items()) or table.num_rows != count:
        return None
    if meta.get("losca.checksum") != _checksum(columns):
        return None
    try:
        platform = json.loads(meta["losca.flown_on"])
    except (KeyError, ValueError):
        return None
    return (columns, platform) if isinstance(platform, dict) else None


def flown_on(records: list[dict], counts: list[int]) -> list[dict]:
    """Each distinct platform record among a campaign's shards, in the order of its first shard, with the
    shards and encounters it flew."""
    groups: dict[str, dict] = {}
    for record, count in zip(records, counts):
        group = groups.setdefault(json.dumps(record, sort_keys=True), {**record, "shards": 0, "encounters": 0})
        group["shards"] += 1
        group["encounters"] += count
    return list(groups.values())


# ---- summary ---------------------------------------------------------------------------------------


@dataclass
class _Accumulator:
    plan: CampaignPlan
    overall: ContributionCounts = field(default_factory=ContributionCounts)
    by_speed: list = field(default_factory=list)
    by_range: list = field(default_factory=list)
    histograms: dict = field(default_factory=dict)
    weight: float = 0.0
    sums: dict = field(default_factory=dict)
    maxima: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        bins = self.plan.spec.bins
        self.by_speed = [ContributionCounts() for _ in bins.obstacle_speed[:-1]]
        self.by_range = [ContributionCounts() for _ in bins.detection_range[:-1]]
        self.histograms = {arm: np.zeros(len(MIN_DISTANCE_EDGES)) for arm in ARMS}

    def add(self, c: dict) -> None:
        w = c["weight"]
        if self.plan.spec.from_model:
            flags = (c["nmac_with"], c["nmac_without"], c["lowc_with"], c["lowc_without"])
        else:
            nmac = self.plan.spec.nmac_distance
            flags = (c["min_distance_with"] < nmac, c["min_distance_without"] < nmac, None, None)
        self.overall.add(flags[0], flags[1], w, flags[2], flags[3])
        bins = self.plan.spec.bins
        add_binned(self.by_speed, bins.obstacle_speed, c["obstacle_speed"], w, flags)
        add_binned(self.by_range, bins.detection_range, c["detection_range"], w, flags)
        for arm in ARMS:
            slot = np.clip(np.searchsorted(MIN_DISTANCE_EDGES, c[f"min_distance_{arm}"], side="right") - 1, 0, None)
            self.histograms[arm] += np.bincount(slot, weights=w, minlength=len(MIN_DISTANCE_EDGES))
        self.weight += float(w.sum())
        for name in ("time_in_avoidance", "max_deviation_with", "extra_path_length"):
            self.sums[name] = self.sums.get(name, 0.0) + weighted_sum(w, c[name])
        for name in ("max_deviation_with", "time_in_avoidance"):
            self.maxima[name] = max(self.maxima.get(name, 0.0), float(c[name].max(initial=0.0)))

    def quantiles(self, arm: str, qs=(0.001, 0.01, 0.05, 0.5)) -> dict:
        cdf = np.cumsum(self.histograms[arm]) / max(self.weight, 1e-300)
        upper = np.append(MIN_DISTANCE_EDGES[1:], np.inf)
        return {f"q{q:g}": float(upper[min(int(np.searchsorted(cdf, q)), len(upper) - 1)]) for q in qs}


def _bootstrap_rng(seed: int, *key: int) -> np.random.Generator:
    return generator(seed, BOOTSTRAP_KEY, *key)


def _separation(spec: CampaignSpec) -> dict:
    """The separation definitions a summary's numbers count."""
    if not spec.from_model:
        return {"nmac_distance": spec.nmac_distance}
    e = spec.encounter
    dthr, zthr, tthr, tcoa = e.well_clear.thresholds()
    return {
        "nmac_volume": {"horizontal": e.nmac.horizontal, "vertical": e.nmac.vertical},
        "well_clear": {"configuration": e.well_clear.configuration, "alerter": e.well_clear.alerter, "dthr": dthr, "zthr": zthr, "tthr": tthr, "tcoa": tcoa},
        "weighted": True,
    }


def summarise(plan: CampaignPlan, shard_columns) -> dict:
    """The campaign summary (what ``summary.json`` holds).

    Parameters
    ----------
    plan : CampaignPlan
        The campaign.
    shard_columns : iterable of dict
        Every shard's columns, in shard order.

    Returns
    -------
    dict
        Risk ratio and NMAC probabilities with bootstrap CIs, induced NMACs, distances, by-bin rows.
    """
    acc = _Accumulator(plan)
    for columns in shard_columns:
        acc.add(columns)
    spec = plan.spec
    bins = {
        "by_obstacle_speed": (acc.by_speed, spec.bins.obstacle_speed, 1),
        "by_detection_range": (acc.by_range, spec.bins.detection_range, 2),
    }
    jobs = [(acc.overall, ())]
    for groups, _, key in bins.values():
        jobs += [(group, (key, k)) for k, group in enumerate(groups)]
    with ThreadPoolExecutor(available_threads()) as pool:  # each estimate draws its own stream: the same bits in any order
        estimates = list(pool.map(lambda job: risk_estimate(job[0], _bootstrap_rng(plan.seed, *job[1])).to_dict(), jobs))
    risk = estimates[0]
    rows = iter(estimates[1:])
    binned = {name: [{"low": lo, "high": hi, **next(rows)} for lo, hi in zip(edges, edges[1:])] for name, (_, edges, _) in bins.items()}
    mean = {k: v / acc.weight for k, v in acc.sums.items()}
    return {
        "spec": spec.id,
        "seed": plan.seed,
        "shard_size": plan.shard_size,
        "fingerprint": plan.fingerprint,
        **_separation(spec),
        **risk,
        "min_distance_quantiles_with": acc.quantiles("with"),
        "min_distance_quantiles_without": acc.quantiles("without"),
        "time_in_avoidance_mean": mean["time_in_avoidance"],
        "time_in_avoidance_max": acc.maxima["time_in_avoidance"],
        "max_deviation_mean": mean["max_deviation_with"],
        "max_deviation_max": acc.maxima["max_deviation_with"],
        "extra_path_length_mean": mean["extra_path_length"],
        **binned,
        "min_distance_histogram": {
            "edges": MIN_DISTANCE_EDGES.tolist(),
            **{arm: acc.histograms[arm].tolist() for arm in ARMS},
        },
    }


# ---- running ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class CampaignResult:
    """A finished campaign.

    Parameters
    ----------
    plan : CampaignPlan
        The campaign.
    out : Path
        Its folder.
    summary : dict
        ``summary.json``.
    computed_shards, reused_shards, recomputed_shards : int
        Shards flown, found valid, and found invalid (recomputed).
    """

    __repr__ = compact_repr

    plan: CampaignPlan
    out: Path
    summary: dict
    computed_shards: int
    reused_shards: int
    recomputed_shards: int


def _read_manifest(manifest_path: Path) -> dict:
    if not manifest_path.is_file():  # a device such as /dev/zero would be read without end
        raise LoscaError(f"{manifest_path} is not a file; remove it, pass --force, or choose another --out")
    try:
        found = json.loads(manifest_path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise LoscaError(f"{manifest_path} is unreadable ({type(exc).__name__}); remove the folder, pass --force, or choose another --out") from None
    if not isinstance(found, dict) or not isinstance(found.get("manifest"), dict):
        raise LoscaError(f"{manifest_path} does not hold a campaign manifest; remove the folder, pass --force, or choose another --out")
    return found


def _check_folder(plan: CampaignPlan, out: Path, resume: bool, force: bool) -> None:
    """Refuse an unusable ``out`` before anything is written (a resume must match, a new campaign needs an
    empty or new folder)."""
    check_output_folder(out)
    manifest_path = out / "campaign.json"
    if resume:
        if not manifest_path.exists():
            raise LoscaError(f"nothing to resume in {out}: no campaign.json there; drop --resume to start a campaign")
        found = _read_manifest(manifest_path)
        manifest = found["manifest"]
        if found.get("losca") != __version__ or manifest.get("format") != SHARD_FORMAT:
            raise LoscaError(
                f"cannot resume in {out}: its shards were made by losca {found.get('losca')!r} "
                f"(format {manifest.get('format')!r}), this is losca {__version__} ({SHARD_FORMAT}); "
                "results may differ between versions: choose another --out"
            )
        if found.get("fingerprint") != plan.fingerprint:
            spec = manifest.get("spec") if isinstance(manifest.get("spec"), dict) else {}
            theirs = f"spec {spec.get('id')!r}, seed {manifest.get('seed')}, n {manifest.get('n')}"
            raise LoscaError(
                f"cannot resume in {out}: it was made by another campaign ({theirs}); "
                f"this one is spec {plan.spec.id!r}, seed {plan.seed}, n {plan.n}. Use the same spec, --seed and --n, or another --out"
            )
        return
    if force or not out.exists():
        return
    if manifest_path.exists():
        raise LoscaError(f"{out} already holds a campaign; pass --resume to continue it, --force to start it afresh, or choose another --out")
    if any(out.iterdir()):
        raise LoscaError(f"{out} is not empty and holds no campaign; choose an empty or new --out, or pass --force")


CAMPAIGN_FILES = ("campaign.json", "summary.json", "tables.md", "risk_ratio_by_speed.png", "min_distance_cdf.png", "report.html")


def _start_folder(plan: CampaignPlan, out: Path, force: bool) -> None:
    if force:
        for name in CAMPAIGN_FILES:
            (out / name).unlink(missing_ok=True)
        shutil.rmtree(out / "shards", ignore_errors=True)
    write_json(out / "campaign.json", {"fingerprint": plan.fingerprint, "losca": __version__, "manifest": plan.manifest()})


@contextmanager
def folder_lock(out: Path):
    """Keep a second writer out of ``out`` while a campaign runs there: ``out/.lock`` holds the writer's pid
    (a lock whose process is gone is taken over)."""
    lock = out / ".lock"
    for _ in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            try:
                pid = int(lock.read_text().strip() or "0") if lock.is_file() else 0  # not a device read without end
            except (OSError, ValueError):
                pid = 0
            if pid > 0 and process_alive(pid):
                raise LoscaError(f"another losca process (pid {pid}) is writing to {out}; wait for it to finish or choose another --out") from None
            lock.unlink(missing_ok=True)
            continue
        with os.fdopen(fd, "w") as f:
            f.write(str(os.getpid()))
        break
    try:
        yield
    finally:
        lock.unlink(missing_ok=True)


_DASK_ADDRESS = re.compile(r"^(local|((tcp|tls|ucx|inproc)://)?[A-Za-z0-9.\-\[\]:]+:[0-9]{1,5})$")


def _dask_client(address: str, workers: int):
    if not _DASK_ADDRESS.match(address):
        raise ParameterError(f"--dask must be 'local' or a scheduler address like tcp://host:8786 (got {address!r})")
    distributed = require("dask.distributed", "Dask campaigns")
    if address == "local":
        if _starting_as_a_worker():
            raise LoscaError(f"a starting Dask worker is running its parent's script again: {UNGUARDED}")
        try:
            cluster = distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None)
        except RuntimeError as exc:
            raise LoscaError(f"the local Dask cluster did not start ({exc}); from a script, {UNGUARDED}") from None
        client = distributed.Client(cluster)
        client.run(_prepare_local_worker)
        return client, cluster
    try:
        return distributed.Client(address, timeout=DASK_TIMEOUT_S), None
    except (OSError, ValueError) as exc:
        raise LoscaError(
            f"cannot reach the Dask scheduler at {address} within {DASK_TIMEOUT_S:g} s ({type(exc).__name__}); "
            "start one (dask scheduler) or use --dask local"
        ) from None


DASK_TIMEOUT_S = 10.0

UNGUARDED = (
    'call run_campaign(dask="local") under `if __name__ == "__main__":` (each worker of a local cluster is '
    "a new process that runs the script again as it starts)"
)


def _starting_as_a_worker() -> bool:
    """Whether this call comes from a script that a new worker process is running again as it starts, as
    ``__mp_main__`` (multiprocessing's spawn): a script that calls ``run_campaign(dask="local")`` outside
    ``if __name__ == "__main__":`` would start a cluster from every worker of its own."""
    frame = inspect.currentframe()
    while frame is not None:
        if frame.f_globals.get("__name__") == "__mp_main__":
            return True
        frame = frame.f_back
    return False


class _QuietCancellations(logging.Filter):
    """Drops a worker's warning that a task "ended with CancelledError": what an interrupted or failed
    campaign does to the shards still in flight, which the command reports itself, in one line."""

    def filter(self, record: logging.LogRecord) -> bool:
        return "ended with CancelledError" not in record.getMessage()


def _prepare_local_worker() -> None:
    """On each worker of the cluster that ``--dask local`` starts: ``gc.freeze()`` when its process exits, as
    :func:`losca.cli.console_script` does, so that the cluster's close does not wait on the workers'
    teardown (0.52-0.59 s for two workers before, 0.06-0.09 s so); and no warning for the shards that an
    interrupt cancels (:class:`_QuietCancellations`)."""
    atexit.register(gc.freeze)
    logging.getLogger("distributed.worker.state_machine").addFilter(_QuietCancellations())


def run_campaign(
    plan: CampaignPlan,
    out: Path,
    *,
    workers: int | None = None,
    dask: str | None = None,
    resume: bool = False,
    force: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> CampaignResult:
    """Run (or resume) ``plan`` into ``out`` and write ``summary.json``.

    Nothing is written before every input is checked (the folder, the backend, the extras); while it
    runs, a lock file keeps a second writer out of ``out``.

    Parameters
    ----------
    plan : CampaignPlan
        The campaign.
    out : Path
        Its folder: ``campaign.json``, ``shards/``, ``summary.json``.
    resume : bool
        Continue the campaign in ``out``, keeping its valid shards (refused across losca versions).
    force : bool
        Start afresh in a folder that holds a campaign or other files (losca's own files are replaced).
    workers : int, optional
        Local backend: threads (default all cores). Dask ``local``: worker processes.
    dask : str, optional
        ``"local"`` for a :class:`dask.distributed.LocalCluster`, or a scheduler address.
    progress : callable, optional
        Called as ``progress(encounters_done, encounters_total)`` after every chunk of encounters.

    Returns
    -------
    CampaignResult
    """
    limit = available_threads() if dask is None else 1024
    workers = (available_threads() if dask is None else 2) if workers is None else workers
    workers = check_integer("workers", workers, 1, limit, THREADS_LIMIT if dask is None else "")
    resume, force = check_flag("resume", resume), check_flag("force", force)
    if resume and force:
        raise ParameterError("--resume and --force exclude each other: --resume keeps the shards, --force discards them")
    require("pyarrow", "campaign shards")
    if not isinstance(plan, CampaignPlan):
        raise ParameterError(f"plan must be a CampaignPlan (plan_campaign) (got {type(plan).__name__})")
    out = Path(check_path("out", out))
    _check_folder(plan, out, resume, force)
    client, cluster = _dask_client(dask, workers) if dask is not None else (None, None)
    try:
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise LoscaError(f"--out {out}: cannot create the folder ({exc.strerror or type(exc).__name__})") from None
        with folder_lock(out):
            if not resume:
                _start_folder(plan, out, force)
            return _run(plan, out, workers, client, progress)
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()


def _run(plan: CampaignPlan, out: Path, workers: int, client, progress) -> CampaignResult:
    fingerprint = plan.fingerprint
    todo, reused, recomputed = [], 0, 0
    for index, start, count in plan.shards:
        path = shard_path(out, index)
        if path.exists() and read_shard(path, fingerprint, index, count) is not None:
            reused += 1
            continue
        if path.exists():
            recomputed += 1
        todo.append((index, start, count))
    done = plan.n - sum(c for _, _, c in todo)
    if progress:
        progress(done, plan.n)
    spec_json = plan.spec.model_dump_json()

    def finished(index: int, columns: dict, platform: dict) -> None:
        nonlocal done, within
        write_shard(shard_path(out, index), columns, fingerprint, index, platform)
        done += len(columns["index"])
        within = 0
        if progress:
            progress(done, plan.n)

    within = 0

    def chunk_done(count: int) -> None:
        nonlocal within
        within += count
        if progress:
            progress(done + within, plan.n)

    if client is None:
        with ThreadPoolExecutor(1) as drawer:  # the next shard is drawn while this one flies (the kernel releases the GIL)
            upcoming = drawer.submit(draw_shard, plan.spec, plan.seed, *todo[0]) if todo else None
            for position, (index, _, _) in enumerate(todo):
                drawn = upcoming.result()
                if position + 1 < len(todo):
                    upcoming = drawer.submit(draw_shard, plan.spec, plan.seed, *todo[position + 1])
                finished(index, fly_shard(plan.spec, drawn, workers, chunk_done), platform_record())
    else:
        from dask.distributed import as_completed

        futures = {
            client.submit(_shard_on_worker, spec_json, plan.seed, i, s, c, key=f"losca-{fingerprint[:12]}-{i}"): i
            for i, s, c in todo
        }
        for future in as_completed(futures):
            finished(futures[future], *future.result())

    platforms = []

    def in_order():
        for index, _, count in plan.shards:
            found = read_shard_flown(shard_path(out, index), fingerprint, index, count)
            if found is None:
                raise LoscaError(f"shard {index} in {out} became unreadable while summarising; rerun with --resume")
            platforms.append(found[1])
            yield found[0]

    summary = summarise(plan, in_order())
    summary["flown_on"] = flown_on(platforms, [c for _, _, c in plan.shards])
    write_json(out / "summary.json", summary)
    return CampaignResult(plan, out, summary, len(todo), reused, recomputed)


def _fmt(value, digits: int = 4) -> str:
    if value is None or (isinstance(value, float) and not np.isfinite(value)):
        return "n/a"
    return f"{value:.{digits}g}"


def _lowc_rows(s: dict) -> list[str]:
    return [
        f"| P(LoWC \\| avoidance) | {_fmt(s['p_lowc_with'])} [{_fmt(s['p_lowc_with_ci'][0])}, {_fmt(s['p_lowc_with_ci'][1])}] |",
        f"| P(LoWC \\| none) | {_fmt(s['p_lowc_without'])} [{_fmt(s['p_lowc_without_ci'][0])}, {_fmt(s['p_lowc_without_ci'][1])}] |",
        f"| LoWC risk ratio | {_fmt(s['lowc_risk_ratio'])} [{_fmt(s['lowc_risk_ratio_ci'][0])}, {_fmt(s['lowc_risk_ratio_ci'][1])}] |",
        f"| induced LoWCs | {_fmt(s['induced_lowc'])} [{_fmt(s['induced_lowc_ci'][0])}, {_fmt(s['induced_lowc_ci'][1])}] |",
    ]


def report_markdown(summary: dict) -> str:
    """The campaign's tables: overall, by obstacle speed, by detection range."""
    s = summary
    lines = [
        f"# Campaign {s['spec']} (seed {s['seed']}, {s['encounters']} paired encounters)",
        "",
        "| quantity | value |",
        "|---|---|",
        f"| P(NMAC \\| avoidance) | {_fmt(s['p_nmac_with'])} [{_fmt(s['p_nmac_with_ci'][0])}, {_fmt(s['p_nmac_with_ci'][1])}] |",
        f"| P(NMAC \\| none) | {_fmt(s['p_nmac_without'])} [{_fmt(s['p_nmac_without_ci'][0])}, {_fmt(s['p_nmac_without_ci'][1])}] |",
        f"| risk ratio | {_fmt(s['risk_ratio'])} [{_fmt(s['risk_ratio_ci'][0])}, {_fmt(s['risk_ratio_ci'][1])}] |",
        f"| induced NMACs | {_fmt(s['induced_nmac'])} [{_fmt(s['induced_nmac_ci'][0])}, {_fmt(s['induced_nmac_ci'][1])}] |",
        *(_lowc_rows(s) if "lowc_risk_ratio" in s else []),
        f"| effective sample size | {_fmt(s['effective_sample_size'], 6)} |",
        f"| mean time in avoidance [s] | {_fmt(s['time_in_avoidance_mean'])} |",
        f"| mean / max cross-track deviation [m] | {_fmt(s['max_deviation_mean'])} / {_fmt(s['max_deviation_max'])} |",
        f"| mean extra path length [m] | {_fmt(s['extra_path_length_mean'])} |",
        "",
    ]
    if s.get("weighted"):
        lines += [
            "NMAC and LoWC counts are importance-weighted sums; probabilities and the means of time in avoidance, deviation "
            "and extra path are weighted means (the maximum deviation is over every encounter drawn).",
            "",
        ]
    for key, title, unit in (("by_obstacle_speed", "obstacle speed", "m/s"), ("by_detection_range", "detection range", "m")):
        lines += [
            f"## By {title}",
            "",
            f"| {title} [{unit}] | encounters | NMAC without | NMAC with | risk ratio | 95% CI |",
            "|---|---|---|---|---|---|",
        ]
        for r in s[key]:
            lines.append(
                f"| [{r['low']:g}, {r['high']:g}) | {r['encounters']} | {_fmt(r['nmac_without'])} | {_fmt(r['nmac_with'])} "
                f"| {_fmt(r['risk_ratio'])} | [{_fmt(r['risk_ratio_ci'][0])}, {_fmt(r['risk_ratio_ci'][1])}] |"
            )
        lines.append("")
    lines += ["## Flown on", "", "| shards | encounters | platform |", "|---|---|---|"]
    lines += [f"| {g['shards']} | {g['encounters']} | {platform_line(g)} |" for g in s.get("flown_on", [])]
    lines.append("")
    return "\n".join(lines)
