"""Seeded track sampling from an MIT LL encounter model, vectorised over tracks.

1. **Initial network**, variables in topological order: each bin is drawn from the column of its count
   table selected by the parents' bins (counts plus a constant prior, used directly as unnormalised
   weights: draw u in (0, 1], take the first bin whose cumulative weight reaches u times the total).
   The geographic domain and the airspace class are preset (mainland USA, "other" airspace), as the
   MIT LL pairing tool does. A draw whose airspeed does not exceed its vertical rate is redrawn.
2. **Transition network**, every second: each ``X(t+1)`` is drawn from its table given its parents'
   *current* bins (the Markov chain the model describes; ``conditioning="upstream"`` reproduces the
   MIT LL sampler since v1.4, which conditions every second on the *initial* bins when no ``(t+1)``
   variable has a ``(t+1)`` parent), then ``X(t) <- X(t+1)``.
3. **De-discretisation**: a value is drawn uniformly inside its bin when the bin changes, and, with
   probability ``resample_rates`` per second, again inside the same bin. A bin straddling zero gives
   exactly 0. The altitude is drawn uniformly inside its altitude-layer bin.
4. **Integration** at 1 Hz, explicit Euler with the old speed and heading (the MIT LL ``sample2track``
   model): the track is exactly piecewise linear in position between whole seconds. Start at the
   origin with heading 0. A track that goes below ground or leaves the model's airspeed range is
   redrawn.

Output in SI on losca's axes: x east, y north, h up [m]; heading [rad] counter-clockwise from x,
wrapped to (-pi, pi]; a positive model turn rate (a right turn) is a negative ``turn_rate``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..core import libm
from ..core.bayesnet import transition_walk
from ..errors import LoscaError, ParameterError, check_integer, check_number
from .model import EncounterModel

__all__ = ["KNOT", "FOOT", "FOOT_PER_MINUTE", "TRACK_COLUMNS", "Tracks", "sample_initial", "sample_tracks"]

KNOT = 1852.0 / 3600.0
"""One knot [m/s]."""
FOOT = 0.3048
"""One foot [m]."""
FOOT_PER_MINUTE = FOOT / 60.0
"""One foot per minute [m/s]."""

PRESET = {"G": 1, "A": 4}
"""Preset categorical codes (1-based): mainland USA, airspace 'other' (the pairing tool's)."""

TRACK_COLUMNS = ("track", "t", "x", "y", "h", "speed", "heading", "vertical_rate", "turn_rate")
"""Columns of a written track table: track number, time [s], east, north, altitude [m], airspeed
[m/s], heading [rad], vertical rate [m/s], turn rate [rad/s]."""

MAX_ROUNDS = 200
"""Redraw rounds before a model is declared unable to produce valid tracks."""

_LABELS = {"L": "L", "v": "v", "vdot": "\\dot v", "hdot": "\\dot h", "psidot": "\\dot \\psi"}


@dataclass(frozen=True, eq=False)
class Tracks:
    """Sampled tracks, one row per track, one column per whole second 0..duration.

    Attributes
    ----------
    t : ndarray (T+1,)
        Times [s].
    x, y, h : ndarray (n, T+1)
        East, north, altitude [m].
    speed : ndarray (n, T+1)
        Airspeed [m/s].
    heading : ndarray (n, T+1)
        Heading [rad], counter-clockwise from east, wrapped to (-pi, pi].
    vertical_rate, turn_rate : ndarray (n, T+1)
        Rates held from each second to the next [m/s], [rad/s].
    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    h: np.ndarray
    speed: np.ndarray
    heading: np.ndarray
    vertical_rate: np.ndarray
    turn_rate: np.ndarray

    def __len__(self) -> int:
        return self.x.shape[0]

    def columns(self, first_track: int = 0) -> dict[str, np.ndarray]:
        """The table :data:`TRACK_COLUMNS`: one row per track per second."""
        n, m = self.x.shape
        table = {"track": np.repeat(np.arange(first_track, first_track + n, dtype=np.int64), m), "t": np.tile(self.t, n)}
        for name in TRACK_COLUMNS[2:]:
            table[name] = getattr(self, name).reshape(-1)
        return table


def _cumulative(counts: np.ndarray, prior: float) -> np.ndarray:
    """(q, r) cumulative weights of an (r, q) count table."""
    return np.cumsum(counts.T + prior, axis=1)


def _draw(cumulative: np.ndarray, configuration: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    rows = cumulative[configuration]
    threshold = (1.0 - rng.random(configuration.shape[0])) * rows[:, -1]
    return np.minimum((rows < threshold[:, None]).sum(axis=1), rows.shape[1] - 1)


def _check_draw(model, n, rng, prior) -> None:
    if not isinstance(model, EncounterModel):
        raise ParameterError(f"model must be an EncounterModel (load_model) (got {type(model).__name__})")
    if not isinstance(rng, np.random.Generator):
        raise ParameterError(f"rng must be a numpy.random.Generator (got {type(rng).__name__})")
    check_integer("n", n, 0)
    check_number("prior", prior, 0.0, math.inf)


def sample_initial(model: EncounterModel, n: int, rng: np.random.Generator, prior: float = 0.0) -> np.ndarray:
    """Bins (0-based) of ``n`` draws of the initial network, shape (n, variables).

    Categorical variables named in :data:`PRESET` are preset (their parents are preset too).
    """
    _check_draw(model, n, rng, prior)
    net = model.initial
    values = np.zeros((n, len(net.labels)), dtype=np.int64)
    preset = {net.labels.index(k): v - 1 for k, v in PRESET.items() if k in net.labels}
    for i in net.order():
        if i in preset:
            values[:, i] = preset[i]
            continue
        values[:, i] = _draw(_cumulative(net.counts[i], prior), net.configuration(i, values), rng)
    return values


def _continuous(edges: np.ndarray | None, bins: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    u = rng.random(bins.shape[0])
    if edges is None:
        return bins + 1.0
    lo, hi = edges[bins], edges[bins + 1]
    value = lo + (hi - lo) * u
    return np.where((lo < 0.0) & (hi > 0.0), 0.0, value)


def sample_tracks(
    model: EncounterModel,
    n: int,
    duration: int,
    rng: np.random.Generator,
    *,
    conditioning: Literal["markov", "upstream"] = "markov",
    prior: float = 0.0,
) -> Tracks:
    """Draw ``n`` tracks of ``duration`` seconds from ``model``, in a fixed order from ``rng``.

    Parameters
    ----------
    model : EncounterModel
        The model (needs the variables L, v, \\dot v, \\dot h, \\dot \\psi).
    n : int
        Tracks (>= 0).
    duration : int
        Seconds (1 to 3600).
    rng : numpy.random.Generator
        The stream (same state, same bits).
    conditioning : {"markov", "upstream"}
        Condition each second's draw on the current bins (default) or on the initial ones (MIT LL since v1.4).
    prior : float
        Pseudo-count added to every cell of every table (>= 0; the MIT LL default and ours: 0).

    Returns
    -------
    Tracks
    """
    _check_draw(model, n, rng, prior)
    if isinstance(duration, bool) or not isinstance(duration, int) or not 1 <= duration <= 3600:
        raise ParameterError(f"duration must be a whole number of seconds in [1, 3600] (got {duration!r})")
    if conditioning not in ("markov", "upstream"):
        raise ParameterError(f"conditioning must be 'markov' or 'upstream' (got {conditioning!r})")
    index = {key: model.index(label) for key, label in _LABELS.items()}
    v_edges = model.boundaries[index["v"]]
    if v_edges is None or any(model.boundaries[index[k]] is None for k in ("L", "vdot", "hdot", "psidot")):
        raise LoscaError(f"{model.name}: L, v and the dynamic variables need bin edges, not '*'")
    pending = np.arange(n)
    out = {name: np.empty((n, duration + 1)) for name in ("x", "y", "h", "speed", "heading", "vertical_rate", "turn_rate")}
    for _ in range(MAX_ROUNDS):
        if pending.size == 0:
            break
        drawn = _sample_rows(model, pending.size, duration, rng, index, conditioning, prior)
        speed_ft_s = drawn["speed"] / FOOT
        bad = (drawn["h"] < 0.0).any(axis=1) | (speed_ft_s <= v_edges[0] * KNOT / FOOT).any(axis=1)
        bad |= (speed_ft_s >= v_edges[-1] * KNOT / FOOT).any(axis=1)
        good = ~bad
        for name in out:
            out[name][pending[good]] = drawn[name][good]
        pending = pending[bad]
    else:
        raise LoscaError(
            f"{model.name}: {pending.size} of {n} tracks still invalid after {MAX_ROUNDS} redraw rounds"
            " (below ground or outside the airspeed range); try a shorter duration"
        )
    return Tracks(t=np.arange(duration + 1, dtype=float), **out)


def _walk_tables(model: EncounterModel, prior: float) -> dict:
    """The transition network flattened for :func:`losca.core.bayesnet.transition_walk`."""
    tnet = model.transition
    nexts = [i for i in tnet.order() if tnet.counts[i] is not None]
    tables = [_cumulative(tnet.counts[i], prior) for i in nexts]
    width = max(len(tnet.parents[i]) for i in nexts)
    parents = np.full((len(nexts), width), -1, dtype=np.int64)
    for a, i in enumerate(nexts):
        parents[a, : len(tnet.parents[i])] = tnet.parents[i]
    sizes = np.array([t.shape[1] for t in tables], dtype=np.int64)
    offsets = np.concatenate([[0], np.cumsum([t.size for t in tables])[:-1]]).astype(np.int64)
    edge_list = [model.boundaries[origin] for origin, _, _ in model.dynamic]
    return {
        "nexts": np.array(nexts, dtype=np.int64),
        "parents": parents,
        "offsets": offsets,
        "sizes": sizes,
        "flat": np.concatenate([t.reshape(-1) for t in tables]),
        "bins": np.array(tnet.bins, dtype=np.int64),
        "dynamic": np.array(model.dynamic, dtype=np.int64).reshape(-1, 3),
        "rates": np.array([model.resample_rates[origin] for origin, _, _ in model.dynamic]),
        "edge_offsets": np.concatenate([[0], np.cumsum([e.size for e in edge_list])[:-1]]).astype(np.int64),
        "edges": np.concatenate(edge_list),
        "chained": any(p in nexts for i in nexts for p in tnet.parents[i]),
    }


def _sample_rows(model, n, duration, rng, index, conditioning, prior) -> dict[str, np.ndarray]:
    net = model.initial
    bins = np.empty((n, len(net.labels)), dtype=np.int64)
    values = np.empty(bins.shape)
    pending = np.arange(n)
    for _ in range(MAX_ROUNDS):
        if pending.size == 0:
            break
        b = sample_initial(model, pending.size, rng, prior)
        v = np.column_stack([_continuous(model.boundaries[i], b[:, i], rng) for i in range(b.shape[1])])
        ok = v[:, index["v"]] * KNOT > np.abs(v[:, index["hdot"]]) * FOOT_PER_MINUTE
        bins[pending[ok]] = b[ok]
        values[pending[ok]] = v[ok]
        pending = pending[~ok]
    else:
        raise LoscaError(f"{model.name}: initial draws keep a vertical rate above the airspeed after {MAX_ROUNDS} rounds")

    walk = _walk_tables(model, prior)
    state = np.zeros((n, len(model.transition.labels)), dtype=np.int64)
    state[:, : bins.shape[1]] = bins
    frozen = conditioning == "upstream" and not walk["chained"]
    origins = [origin for origin, _, _ in model.dynamic]
    uniforms = rng.random((duration, walk["nexts"].size + 2 * len(origins), n))
    walked = transition_walk(
        state, frozen, walk["nexts"], walk["parents"], walk["offsets"], walk["sizes"], walk["flat"], walk["bins"],
        walk["dynamic"], walk["rates"], walk["edge_offsets"], walk["edges"], np.ascontiguousarray(values[:, origins].T), uniforms,
    )  # fmt: skip
    dynamic_values = {origin: walked[d] for d, origin in enumerate(origins)}

    vdot = dynamic_values[index["vdot"]] * KNOT
    hdot = dynamic_values[index["hdot"]] * FOOT_PER_MINUTE
    omega = -np.deg2rad(dynamic_values[index["psidot"]])
    speed = values[:, index["v"]][:, None] * KNOT + np.concatenate([np.zeros((n, 1)), np.cumsum(vdot[:, :-1], axis=1)], axis=1)
    heading_raw = np.concatenate([np.zeros((n, 1)), np.cumsum(omega[:, :-1], axis=1)], axis=1)
    h = values[:, index["L"]][:, None] * FOOT + np.concatenate([np.zeros((n, 1)), np.cumsum(hdot[:, :-1], axis=1)], axis=1)
    step_x = speed[:, :-1] * libm.cos(heading_raw[:, :-1])
    step_y = speed[:, :-1] * libm.sin(heading_raw[:, :-1])
    zero = np.zeros((n, 1))
    x = np.concatenate([zero, np.cumsum(step_x, axis=1)], axis=1)
    y = np.concatenate([zero, np.cumsum(step_y, axis=1)], axis=1)
    heading = libm.wrapped(heading_raw)
    heading = np.where(heading <= -math.pi, math.pi, heading)
    return {"x": x, "y": y, "h": h, "speed": speed, "heading": heading, "vertical_rate": hdot, "turn_rate": omega}
