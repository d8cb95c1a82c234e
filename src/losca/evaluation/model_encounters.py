"""Encounters from an MIT LL encounter model, paired with the losca UAV as the MIT LL pairing tool pairs
two uncorrelated tracks, with importance weights.

For each encounter:

1. An intruder track is sampled from the model (:func:`losca.mitll.sample_tracks`), 1 Hz, for the
   whole horizon. The ownship is the losca UAV on its nominal task, level at an altitude drawn from
   ``ownship_altitude``.
2. **Vertical miss by rejection**: dh = h_intruder(t_CPA) - h_ownship is accepted with probability
   a(dh) = p_bin / max p of the ``vertical_miss`` proposal (0 outside its edges); weight 1 / a.
3. **Relative heading** uniform, accepted with probability |v_rel| / max |v_rel| (horizontal speeds
   and vertical rates at t_CPA), redrawn for the same track until accepted: encounters are drawn in
   proportion to how often they occur.
4. **Horizontal miss** from the piecewise-uniform ``horizontal_miss`` proposal q; the nominal miss is
   uniform on its outer edges [-H, H]; weight (1 / 2H) / q(hmd).
5. **Placement**: the track is rotated about its t_CPA point to the drawn heading and translated so that
   at t_CPA it lies hmd from the UAV, perpendicular to the relative velocity (+: on its left); the
   straight-line CPA is then at t_CPA. Altitudes are kept.
6. **Re-check** on the sampled tracks (the intruder manoeuvres): the realised miss must stay within
   ``max_hmd_shift`` of |hmd| and the vertical miss there within ``max_vmd_shift`` of |dh|, or the
   encounter is drawn again (the pairing tool's 500 ft / 20 ft).
7. **Weight** w = vrel_norm * hmd_w * vmd_w, vrel_norm = the mean |v_rel| over uniform headings,
   (2 / pi) sqrt(A) E(m), A = (v1 + v2)^2 + dh_rate^2, m = 4 v1 v2 / A (``weight_formula = "exact"``).
   The MIT LL tool computes 4 sqrt(A) E(sqrt(m)) (``"upstream"``: the parameter passed as the modulus,
   no 1 / (2 pi)); the constant cancels in every ratio, the modulus does not.

Every probability of such a campaign is a weighted mean and every risk ratio a ratio of weighted sums.
"""

from __future__ import annotations

import math
from functools import lru_cache
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field, model_validator
from scipy.special import ellipe

from ..core import libm
from ..errors import LoscaError
from ..mitll import BUILTIN_MODELS, load_model, sample_tracks
from ..mitll.tracks import FOOT
from ..spec import MAX_RANGE, Spec
from ..wellclear import load_configuration
from .distributions import Distribution

__all__ = ["ModelEncounterSpec", "Proposal", "WellClearSpec", "draw_model_encounters", "relative_speed_norm"]

MAX_ROUNDS = 1000
"""Candidate rounds (and heading redraws) before a spec is declared unable to produce encounters."""


class Proposal(Spec):
    """A piecewise-uniform distribution: bin ``edges`` [m] and each bin's relative ``proportions``."""

    edges: list[float] = Field(min_length=2, max_length=64)
    proportions: list[float] = Field(min_length=1, max_length=63)

    @model_validator(mode="after")
    def _shape(self) -> Proposal:
        if any(b <= a for a, b in zip(self.edges, self.edges[1:])):
            raise ValueError(f"proposal edges must increase strictly (got {self.edges})")
        if len(self.proportions) != len(self.edges) - 1:
            raise ValueError(f"a proposal needs one proportion per bin ({len(self.edges) - 1}; got {len(self.proportions)})")
        if any(not (p > 0.0 and math.isfinite(p)) for p in self.proportions):
            raise ValueError(f"proposal proportions must be finite and > 0 (got {self.proportions})")
        if any(abs(e) > MAX_RANGE for e in self.edges):
            raise ValueError(f"proposal edges must lie within +-{MAX_RANGE:g} m")
        return self

    def _bin(self, x: np.ndarray) -> np.ndarray:
        edges = np.asarray(self.edges)
        k = np.searchsorted(edges, x, side="right") - 1
        return np.where((x >= edges[0]) & (x < edges[-1]), k, -1)

    def draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        p = np.asarray(self.proportions)
        edges = np.asarray(self.edges)
        k = np.minimum(np.searchsorted(np.cumsum(p) / p.sum(), rng.random(n), side="right"), p.size - 1)
        return edges[k] + (edges[k + 1] - edges[k]) * rng.random(n)

    def density(self, x: np.ndarray) -> np.ndarray:
        p = np.asarray(self.proportions)
        k = self._bin(x)
        widths = np.diff(self.edges)
        return np.where(k >= 0, p[np.maximum(k, 0)] / p.sum() / widths[np.maximum(k, 0)], 0.0)

    def acceptance(self, x: np.ndarray) -> np.ndarray:
        p = np.asarray(self.proportions)
        k = self._bin(x)
        return np.where(k >= 0, p[np.maximum(k, 0)] / p.max(), 0.0)


class NmacVolume(Spec):
    """The NMAC cylinder: horizontal < ``horizontal`` and vertical < ``vertical`` [m] (500 ft, 100 ft)."""

    horizontal: float = Field(default=500 * FOOT, gt=0.0, le=MAX_RANGE)
    vertical: float = Field(default=100 * FOOT, gt=0.0, le=MAX_RANGE)


class WellClearSpec(Spec):
    """The well-clear definition: the corrective level's detector of ``alerter`` in a DAIDALUS
    ``configuration`` (bundled name or path). The default is DO-365B's non-cooperative DWC:
    DTHR 2200 ft, ZTHR 450 ft, TTHR 0, TCOA 0."""

    configuration: str = "DO_365B_no_SUM"
    alerter: str = "DWC_Non_Coop"

    def thresholds(self) -> tuple[float, float, float, float]:
        """DTHR, ZTHR [m], TTHR, TCOA [s]."""
        return _thresholds(self.configuration, self.alerter)


@lru_cache(maxsize=8)
def _thresholds(configuration: str, alerter: str) -> tuple[float, float, float, float]:
    config = load_configuration(configuration)
    names = [a.name for a in config.alerters]
    if alerter not in names:
        raise LoscaError(f"encounter.well_clear.alerter {alerter!r} is not in {configuration} (alerters: {', '.join(names)})")
    det = config.corrective_detector(names.index(alerter) + 1)
    return det.dthr, det.zthr, det.tthr, det.tcoa


class ModelEncounterSpec(Spec):
    """Encounters from an MIT LL encounter model (see the module docstring).

    Attributes
    ----------
    model : str
        A bundled model (``fwse``, ``fwme``, ``rotorcraft``, ``uncor``) or a model file's path.
    conditioning : {"markov", "upstream"}
        How the transition network is conditioned (:func:`losca.mitll.sample_tracks`).
    weight_formula : {"exact", "upstream"}
        The relative-speed weight (module docstring, step 7).
    time_to_cpa : float
        Time of the unavoided straight-line CPA [s].
    ownship_altitude : distribution
        The UAV's flight altitude [m].
    horizontal_miss, vertical_miss : Proposal
        HMD proposal [m] (its outer edges bound the nominal uniform miss, symmetric) and VMD
        acceptance proportions [m].
    detection_range : distribution
        The camera's detection range [m] (slant).
    max_hmd_shift, max_vmd_shift : float
        Re-check tolerances [m].
    nmac : NmacVolume
        The NMAC cylinder [m].
    well_clear : WellClearSpec
        The loss-of-well-clear definition.
    """

    model: str = Field(min_length=1, max_length=4096)
    conditioning: Literal["markov", "upstream"] = "markov"
    weight_formula: Literal["exact", "upstream"] = "exact"
    time_to_cpa: float = Field(gt=0.0, le=3600.0)
    ownship_altitude: Distribution
    horizontal_miss: Proposal
    vertical_miss: Proposal
    detection_range: Distribution
    max_hmd_shift: float = Field(default=500 * FOOT, gt=0.0, le=MAX_RANGE)
    max_vmd_shift: float = Field(default=20 * FOOT, gt=0.0, le=MAX_RANGE)
    nmac: NmacVolume = NmacVolume()
    well_clear: WellClearSpec = WellClearSpec()

    @model_validator(mode="after")
    def _domains(self) -> ModelEncounterSpec:
        edges = self.horizontal_miss.edges
        if not math.isclose(edges[0], -edges[-1], rel_tol=1e-12):
            raise ValueError(f"encounter.horizontal_miss edges must be symmetric about 0 (got {edges[0]:g} .. {edges[-1]:g})")
        if self.detection_range.bounds()[0] <= 0.0:
            raise ValueError("encounter.detection_range must be drawn from values > 0")
        if self.ownship_altitude.bounds()[0] < 0.0:
            raise ValueError("encounter.ownship_altitude must be drawn from values >= 0")
        return self

    @property
    def max_hmd(self) -> float:
        return self.horizontal_miss.edges[-1]


def model_file(name: str):
    """The parsed model ``name`` (bundled or a path), read again only when the file changes."""
    path = Path(name)
    if name not in BUILTIN_MODELS and path.is_file():
        stat = path.stat()
        return _parsed(str(path.resolve()), stat.st_mtime_ns, stat.st_size)
    return _parsed(name, 0, 0)


@lru_cache(maxsize=8)
def _parsed(name: str, mtime_ns: int, size: int):
    return load_model(name)


def relative_speed_norm(v1, v2, vertical_rate, formula: str = "exact"):
    """Mean relative speed over uniform relative headings [m/s] (any consistent unit), or the MIT LL
    tool's version of it (``formula="upstream"``: 4 sqrt(A) E(sqrt(m)))."""
    v1, v2, dh = (np.asarray(x, dtype=float) for x in (v1, v2, vertical_rate))
    a = (v1 + v2) ** 2 + dh**2
    m = np.where(a > 0, 4.0 * v1 * v2 / np.where(a > 0, a, 1.0), 0.0)
    if formula == "upstream":
        return 4.0 * np.sqrt(a) * ellipe(np.sqrt(m))
    return 2.0 / math.pi * np.sqrt(a) * ellipe(m)


def _segment(track: np.ndarray, t: float):
    k = min(int(math.floor(t)), track.shape[1] - 2)
    f = t - k
    step = track[:, k + 1] - track[:, k]
    return track[:, k] + f * step, step


def _candidates(spec, model, n: int, horizon: int, rng: np.random.Generator, own: np.ndarray, ownship: np.ndarray) -> dict:
    """``n`` candidate encounters; ``own`` is the UAV at t_CPA, ``ownship`` at every whole second (x, y, psi, speed)."""
    e = spec.encounter
    tracks = sample_tracks(model, n, horizon, rng, conditioning=e.conditioning)
    track = np.stack([tracks.x, tracks.y, tracks.h], axis=-1)
    tcpa = e.time_to_cpa
    at_cpa, step = _segment(track, tcpa)
    v2 = np.hypot(step[:, 0], step[:, 1])
    rate2 = step[:, 2]
    h_own = e.ownship_altitude.draw(rng, n)
    dh = at_cpa[:, 2] - h_own
    acceptance = e.vertical_miss.acceptance(dh)
    accept_v = rng.random(n) < acceptance
    v1 = own[3]
    vmax = np.sqrt((v1 + v2) ** 2 + rate2**2)
    relative = np.empty(n)
    pending = np.arange(n)
    for _ in range(MAX_ROUNDS):
        if pending.size == 0:
            break
        psi = rng.uniform(-math.pi, math.pi, pending.size)
        vrel = np.sqrt(np.maximum(v1**2 + v2[pending] ** 2 - 2 * v1 * v2[pending] * libm.cos(psi) + rate2[pending] ** 2, 0.0))
        ok = rng.random(pending.size) * vmax[pending] < vrel
        relative[pending[ok]] = psi[ok]
        pending = pending[~ok]
    else:
        raise LoscaError(f"{spec.id}: relative headings keep being rejected after {MAX_ROUNDS} rounds")
    hmd = e.horizontal_miss.draw(rng, n)
    detection = e.detection_range.draw(rng, n)
    hmd_w = (1.0 / (2.0 * e.max_hmd)) / e.horizontal_miss.density(hmd)
    with np.errstate(divide="ignore"):
        vmd_w = 1.0 / acceptance
    weight = relative_speed_norm(v1, v2, rate2, e.weight_formula) * hmd_w * vmd_w

    psi_o = own[2] + relative
    alpha = psi_o - libm.arctan2(step[:, 1], step[:, 0])
    ca, sa = libm.cos(alpha)[:, None], libm.sin(alpha)[:, None]
    dx = track[:, :, 0] - at_cpa[:, None, 0]
    dy = track[:, :, 1] - at_cpa[:, None, 1]
    vo = v2[:, None] * np.column_stack([libm.cos(psi_o), libm.sin(psi_o)])
    vr = v1 * np.array([math.cos(own[2]), math.sin(own[2])])
    rel = vo - vr
    norm = np.hypot(rel[:, 0], rel[:, 1])
    parallel = norm < 1e-9
    rel[parallel] = vr
    norm = np.hypot(rel[:, 0], rel[:, 1])
    left = np.column_stack([-rel[:, 1], rel[:, 0]]) / norm[:, None]
    centre = own[:2] + hmd[:, None] * left
    placed = np.empty_like(track)
    placed[:, :, 0] = centre[:, None, 0] + ca * dx - sa * dy
    placed[:, :, 1] = centre[:, None, 1] + sa * dx + ca * dy
    placed[:, :, 2] = track[:, :, 2]

    a = placed[:, :-1, :2] - ownship[None, :-1, :2]
    b = placed[:, 1:, :2] - ownship[None, 1:, :2]
    chord = b - a
    cc = chord[..., 0] * chord[..., 0] + chord[..., 1] * chord[..., 1]
    frac = np.clip(-(a[..., 0] * chord[..., 0] + a[..., 1] * chord[..., 1]) / np.where(cc > 0, cc, 1.0), 0.0, 1.0)
    closest = a + frac[..., None] * chord
    dist = np.hypot(closest[..., 0], closest[..., 1])
    k = np.argmin(dist, axis=1)
    rows = np.arange(n)
    hmd_real = dist[rows, k]
    z = placed[rows, k, 2] + frac[rows, k] * (placed[rows, k + 1, 2] - placed[rows, k, 2]) - h_own
    accept_cpa = (np.abs(hmd_real - np.abs(hmd)) < e.max_hmd_shift) & (np.abs(np.abs(z) - np.abs(dh)) < e.max_vmd_shift)
    return {
        "accepted": accept_v & accept_cpa,
        "track": placed,
        "miss_distance": hmd,
        "relative_heading": libm.wrapped(relative),
        "obstacle_speed": v2,
        "detection_range": detection,
        "weight": weight,
        "ownship_altitude": h_own,
        "vertical_miss": dh,
        "intruder_vertical_rate": rate2,
    }


def draw_model_encounters(spec, rng: np.random.Generator, n: int, nominal) -> dict:
    """``n`` accepted encounters of a model spec, in a fixed order from ``rng``.

    Parameters
    ----------
    spec : CampaignSpec
        A campaign whose ``encounter`` is a :class:`ModelEncounterSpec`.
    rng : numpy.random.Generator
        The shard's generator.
    n : int
        Encounters.
    nominal : callable
        times [s] -> (k, 4) UAV x, y, psi, speed on its nominal task.

    Returns
    -------
    dict of str to ndarray
        ``track`` (n, horizon + 1, 3) [m] and one value per encounter of the draw columns.
    """
    model = model_file(spec.encounter.model)
    horizon = int(round(spec.simulation.horizon))
    parts: list[dict] = []
    own = nominal(np.array([spec.encounter.time_to_cpa]))[0]
    ownship = nominal(np.arange(horizon + 1, dtype=float))
    need = n
    for _ in range(MAX_ROUNDS):
        if need <= 0:
            break
        found = _candidates(spec, model, 2 * need + 16, horizon, rng, own, ownship)
        keep = np.flatnonzero(found.pop("accepted"))[:need]
        parts.append({name: value[keep] for name, value in found.items()})
        need -= keep.size
    else:
        raise LoscaError(
            f"{spec.id}: fewer than {n} encounters accepted after {MAX_ROUNDS} rounds; widen encounter.vertical_miss"
            " or encounter.max_hmd_shift, or bring encounter.ownship_altitude nearer the model's altitudes"
        )
    if not parts:
        return {name: np.empty((0, horizon + 1, 3)) if name == "track" else np.empty(0) for name in _NAMES}
    return {name: np.concatenate([p[name] for p in parts]) for name in parts[0]}


_NAMES = (
    "track", "miss_distance", "relative_heading", "obstacle_speed", "detection_range", "weight", "ownship_altitude",
    "vertical_miss", "intruder_vertical_rate",
)  # fmt: skip
