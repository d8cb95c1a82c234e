"""The one way to fly: a :class:`Batch` of lowered encounters through the batch kernel.

A single run is a one-row batch flown with ``record=True``; campaigns, comparisons, the envelope, the
bench and the 6-DOF check fly batches built by :mod:`losca.flight.lowering`.
"""

from __future__ import annotations

import math
import threading
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass, replace
from typing import NoReturn

import numba
import numpy as np

from ..core.dispatch import KERNEL_LAWS, CommandNaNError, KernelCacheError, LawStepError, compiled_entry, entry_at_hand, law_address
from ..core.engine import INTRUDER, OBSTACLE, OBSTACLE_TRACK, RECORD, RECORD_COLUMNS, RUN, STATE, SUMMARY, UAV, simulate_batch
from ..core.sensors import SENSOR
from ..core.switching import NEVER, SWITCH
from ..errors import LoscaError, ParameterError, check_flag, check_integer
from ..reprs import compact_repr
from .laws import Law, LawChoice, as_law_choice, contract_problem

__all__ = ["Batch", "BatchSummary", "Flown", "available_threads", "fly", "run_batch"]


_ENTRY_POINTS: dict = {}
"""The compiled batch kernels by (law key, or None for the kernel shared by every law; whether it flies
without further intruders): every other argument's type is fixed by :func:`fly`."""

SPECIALISE_AFTER = 3 * 10**8
"""A law whose specialised kernel is not at hand (compiled in this process or in numba's cache) flies
through the kernel that every law shares (its step called through a pointer) until its batches in this
process reach this many encounter-steps (rows x control periods, against one intruder or several; rows
whose switch can never turn on, an unavoided arm's, do not count: no bearing reaches the law there, and
campaigns coast them in 3-4 holds); from then on through a kernel specialised to it, its command
inlined: 12-15 ns less per step, 5-8 s to compile once per law (then loaded from numba's cache). The
encounter-steps bound the holds flown (coasting and the early stop skip many), so by the threshold the
shared kernel has cost about as much extra as half a compilation. Both kernels give the same bits
(docs/performance.md, "One kernel for every law")."""

KERNELS = ("auto", "shared", "specialised")
"""What :func:`fly` may fly a batch through."""

_FLOWN: dict = {}
"""Encounter-steps flown in this process by (law key, without further intruders)."""

_AT_HAND: dict = {}
"""Whether numba's cache held the kernel specialised to a law when this process first asked, by (law key,
without further intruders)."""

CHUNKS_PER_THREAD = 8
"""A batch is cut into about this many slices per thread, taken by whichever thread is free."""
MAX_CHUNK = 64
"""The most rows in one slice [rows]."""

RECORD_MEMORY_LIMIT = 2 * 2**30
"""The most memory a recorded run's time series may take [bytes]; estimated before allocating."""


THREADS_LIMIT = "at most numba's NUMBA_NUM_THREADS (every core unless set)"
"""Where the most threads a batch may fly on comes from, for the errors that refuse more."""


def available_threads() -> int:
    """Threads a batch may fly on (numba's ``NUMBA_NUM_THREADS``: every core unless set)."""
    return int(numba.config.NUMBA_NUM_THREADS)


@dataclass(frozen=True, eq=False)
class Batch:
    """N encounters lowered to kernel rows, all flown with one law.

    Attributes
    ----------
    law : LawChoice
        The law (its parameter row is ``params``, one per encounter, so a sweep may vary them).
    x0 : ndarray (N, len(STATE))
        Initial states [m, rad].
    run, uav, obstacle, switch, sensor, params : ndarray (N, width)
        Row groups (layouts in :mod:`losca.core.engine`, :mod:`losca.core.switching`,
        :mod:`losca.core.sensors`; ``params`` in the law's declaration order).
    schedule_t, schedule_w : ndarray (N, M)
        Obstacle turn schedules [s], [rad/s], NaN padded.
    n_steps : int
        Control periods to fly.
    seeds : ndarray (N,) of uint64
        Each encounter's sensor stream.
    track : ndarray (N, K, 3), optional
        Tracked obstacles' x, y, h [m] every OBSTACLE.track_dt from t = 0 (None: no tracked obstacle).
    intruders : ndarray (N, J, len(INTRUDER)), optional
        Further intruders (layout :data:`~losca.core.engine.INTRUDER`), a row's up to the first NaN ``x``
        (None: the obstacle alone).
    """

    __repr__ = compact_repr

    law: LawChoice
    x0: np.ndarray
    run: np.ndarray
    uav: np.ndarray
    obstacle: np.ndarray
    switch: np.ndarray
    sensor: np.ndarray
    params: np.ndarray
    schedule_t: np.ndarray
    schedule_w: np.ndarray
    n_steps: int
    seeds: np.ndarray
    track: np.ndarray | None = None
    intruders: np.ndarray | None = None

    def __len__(self) -> int:
        return self.x0.shape[0]

    def rows(self, which) -> Batch:
        """The encounters ``which`` (a slice or index array) of this batch."""
        arrays = {name: getattr(self, name)[which] for name in _ROW_FIELDS if getattr(self, name) is not None}
        return replace(self, **arrays)

    def with_law(self, law: LawChoice | str) -> Batch:
        """The same encounters flown with ``law`` (a :class:`LawChoice` or its text, ``"biased:beta=0.5"``;
        its parameters in every row)."""
        law = as_law_choice(law, ParameterError)
        return replace(self, law=law, params=np.tile(law.row(), (len(self), 1)))

    @property
    def dt(self) -> np.ndarray:
        """Control periods [s], one per encounter."""
        return self.run[:, RUN.dt]


_ROW_FIELDS = ("x0", "run", "uav", "obstacle", "switch", "sensor", "params", "schedule_t", "schedule_w", "seeds", "track", "intruders")


@dataclass(frozen=True, eq=False)
class Flown:
    """What :func:`fly` returns.

    Parameters
    ----------
    summaries : ndarray (N, len(SUMMARY))
        Per-encounter summaries (layout :data:`~losca.core.engine.SUMMARY`).
    finals : ndarray (N, len(STATE))
        The state at the last step flown [m, rad].
    records : ndarray (N, n_steps + 1, len(RECORD)) or None
        Time series when asked for (columns :data:`~losca.core.engine.RECORD_COLUMNS`).
    distances : ndarray (N, 1 + J)
        Minimum distance to the obstacle and to each further intruder [m] (NaN past a row's count).
    """

    __repr__ = compact_repr

    summaries: np.ndarray
    finals: np.ndarray
    records: np.ndarray | None
    distances: np.ndarray

    def series(self, j: int = 0) -> dict[str, np.ndarray]:
        """Encounter ``j``'s recorded time series by column name, up to the last step flown."""
        steps = int(self.summaries[j, SUMMARY.steps])
        return {name: self.records[j, : steps + 1, k].copy() for k, name in enumerate(RECORD_COLUMNS)}


def fly(batch: Batch, threads: int | None = None, record: bool = False, kernel: str = "auto") -> Flown:
    """Fly every encounter of ``batch`` in parallel (``threads`` threads; default all).

    Parameters
    ----------
    batch : Batch
        Lowered encounters.
    threads : int, optional
        Threads, 1 to :func:`available_threads`.
    record : bool
        Record every encounter's time series at the control rate (memory: N (n_steps + 1) 22 floats).
    kernel : {"auto", "shared", "specialised"}
        The compiled kernel to fly: the one every law shares, one specialised to the batch's law, or
        (auto) the specialised one where it is compiled in this process or in numba's cache, else the
        shared one until the law has flown :data:`SPECIALISE_AFTER` encounter-steps with its switch able
        to turn on in this process. The bits are the same.

    Returns
    -------
    Flown
        Summaries (layout :data:`~losca.core.engine.SUMMARY`), final states and records.
    """
    check_batch(batch)
    if kernel not in KERNELS:
        raise ParameterError(f"kernel must be one of {', '.join(KERNELS)} (got {kernel!r})")
    threads = available_threads() if threads is None else check_integer("threads", threads, 1, available_threads(), THREADS_LIMIT)
    record = check_flag("record", record)
    n = len(batch)
    if record and n * (batch.n_steps + 1) * len(RECORD) * 8 > RECORD_MEMORY_LIMIT:
        need = n * (batch.n_steps + 1) * len(RECORD) * 8 / 2**30
        raise ParameterError(
            f"recording {n} run(s) of {batch.n_steps} control periods needs {need:.3g} GiB (limit {RECORD_MEMORY_LIMIT / 2**30:g} GiB);"
            " shorten simulation.horizon or lower simulation.control_rate"
        )
    which = (batch.law.key, batch.intruders is None)
    _FLOWN[which] = _FLOWN.get(which, 0) + int(np.count_nonzero(batch.switch[:, SWITCH.mode] != NEVER)) * batch.n_steps
    arguments = _kernel_arguments(batch, record)
    specialised = kernel == "specialised" or (kernel == "auto" and (_FLOWN[which] >= SPECIALISE_AFTER or _specialised_at_hand(batch, arguments)))
    entry, law = compiled_kernel(batch, specialised, arguments)
    try:
        _fly_slices(entry, law, arguments, n, threads)
        step_raised = False
    except LawStepError:
        step_raised = True
    except CommandNaNError as refused:
        raise LoscaError(f"law {batch.law.label!r} {refused}") from None
    if step_raised:
        _raise_from_the_law(batch, record, threads)
    *_, records, summaries, finals, distances = arguments
    return Flown(summaries, finals, records if record else None, distances)


def _specialised_at_hand(batch: Batch, arguments: tuple) -> bool:
    """Whether the kernel specialised to ``batch``'s law is compiled in this process or in numba's cache
    (the paper law's ships with the package): then it is flown at once, since loading it costs what
    loading the shared one does. numba's cache is asked once per law in a process, and not where the
    kernel is compiled here already."""
    which = (batch.law.key, batch.intruders is None)
    if which in _ENTRY_POINTS:
        return True
    if which not in _AT_HAND:
        _AT_HAND[which] = entry_at_hand(simulate_batch, *law_arguments(batch.law.key, True), *arguments, literal_first=True)
    return _AT_HAND[which]


def _raise_from_the_law(batch: Batch, record: bool, threads: int) -> NoReturn:
    """Fly ``batch`` through the kernel specialised to its law, whose step raised in the shared kernel:
    the law's command is inlined there, so its own exception comes out, as a specialised flight's would."""
    arguments = _kernel_arguments(batch, record)
    entry, law = compiled_kernel(batch, True, arguments)
    _fly_slices(entry, law, arguments, len(batch), threads)
    raise LoscaError(f"law {batch.law.label!r}: its command raised in the shared kernel, but not inlined in its own kernel")


def entry_point(dispatcher, *arguments, literal_first: bool = False):
    """:func:`~losca.core.dispatch.compiled_entry`, a damaged numba cache reported as a :class:`~losca.errors.LoscaError`."""
    try:
        return compiled_entry(dispatcher, *arguments, literal_first=literal_first)
    except KernelCacheError as exc:
        raise LoscaError(str(exc)) from None


def law_arguments(key: str, specialised: bool = False) -> tuple:
    """The kernels' first three arguments for the law ``key``: the address of its step (compiled or loaded
    at the first call in a process), or with ``specialised`` the key itself (for a kernel specialised to
    the law); its intruders rule; its initial memory row (for a step, the step's status after it:
    :data:`~losca.core.dispatch.STEP_SIGNATURE`)."""
    law = KERNEL_LAWS[key]
    if specialised:
        return key, law.rule, np.array(law.memory, dtype=np.float64)
    return law_address(key), law.rule, np.array((*law.memory, 0.0))


def compiled_kernel(batch: Batch, specialised: bool, arguments: tuple | None = None) -> tuple:
    """The compiled batch kernel for ``batch`` (shared by every law, or ``specialised`` to its law),
    compiled or loaded from numba's cache if need be, without flying, and the law's arguments for it
    (:func:`law_arguments`); ``arguments``: :func:`_kernel_arguments` of the batch, when at hand."""
    with law_compiles(batch.law.law):
        law = law_arguments(batch.law.key, specialised)
        which = (batch.law.key if specialised else None, batch.intruders is None)
        if which not in _ENTRY_POINTS:
            arguments = _kernel_arguments(batch.rows(slice(0, 1)), False) if arguments is None else arguments
            _ENTRY_POINTS[which] = entry_point(simulate_batch, *law, *arguments, literal_first=specialised)
    return _ENTRY_POINTS[which], law


@contextmanager
def law_compiles(law: Law):
    """Compile what flies ``law`` (its step, a kernel): where numba cannot type it and the law's command
    breaks the law interface (:func:`~losca.flight.laws.contract_problem`), a :class:`LoscaError` that
    names the law and the reason; any other typing error is numba's own, raised as it is."""
    try:
        yield
    except numba.core.errors.TypingError:
        problem = contract_problem(law)
        if problem is None:
            raise
        raise LoscaError(f"law {law.name!r}: {problem}") from None


def check_batch(batch) -> None:
    """Refuse a batch whose arrays the kernel would read out of bounds (it checks nothing): each row group
    (N, its layout's width), the law's parameter row, the schedules, seeds, track and intruders; and one
    with a NaN in a row group, the parameters or the track (only the schedules and intruders are NaN
    padded), a state that is not finite, or a negative sensor latency or frame period, which would fly a
    meaningless run to a minimum distance that looks safe."""
    if not isinstance(batch, Batch):
        raise ParameterError(f"batch must be a Batch (lower_scenario, or evaluation.encounters.lower) (got {type(batch).__name__})")
    n, m = len(batch), np.shape(batch.schedule_t)[-1]
    shapes = {"x0": (n, len(STATE)), "run": (n, len(RUN)), "uav": (n, len(UAV)), "obstacle": (n, len(OBSTACLE)),
              "switch": (n, len(SWITCH)), "sensor": (n, len(SENSOR)), "params": (n, len(batch.law.law.params)),
              "schedule_t": (n, m), "schedule_w": (n, m), "seeds": (n,), "track": (n, "K", 3), "intruders": (n, "J", len(INTRUDER))}  # fmt: skip
    for name, shape in shapes.items():
        value = getattr(batch, name)
        if value is None and name in ("track", "intruders"):
            continue
        got = np.shape(value)
        if len(got) != len(shape) or any(isinstance(want, int) and want != size for want, size in zip(shape, got)):
            raise ParameterError(f"batch.{name} must have shape ({', '.join(map(str, shape))}{',' * (len(shape) == 1)}) (got {got})")
    check_integer("batch.n_steps", batch.n_steps, 0)
    columns = {"x0": STATE._fields, "run": RUN._fields, "uav": UAV._fields, "obstacle": OBSTACLE._fields,
               "switch": SWITCH._fields, "sensor": SENSOR._fields, "params": tuple(batch.law.law.params)}  # fmt: skip
    for name, fields in columns.items():
        values = np.asarray(getattr(batch, name), dtype=np.float64)
        wrong = ~np.isfinite(values) if name == "x0" else np.isnan(values)
        if wrong.any():
            row, column = np.argwhere(wrong)[0]
            must = "finite" if name == "x0" else "a number, not NaN"
            raise ParameterError(f"batch.{name}[{row}] ({fields[column]}) must be {must} (got {float(values[row, column])})")
    sensor = np.asarray(batch.sensor, dtype=np.float64)
    for column in (SENSOR.latency, SENSOR.frame_dt):
        negative = np.flatnonzero(sensor[:, column] < 0.0)
        if negative.size:
            row = negative[0]
            raise ParameterError(f"batch.sensor[{row}] ({SENSOR._fields[column]}) must be >= 0 s (got {float(sensor[row, column])})")
    missing = np.argwhere(np.isnan(np.asarray(batch.track, dtype=np.float64))) if batch.track is not None else ()
    if len(missing):
        raise ParameterError(f"batch.track must hold numbers, not NaN (row {int(missing[0][0])})")
    if np.any(batch.obstacle[:, OBSTACLE.kind] == OBSTACLE_TRACK) and (batch.track is None or np.shape(batch.track)[1] < 2):
        raise ParameterError("batch.track must hold at least 2 samples per row where an obstacle flies a track (OBSTACLE_TRACK)")


def _kernel_arguments(batch: Batch, record: bool) -> tuple:
    """:func:`~losca.core.engine.simulate_batch`'s arguments for ``batch`` after the law's three
    (:func:`law_arguments`): one row per encounter, its outputs allocated (not filled)."""
    n = len(batch)
    intruders = None if batch.intruders is None else np.ascontiguousarray(batch.intruders, dtype=np.float64).reshape(n, -1, len(INTRUDER))
    return (
        *(np.ascontiguousarray(getattr(batch, name), dtype=np.float64) for name in ("x0", "run", "uav", "obstacle", "switch", "sensor")),
        np.ascontiguousarray(batch.params, dtype=np.float64).reshape(n, -1),
        np.ascontiguousarray(batch.schedule_t, dtype=np.float64).reshape(n, -1),
        np.ascontiguousarray(batch.schedule_w, dtype=np.float64).reshape(n, -1),
        np.zeros((n, 0, 3)) if batch.track is None else np.ascontiguousarray(batch.track, dtype=np.float64).reshape(n, -1, 3),
        intruders,
        int(batch.n_steps),
        np.zeros(n),
        np.ascontiguousarray(batch.seeds, dtype=np.uint64),
        np.empty((n, batch.n_steps + 1 if record else 0, len(RECORD))),
        np.empty((n, len(SUMMARY))),
        np.empty((n, len(STATE))),
        np.empty((n, 1 + (0 if intruders is None else intruders.shape[1]))),
    )


def _fly_slices(entry, law: tuple, arguments: tuple, n: int, threads: int) -> None:
    """Fly rows [0, n) of ``arguments`` with the law's arguments ``law`` on ``threads`` threads, each taking the next free slice (the
    kernel releases the GIL; rows are independent, so the bits do not depend on who flies which).
    An error or Ctrl-C stops every thread after the slice it is flying."""
    if threads == 1 or n == 1:
        entry(*law, *arguments)
        return
    size = max(1, min(MAX_CHUNK, math.ceil(n / (threads * CHUNKS_PER_THREAD))))
    starts = iter(range(0, n, size))
    stop = threading.Event()

    def fly_free_slices() -> None:
        try:
            for start in starts:
                if stop.is_set():
                    return
                rows = slice(start, min(start + size, n))
                entry(*law, *(a[rows] if isinstance(a, np.ndarray) else a for a in arguments))
        except BaseException:
            stop.set()
            raise

    workers = min(threads, math.ceil(n / size))
    with ThreadPoolExecutor(workers) as pool:
        try:
            for done in [pool.submit(fly_free_slices) for _ in range(workers)]:
                done.result()
        except BaseException:
            stop.set()
            raise


@dataclass(frozen=True, eq=False)
class BatchSummary:
    """Per-encounter results of one batch, each an array with one value per encounter.

    Parameters
    ----------
    min_distance : ndarray
        Minimum distance [m].
    time_of_min_distance : ndarray
        Its time [s].
    time_in_avoidance : ndarray
        Time with the switch on [s].
    duration : ndarray
        Time flown (shorter after an early stop) [s].
    max_deviation : ndarray
        Largest cross-track deviation from the nominal path [m].
    path_length : ndarray
        Path length flown [m].
    extra_path_length : ndarray
        Path flown less the progress along a straight nominal path [m] (NaN: curved path).
    first_detection : ndarray
        First switch-on time [s] (inf: never).
    steps : ndarray of int
        Control steps flown.
    holds : ndarray of int
        Holds integrated one by one (a coasted stretch is one hold: at most ``steps``).
    nmac, lowc : ndarray of bool
        Whether the NMAC cylinder was entered and well clear lost (False where not evaluated).
    vertical_separation : ndarray
        Vertical separation at the minimum distance [m].
    min_distance_each : ndarray (N, 1 + J)
        Minimum distance to the obstacle (column 0) and to each further intruder [m] (NaN past a row's count).
    first_nmac_intruder : ndarray of int
        The intruder whose NMAC cylinder was entered first (0: the obstacle; -1: none, or the spec does
        not evaluate the cylinder).
    """

    __repr__ = compact_repr

    min_distance: np.ndarray
    time_of_min_distance: np.ndarray
    time_in_avoidance: np.ndarray
    duration: np.ndarray
    max_deviation: np.ndarray
    path_length: np.ndarray
    extra_path_length: np.ndarray
    first_detection: np.ndarray
    steps: np.ndarray
    holds: np.ndarray
    nmac: np.ndarray
    lowc: np.ndarray
    vertical_separation: np.ndarray
    min_distance_each: np.ndarray
    first_nmac_intruder: np.ndarray


def run_batch(batch: Batch, threads: int | None = None, kernel: str = "auto") -> BatchSummary:
    """Fly ``batch`` (see :func:`fly`) and return its per-encounter results by name.

    Parameters
    ----------
    batch : Batch
        Lowered encounters.
    threads : int, optional
        Threads (default all).
    kernel : {"auto", "shared", "specialised"}
        The compiled kernel (:func:`fly`).

    Returns
    -------
    BatchSummary
    """
    flown = fly(batch, threads, kernel=kernel)
    s = flown.summaries
    dt = batch.dt
    steps = s[:, SUMMARY.steps]
    return BatchSummary(
        min_distance=s[:, SUMMARY.min_distance].copy(),
        time_of_min_distance=s[:, SUMMARY.time_of_min_distance].copy(),
        time_in_avoidance=s[:, SUMMARY.steps_on] * dt,
        duration=steps * dt,
        max_deviation=s[:, SUMMARY.max_deviation].copy(),
        path_length=s[:, SUMMARY.path_length].copy(),
        extra_path_length=s[:, SUMMARY.extra_path].copy(),
        first_detection=s[:, SUMMARY.first_on].copy(),
        steps=steps.astype(np.int64),
        holds=s[:, SUMMARY.holds].astype(np.int64),
        nmac=s[:, SUMMARY.nmac] != 0.0,
        lowc=s[:, SUMMARY.lowc] != 0.0,
        vertical_separation=s[:, SUMMARY.vertical_separation].copy(),
        min_distance_each=flown.distances,
        first_nmac_intruder=s[:, SUMMARY.first_nmac_intruder].astype(np.int64),
    )
