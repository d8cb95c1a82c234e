"""The encounter model: campaign specs, seeded draws of CPA parameters, and their lowering to kernels.

An encounter is drawn by the closest-point-of-approach parameters of its *unavoided* straight-line
geometry: time to CPA, horizontal miss distance (signed: + puts the obstacle on the left of the relative
velocity), obstacle speed, obstacle heading relative to the UAV's heading at CPA, and the detection
range. The obstacle's initial state is that geometry extrapolated back to t = 0; a manoeuvring obstacle
then follows its drawn turn schedule, a pursuer its pursuit laws, so their realised unavoided miss differs
from the drawn one (both are recorded).

A spec whose ``[encounter]`` names a ``model`` draws MIT LL encounter-model intruders instead
(:mod:`losca.evaluation.model_encounters`): 3-D sampled tracks, importance weights, NMAC and
loss-of-well-clear metrics.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Literal, Union

import numpy as np
from pydantic import Discriminator, Field, Tag, model_validator

from .. import defaults as D
from ..core import engine as K
from ..core import libm, switching
from ..core.geometry import wrap_angle
from ..core.kinematics import propagate_arc
from ..errors import ParameterError, check_flag, check_integer
from ..flight.engine import Batch, fly
from ..flight.laws import LawChoice
from ..flight.lowering import guidance_rows, initial_states, intruder_rows, obstacle_rows, run_rows, uav_rows
from ..flight.sensors import SensorSpec
from ..reprs import compact_repr
from ..scenarios import load_document
from ..scenarios.schema import AvoidanceSpec, SimulationSpec, UavSpec
from ..spec import (
    MAX_ANGLE,
    MAX_DURATION,
    MAX_RANGE,
    MAX_SPEED,
    Distance,
    Gain,
    Spec,
    Speed,
    TurnRateBound,
    check_steps,
    validate,
)
from .distributions import Distribution
from .model_encounters import ModelEncounterSpec, draw_model_encounters, model_file

__all__ = ["CampaignSpec", "EncounterDraws", "builtin_campaign_ids", "draw_encounters", "load_campaign_spec", "lower"]


class IntruderCount(Spec):
    """How many intruders an encounter has, the obstacle included: uniform on the integers ``low`` to ``high``."""

    low: int = Field(ge=1, le=K.MAX_INTRUDERS)
    high: int = Field(ge=1, le=K.MAX_INTRUDERS)

    @model_validator(mode="after")
    def _order(self) -> IntruderCount:
        if self.low > self.high:
            raise ValueError(f"encounter.intruders.low must be <= encounter.intruders.high (got {self.low} > {self.high})")
        return self


class EncounterSpec(Spec):
    """Distributions of the unavoided encounter's CPA parameters and of the detection range; with
    ``intruders``, every further intruder draws its own CPA parameters from the same distributions."""

    time_to_cpa: Distribution
    miss_distance: Distribution
    relative_heading: Distribution
    obstacle_speed: Distribution
    detection_range: Distribution
    intruders: IntruderCount | None = None

    @model_validator(mode="after")
    def _domains(self) -> EncounterSpec:
        domains = (
            ("time_to_cpa", 0.0, MAX_DURATION), ("obstacle_speed", 0.0, MAX_SPEED), ("detection_range", 1e-9, MAX_RANGE),
            ("miss_distance", -MAX_RANGE, MAX_RANGE), ("relative_heading", -MAX_ANGLE, MAX_ANGLE),
        )  # fmt: skip
        for name, lowest, highest in domains:
            low, high = getattr(self, name).bounds()
            if low < lowest:
                raise ValueError(f"encounter.{name} must be drawn from values >= {lowest:g} (lower bound {low:g})")
            if high > highest:
                raise ValueError(f"encounter.{name} must be drawn from values <= {highest:g} (upper bound {high:g})")
        return self


class StraightBehaviour(Spec):
    """The obstacle flies straight at its drawn speed and heading."""

    kind: Literal["straight"]


class RandomTurnsBehaviour(Spec):
    """Piecewise-constant turns: ``segments`` turns, each held for a drawn duration, from a drawn start time."""

    kind: Literal["random-turns"]
    segments: int = Field(ge=1, le=64)
    start: Distribution
    duration: Distribution
    turn_rate_max: TurnRateBound = D.TURN_RATE_MAX

    @model_validator(mode="after")
    def _domains(self) -> RandomTurnsBehaviour:
        if self.start.bounds()[0] < 0 or self.duration.bounds()[0] <= 0:
            raise ValueError("obstacle.start must be drawn from values >= 0 and obstacle.duration from values > 0")
        return self


class PursuerBehaviour(Spec):
    """The attacker laws of Section 4.2; the drawn obstacle speed is its speed ceiling."""

    kind: Literal["pursuer"]
    speed_min: Speed = 0.0
    turn_rate_max: TurnRateBound = D.TURN_RATE_MAX
    eta_v: Gain = 10.0
    eta_omega: Gain = 10.0


Behaviour = Annotated[Union[StraightBehaviour, RandomTurnsBehaviour, PursuerBehaviour], Field(discriminator="kind")]


class CampaignSimulation(SimulationSpec):
    """Horizon and controller rate; the early stop (past CPA, range opening beyond the release range) and a
    collision distance below which a run stops."""

    early_stop: bool = True
    collision_distance: Distance = 0.0


class CampaignAvoidance(AvoidanceSpec):
    """The ``[avoidance]`` block of scenarios (law, params, sensor, coast_time, threat_rate) with the
    campaign's switch: on at the first valid bearing within the drawn detection range, latched or
    released once no bearing is valid (the sensor loses the target beyond ``release_factor`` times the
    detection range)."""

    latched: bool = True
    release_factor: float = Field(default=1.0, ge=1.0, le=100.0, allow_inf_nan=False)


class Bins(Spec):
    """Bin edges of the summary's tables by obstacle speed [m/s] and detection range [m]."""

    obstacle_speed: list[float] = Field(default=[0.0, 8.0, 16.0, 24.0, 32.0], min_length=2)
    detection_range: list[float] = Field(default=[500.0, 1000.0, 1500.0, 2000.0], min_length=2)

    @model_validator(mode="after")
    def _increasing(self) -> Bins:
        for name in ("obstacle_speed", "detection_range"):
            edges = getattr(self, name)
            if any(b <= a for a, b in zip(edges, edges[1:])):
                raise ValueError(f"bins.{name} must increase strictly (got {edges})")
        return self


def _encounter_kind(value) -> str:
    """The union's tag; capitalised, like a class name, so that an error's key path (``spec._location``) leaves it out."""
    if isinstance(value, dict):
        return "ModelEncounterSpec" if "model" in value else "EncounterSpec"
    return "ModelEncounterSpec" if isinstance(value, ModelEncounterSpec) else "EncounterSpec"


Encounters = Annotated[
    Union[Annotated[EncounterSpec, Tag("EncounterSpec")], Annotated[ModelEncounterSpec, Tag("ModelEncounterSpec")]],
    Discriminator(_encounter_kind),
]


class CampaignSpec(Spec):
    """A campaign: the UAV and its law, the encounter distributions, the obstacle behaviour.

    Attributes
    ----------
    id : str
        Versioned id (``my-campaign-v1``).
    title, description : str
        Text for reports.
    nmac_distance : float
        NMAC: minimum distance below this [m].
    shard_size : int
        Encounters per shard.
    simulation : CampaignSimulation
        Horizon [s], control rate [Hz], early stop, collision distance [m].
    uav : UavSpec
        The UAV and its task.
    avoidance : CampaignAvoidance
        Law, params, sensor, coast time, threat rate, latching, release factor.
    encounter : EncounterSpec or ModelEncounterSpec
        Distributions of the unavoided CPA geometry and the detection range, or an MIT LL encounter
        model with its pairing (a ``model`` key).
    obstacle : StraightBehaviour or RandomTurnsBehaviour or PursuerBehaviour or None
        What the obstacle does (not for an encounter model: its intruder flies its sampled track).
    bins : Bins
        Bin edges of the by-speed [m/s] and by-range [m] tables.
    """

    id: str = Field(pattern=r"^[a-z0-9][a-z0-9-]*-v[0-9]+$")
    title: str = ""
    description: str = ""
    nmac_distance: Annotated[float, Field(gt=0, le=MAX_RANGE)] = D.SAFETY_DISTANCE
    shard_size: int = Field(default=10_000, ge=1, le=1_000_000)
    simulation: CampaignSimulation
    uav: UavSpec
    avoidance: CampaignAvoidance
    encounter: Encounters
    obstacle: Behaviour | None = None
    bins: Bins = Bins()

    @model_validator(mode="after")
    def _horizon(self) -> CampaignSpec:
        horizon = self.simulation.horizon
        if self.from_model:
            if self.obstacle is not None:
                raise ValueError("obstacle: the intruder of an encounter-model spec flies its sampled track; remove [obstacle]")
            if horizon != round(horizon) or horizon > 3600:
                raise ValueError(f"simulation.horizon of an encounter-model spec must be whole seconds, at most 3600 (got {horizon:g})")
            if not (self.simulation.control_rate * 1.0).is_integer():
                raise ValueError(
                    f"simulation.control_rate of an encounter-model spec must be a whole number of Hz, so that the 1 s track samples"
                    f" fall on control steps (got {self.simulation.control_rate:g})"
                )
            high = self.encounter.time_to_cpa
            if high >= horizon:
                raise ValueError(f"encounter.time_to_cpa must be below simulation.horizon (got {high:g} >= {horizon:g})")
        else:
            if self.obstacle is None:
                raise ValueError("obstacle: missing ([obstacle] with kind straight, random-turns or pursuer)")
            if self.encounter.intruders is not None and self.obstacle.kind != "straight":
                raise ValueError(f"encounter.intruders needs obstacle.kind = 'straight' (got {self.obstacle.kind!r}): further intruders fly straight")
            high = self.encounter.time_to_cpa.bounds()[1]
            if high > horizon:
                raise ValueError(f"encounter.time_to_cpa must stay within simulation.horizon (upper bound {high:g} > {horizon:g})")
        check_steps(horizon, self.simulation.control_rate)
        return self

    def nmac(self, result) -> np.ndarray:
        """NMAC of each flown encounter (a :class:`~losca.flight.engine.BatchSummary`): the kernel's
        cylinder test for encounter models, the minimum distance below ``nmac_distance`` otherwise."""
        return result.nmac if self.from_model else result.min_distance < self.nmac_distance

    def lowc(self, result) -> np.ndarray | None:
        """Loss of well clear of each flown encounter (None where the spec does not evaluate it)."""
        return result.lowc if self.from_model else None

    @property
    def encounter_model(self):
        """The parsed MIT LL model of an encounter-model spec (:class:`losca.mitll.EncounterModel`)."""
        return model_file(self.encounter.model)

    @property
    def from_model(self) -> bool:
        """Whether the encounters come from an MIT LL encounter model (weighted, 3-D, with well clear)."""
        return isinstance(self.encounter, ModelEncounterSpec)

    @property
    def n_steps(self) -> int:
        return round(self.simulation.horizon * self.simulation.control_rate)


def campaign_from_dict(data: dict, source: str = "<dict>") -> CampaignSpec:
    return validate(CampaignSpec, data, source)


def builtin_campaign_ids() -> list[str]:
    """Ids of the built-in campaign specs, sorted."""
    from ..scenarios import _builtin_files

    return sorted(_builtin_files("campaigns"))


def load_campaign_spec(name: str | Path) -> CampaignSpec:
    """Load a built-in campaign spec by id, or any campaign TOML file by path.

    Parameters
    ----------
    name : str or Path
        A built-in id or a path.

    Returns
    -------
    CampaignSpec
    """
    return load_document(name, "campaigns", campaign_from_dict, "campaign spec")


@dataclass(frozen=True, eq=False)
class EncounterDraws:
    """One shard's draws, one value per encounter.

    Parameters
    ----------
    index : ndarray of int
        Global encounter numbers.
    time_to_cpa : ndarray
        Unavoided time to CPA [s].
    miss_distance : ndarray
        Signed unavoided miss distance [m] (+: obstacle on the left of the relative velocity).
    relative_heading : ndarray
        Obstacle heading relative to the UAV's at CPA [rad].
    obstacle_speed : ndarray
        [m/s].
    detection_range : ndarray
        [m].
    weight : ndarray
        Importance weights (1 for these specs).
    schedule_t, schedule_w : ndarray (n, M)
        Turn schedules [s], [rad/s], NaN padded.
    seeds : ndarray of uint64
        Each encounter's sensor stream.
    track : ndarray (n, K, 3), optional
        Encounter-model intruders' sampled tracks [m], 1 s apart from t = 0.
    intruders : ndarray (n, J, 4), optional
        Further intruders' time to CPA [s], signed miss distance [m], relative heading [rad] and speed
        [m/s], NaN past each encounter's count (``extra["intruders"]``, the obstacle included).
    extra : dict, optional
        Further per-encounter columns (encounter models: ``ownship_altitude`` [m], ``vertical_miss``
        (intruder minus UAV at t_CPA) [m], ``intruder_vertical_rate`` [m/s]).
    """

    __repr__ = compact_repr

    index: np.ndarray
    time_to_cpa: np.ndarray
    miss_distance: np.ndarray
    relative_heading: np.ndarray
    obstacle_speed: np.ndarray
    detection_range: np.ndarray
    weight: np.ndarray
    schedule_t: np.ndarray  # (n, M), NaN padded
    schedule_w: np.ndarray
    seeds: np.ndarray  # (n,) uint64
    track: np.ndarray | None = None
    intruders: np.ndarray | None = None
    extra: dict | None = None

    COLUMNS = ("index", "time_to_cpa", "miss_distance", "relative_heading", "obstacle_speed", "detection_range", "weight")

    def columns(self) -> dict[str, np.ndarray]:
        return {**{name: getattr(self, name) for name in self.COLUMNS}, **(self.extra or {})}


def check_draws(spec, sensor, n) -> int:
    """What flying ``n`` paired encounters of ``spec`` with ``sensor`` (None: the spec's) needs of them, as
    :func:`~losca.evaluation.compare.compare_laws` and :func:`~losca.evaluation.hindsight.hindsight_bound`
    take them: ``n`` back as an int, or a :class:`~losca.errors.ParameterError` naming the argument."""
    if not isinstance(spec, CampaignSpec):
        raise ParameterError(f"spec must be a CampaignSpec (load_campaign_spec) (got {type(spec).__name__})")
    if sensor is not None and not isinstance(sensor, SensorSpec):
        raise ParameterError(f"sensor must be None (the spec's) or a SensorSpec (sensor_profile) (got {type(sensor).__name__} {sensor!r})")
    return check_integer("n", n, 1)


def draw_encounters(spec: CampaignSpec, rng: np.random.Generator, first_index: int, n: int) -> EncounterDraws:
    """Draw ``n`` encounters in a fixed order from ``rng`` (same generator state, same bits).

    Parameters
    ----------
    spec : CampaignSpec
        The distributions.
    rng : numpy.random.Generator
        The shard's generator (:func:`losca.seeds.generator`).
    first_index : int
        Global number of the first encounter.
    n : int
        Encounters.

    Returns
    -------
    EncounterDraws
    """
    check_integer("n", n, 0)
    if spec.from_model:
        return _draw_from_model(spec, rng, first_index, n)
    e = spec.encounter
    tcpa = e.time_to_cpa.draw(rng, n)
    miss = e.miss_distance.draw(rng, n)
    heading = _wrapped(e.relative_heading.draw(rng, n))
    speed = e.obstacle_speed.draw(rng, n)
    radius = e.detection_range.draw(rng, n)
    behaviour = spec.obstacle
    if behaviour.kind == "random-turns":
        m = behaviour.segments
        start = behaviour.start.draw(rng, n)
        durations = behaviour.duration.draw(rng, n * m).reshape(n, m)
        rates = rng.uniform(-behaviour.turn_rate_max, behaviour.turn_rate_max, (n, m))
        times = start[:, None] + np.concatenate([np.zeros((n, 1)), np.cumsum(durations, axis=1)], axis=1)
        schedule_t = times
        schedule_w = np.concatenate([rates, np.zeros((n, 1))], axis=1)
    else:
        schedule_t = schedule_w = np.zeros((n, 0))
    seeds = rng.integers(0, np.iinfo(np.int64).max, n, dtype=np.int64).astype(np.uint64)
    intruders, extra = None, None
    if e.intruders is not None:
        count = rng.integers(e.intruders.low, e.intruders.high + 1, n)
        further = e.intruders.high - 1
        intruders = np.column_stack(
            [e.time_to_cpa.draw(rng, n * further), e.miss_distance.draw(rng, n * further),
             _wrapped(e.relative_heading.draw(rng, n * further)), e.obstacle_speed.draw(rng, n * further)]
        ).reshape(n, further, 4)  # fmt: skip
        intruders[np.arange(further)[None, :] >= (count - 1)[:, None]] = np.nan
        extra = {"intruders": count}
    return EncounterDraws(
        index=np.arange(first_index, first_index + n, dtype=np.int64),
        time_to_cpa=tcpa,
        miss_distance=miss,
        relative_heading=heading,
        obstacle_speed=speed,
        detection_range=radius,
        weight=np.ones(n),
        schedule_t=schedule_t,
        schedule_w=schedule_w,
        seeds=seeds,
        intruders=intruders,
        extra=extra,
    )


def _wrapped(angles: np.ndarray) -> np.ndarray:
    return np.vectorize(wrap_angle, otypes=[float])(angles) if angles.size else np.empty(0)


def _draw_from_model(spec: CampaignSpec, rng: np.random.Generator, first_index: int, n: int) -> EncounterDraws:
    drawn = draw_model_encounters(spec, rng, n, lambda times: nominal_states(spec, times))
    return EncounterDraws(
        index=np.arange(first_index, first_index + n, dtype=np.int64),
        time_to_cpa=np.full(n, spec.encounter.time_to_cpa),
        miss_distance=drawn["miss_distance"],
        relative_heading=drawn["relative_heading"],
        obstacle_speed=drawn["obstacle_speed"],
        detection_range=drawn["detection_range"],
        weight=drawn["weight"],
        schedule_t=np.zeros((n, 0)),
        schedule_w=np.zeros((n, 0)),
        seeds=rng.integers(0, np.iinfo(np.int64).max, n, dtype=np.int64).astype(np.uint64),
        track=drawn["track"],
        extra={name: drawn[name] for name in ("ownship_altitude", "vertical_miss", "intruder_vertical_rate")},
    )


def _nominal_record(spec: CampaignSpec) -> tuple[np.ndarray, float]:
    """The UAV's unavoided nominal task over the horizon, recorded (the obstacle static, far away)."""
    uav, state, path = uav_rows(spec.uav, 1)
    guidance = guidance_rows(None, 1, switch=None, law=spec.avoidance.law_choice)
    x0 = initial_states({**state, "x_o": 1e12, "y_o": 1e12}, 1)
    batch = Batch(
        guidance.law, x0, run_rows(spec.simulation.control_rate, path, 1), uav, obstacle_rows(K.OBSTACLE_STATIC, 1),
        guidance.switch, guidance.sensor, guidance.params, np.zeros((1, 0)), np.zeros((1, 0)), spec.n_steps, np.zeros(1, dtype=np.uint64),
    )  # fmt: skip
    return fly(batch, threads=1, record=True).records[0], 1.0 / spec.simulation.control_rate


_COL = {name: k for k, name in enumerate(K.RECORD_COLUMNS)}


def nominal_states(spec: CampaignSpec, times: np.ndarray) -> np.ndarray:
    """UAV state (x, y, psi) and speed on its unavoided nominal task at ``times``, shape (n, 4).

    Flown once by the kernel; each time is reached from the preceding sample by the exact hold."""
    record, dt = _nominal_record(spec)
    i = np.minimum(np.floor(times / dt).astype(np.int64), spec.n_steps)
    rest = times - i * dt
    rows = record[i]
    speed = rows[:, _COL["v_r"]]
    arcs = np.vectorize(propagate_arc, otypes=[float, float, float])(
        rows[:, _COL["x_r"]], rows[:, _COL["y_r"]], rows[:, _COL["psi_r"]], speed, rows[:, _COL["omega_r"]], rest
    )
    return np.column_stack([*arcs, speed])


def lower(
    spec: CampaignSpec, draws: EncounterDraws, avoidance: bool, law: LawChoice | None = None, sensor: SensorSpec | None = None
) -> Batch:
    """The batch of ``draws``, lowered by the same functions as a scenario (:mod:`losca.flight.lowering`).

    Parameters
    ----------
    spec : CampaignSpec
        The campaign.
    draws : EncounterDraws
        The encounters.
    avoidance : bool
        True: the spec's law and sensor; False: the unavoided arm (law ``none``).
    law : LawChoice, optional
        Overrides the spec's law.
    sensor : SensorSpec, optional
        Overrides the spec's sensor.

    Returns
    -------
    Batch
    """
    avoidance = check_flag("avoidance", avoidance)
    n = draws.index.shape[0]
    avo = spec.avoidance
    uav, state, path = uav_rows(spec.uav, n)
    switch = {"mode": switching.DETECTION, "t_on": 0.0, "t_off": 0.0, "latched": 1.0 if avo.latched else 0.0}
    guidance = guidance_rows(
        avo, n, switch=switch if avoidance else None, acquire_range=draws.detection_range,
        release_range=draws.detection_range * avo.release_factor, law=law if avoidance else None, sensor=sensor,
    )  # fmt: skip
    if spec.from_model:
        return _lower_model(spec, draws, uav, state, path, guidance)
    behaviour = spec.obstacle
    if behaviour.kind == "pursuer":
        obstacle = obstacle_rows(
            K.OBSTACLE_ATTACKER, n, speed=draws.obstacle_speed, speed_min=np.minimum(behaviour.speed_min, draws.obstacle_speed),
            speed_max=draws.obstacle_speed, turn_rate_max=behaviour.turn_rate_max, eta_v=behaviour.eta_v, eta_omega=behaviour.eta_omega,
        )  # fmt: skip
    else:
        kind = K.OBSTACLE_TURN_SCHEDULE if behaviour.kind == "random-turns" else K.OBSTACLE_STRAIGHT
        obstacle = obstacle_rows(kind, n, speed=draws.obstacle_speed)
    sim = spec.simulation
    latest_cpa = draws.time_to_cpa if draws.intruders is None else np.fmax(draws.time_to_cpa, np.nanmax(draws.intruders[:, :, 0], axis=1, initial=0.0))
    stop = {"stop_distance": sim.collision_distance}
    if sim.early_stop and behaviour.kind != "pursuer":
        last_turn = draws.schedule_t[:, -1] if draws.schedule_t.shape[1] else 0.0
        stop.update(stop_range=draws.detection_range * avo.release_factor, stop_after=np.maximum(latest_cpa, last_turn))
    if draws.intruders is not None:
        stop.update(nmac=(spec.nmac_distance, np.inf))
    run = run_rows(sim.control_rate, path, n, **stop)
    start_o, psi_o = _start_of(spec, draws.time_to_cpa, draws.miss_distance, draws.relative_heading, draws.obstacle_speed)
    x0 = initial_states({**state, "x_o": start_o[:, 0], "y_o": start_o[:, 1], "psi_o": psi_o}, n)
    intruders = None
    if draws.intruders is not None:
        tcpa, miss, heading, speed = (draws.intruders[:, :, k].ravel() for k in range(4))
        present = ~np.isnan(tcpa)
        xy = np.full((tcpa.size, 2), np.nan)
        psi = np.full(tcpa.size, np.nan)
        xy[present], psi[present] = _start_of(spec, tcpa[present], miss[present], heading[present], speed[present])
        shape = draws.intruders.shape[:2]
        intruders = intruder_rows(xy[:, 0].reshape(shape), xy[:, 1].reshape(shape), psi.reshape(shape), speed.reshape(shape), obstacle[:, K.OBSTACLE.altitude, None])
    return Batch(
        guidance.law, x0, run, uav, obstacle, guidance.switch, guidance.sensor, guidance.params,
        draws.schedule_t, draws.schedule_w, spec.n_steps, draws.seeds, intruders=intruders,
    )


def _start_of(spec: CampaignSpec, tcpa: np.ndarray, miss: np.ndarray, relative_heading: np.ndarray, speed: np.ndarray):
    """Initial positions (n, 2) [m] and headings [rad] of straight intruders whose unavoided CPA with the UAV's
    nominal track is at ``tcpa`` [s] with signed ``miss`` [m] (+: on the left of the relative velocity)."""
    at_cpa = nominal_states(spec, tcpa)
    psi_r = at_cpa[:, 2]
    v_r = at_cpa[:, 3:4] * np.column_stack([libm.cos(psi_r), libm.sin(psi_r)])
    psi_o = _wrapped(psi_r + relative_heading)
    v_o = speed[:, None] * np.column_stack([libm.cos(psi_o), libm.sin(psi_o)])
    rel = v_o - v_r
    norm = np.hypot(rel[:, 0], rel[:, 1])
    parallel = norm < 1e-9
    rel[parallel] = v_r[parallel]
    norm = np.where(parallel, np.hypot(rel[:, 0], rel[:, 1]), norm)
    left = np.column_stack([-rel[:, 1], rel[:, 0]]) / np.where(norm > 0, norm, 1.0)[:, None]
    at_cpa_o = at_cpa[:, :2] + miss[:, None] * left
    return at_cpa_o - v_o * tcpa[:, None], psi_o


def _lower_model(spec: CampaignSpec, draws: EncounterDraws, uav: np.ndarray, state: dict, path: dict, guidance) -> Batch:
    """Encounter-model draws as a batch: the intruder a tracked obstacle, the UAV level at its drawn
    altitude, NMAC and well clear evaluated on every hold; early stop past t_CPA once the range opens
    beyond both the release range and twice DTHR."""
    n = draws.index.shape[0]
    e = spec.encounter
    uav = uav.copy()
    uav[:, K.UAV.altitude] = draws.extra["ownship_altitude"]
    obstacle = obstacle_rows(K.OBSTACLE_TRACK, n, track_dt=1.0)
    thresholds = e.well_clear.thresholds()
    stop = {}
    if spec.simulation.early_stop:
        stop = {"stop_range": np.maximum(draws.detection_range * spec.avoidance.release_factor, 2.0 * thresholds[0]), "stop_after": draws.time_to_cpa}
    run = run_rows(
        spec.simulation.control_rate, path, n, stop_distance=spec.simulation.collision_distance,
        nmac=(e.nmac.horizontal, e.nmac.vertical), well_clear=thresholds, **stop,
    )  # fmt: skip
    first = draws.track[:, 0, :]
    step = draws.track[:, 1, :] - first
    x0 = initial_states({**state, "x_o": first[:, 0], "y_o": first[:, 1], "psi_o": libm.arctan2(step[:, 1], step[:, 0])}, n)
    return Batch(
        guidance.law, x0, run, uav, obstacle, guidance.switch, guidance.sensor, guidance.params,
        draws.schedule_t, draws.schedule_w, spec.n_steps, draws.seeds, draws.track,
    )  # fmt: skip
