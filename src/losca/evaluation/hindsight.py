"""The hindsight bound: how much of a spec's risk any avoidance could remove, by the best manoeuvre chosen after the fact.

For every encounter the bound flies a family of open-loop manoeuvres (law ``turn``: a full-rate turn
to either side for each of :data:`DURATIONS`, then the heading reached is held), each begun when the
sensor first delivers the intruder (the switch turns on, as for every law), and keeps the best: the
encounter counts as an NMAC only if the unavoided run and every manoeuvre of the family are NMACs. It
is a full-information figure (the choice uses the whole future): an upper bound on the risk ratio of
the best avoidance begun at the sensor's first sight, since a cleverer manoeuvre may do better still,
and not a floor under any law. Its risk ratio is what a LOS-only law's risk ratio is measured against,
beside the full-information baselines (``losca bound SPEC``).
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import check_numbers
from ..flight.engine import run_batch
from ..flight.laws import make_law
from ..flight.sensors import SensorSpec
from ..reprs import compact_repr
from ..seeds import BOOTSTRAP_KEY, generator
from ..spec import MAX_DURATION
from .encounters import CampaignSpec, check_draws, draw_encounters, lower
from .metrics import ContributionCounts, add_binned, risk_estimate

__all__ = ["DURATIONS", "HindsightResult", "fly_family", "hindsight_bound"]

DURATIONS = (2.0, 4.0, 7.0, 10.0, 14.0, 20.0, 30.0, 1e4)
"""Turn durations of the family [s] (1e4: turning until the switch releases)."""

SIDES = ("left", "right")


@dataclass(frozen=True)
class HindsightResult:
    """The bound and each manoeuvre of the family alone, on the same draws.

    Parameters
    ----------
    spec, sensor : str
        Spec id and sensor profile name.
    n, seed : int
        Paired encounters and the seed of their draws (the draws of ``losca campaign`` and ``losca compare``).
    bound : dict
        Risk estimate of the best manoeuvre per encounter (risk ratio with CI; ``induced_nmac`` is 0 by
        construction, since the unavoided run is one of the choices), plus ``by_obstacle_speed``.
    manoeuvres : dict of str to dict
        Each manoeuvre's own risk estimate, keyed by its law label (``turn:side=left:duration=10.0``).
    """

    __repr__ = compact_repr

    spec: str
    sensor: str
    n: int
    seed: int
    bound: dict
    manoeuvres: dict

    def to_dict(self) -> dict:
        return {"spec": self.spec, "sensor": self.sensor, "n": self.n, "seed": self.seed, "bound": self.bound, "manoeuvres": self.manoeuvres}


def fly_family(spec: CampaignSpec, draws, sensor: SensorSpec | None = None, durations=DURATIONS, threads: int | None = None):
    """Fly every manoeuvre of the family on ``draws``, in order: each side of :data:`SIDES`, each duration.

    Parameters
    ----------
    spec : CampaignSpec
        The spec the draws come from.
    draws : EncounterDraws
        The encounters (:func:`~losca.evaluation.encounters.draw_encounters`).
    sensor : SensorSpec or None
        When the switch turns on; None: the spec's sensor.
    durations : sequence of float
        Turn durations [s].
    threads : int, optional
        Threads.

    Yields
    ------
    (LawChoice, BatchSummary)
        The manoeuvre (law ``turn``) and its flown batch.
    """
    for side in SIDES:
        for duration in durations:
            law = make_law("turn", side=side, duration=float(duration))
            yield law, run_batch(lower(spec, draws, True, law, sensor), threads)


def hindsight_bound(
    spec: CampaignSpec, sensor: SensorSpec | None, n: int, seed: int, durations=DURATIONS, threads: int | None = None, progress=None
) -> HindsightResult:
    """Fly every manoeuvre of the family on ``n`` paired encounters of ``spec`` and keep, per encounter, the best.

    Parameters
    ----------
    spec : CampaignSpec
        The encounters (drawn as ``losca campaign`` draws them: the same seed gives the same encounters).
    sensor : SensorSpec or None
        When the switch turns on (the sensor's first delivery); None: the spec's sensor.
    n : int
        Paired encounters.
    seed : int
        Seed of the draws.
    durations : sequence of float
        Turn durations of the family [s], each flown to both sides.
    threads : int, optional
        Threads.
    progress : callable, optional
        Called with the encounter-manoeuvre pairs flown so far (of ``n * 2 * len(durations)``).

    Returns
    -------
    HindsightResult
    """
    n = check_draws(spec, sensor, n)
    durations = tuple(float(d) for d in check_numbers("durations", durations, 1e-3, MAX_DURATION))
    sensor = sensor if sensor is not None else spec.avoidance.sensor_spec
    bound = ContributionCounts()
    by_speed = [ContributionCounts() for _ in spec.bins.obstacle_speed[:-1]]
    each: dict[str, ContributionCounts] = {}
    size = spec.shard_size
    flown = 0
    for j in range((n + size - 1) // size):
        count = min(size, n - j * size)
        draws = draw_encounters(spec, generator(seed, j), j * size, count)
        unavoided = spec.nmac(run_batch(lower(spec, draws, False), threads))
        best = unavoided.copy()
        for law, result in fly_family(spec, draws, sensor, durations, threads):
            nmac = spec.nmac(result)
            each.setdefault(law.label, ContributionCounts()).add(nmac, unavoided, draws.weight)
            best &= nmac
            flown += count
            if progress:
                progress(flown)
        bound.add(best, unavoided, draws.weight)
        add_binned(by_speed, spec.bins.obstacle_speed, draws.obstacle_speed, draws.weight, (best, unavoided, None, None))
    edges = spec.bins.obstacle_speed
    summary = {
        **risk_estimate(bound, generator(seed, BOOTSTRAP_KEY, 5)).to_dict(),
        "by_obstacle_speed": [
            {"low": lo, "high": hi, **risk_estimate(group, generator(seed, BOOTSTRAP_KEY, 6, b)).to_dict()}
            for b, (group, lo, hi) in enumerate(zip(by_speed, edges, edges[1:]))
        ],
    }
    manoeuvres = {label: risk_estimate(c, generator(seed, BOOTSTRAP_KEY, 7, k)).to_dict() for k, (label, c) in enumerate(each.items())}
    return HindsightResult(spec.id, sensor.name, n, seed, summary, manoeuvres)
