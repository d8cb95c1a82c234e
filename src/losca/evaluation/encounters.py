"""The encounter model: campaign specs, seeded draws of CPA parameters, and their lowering to kernels.

An encounter is drawn by the closest-point-of-approach parameters of its *unavoided* straight-line
geometry: time to CPA, horizontal miss distance (signed: + puts the obstacle on the left of the relative
velocity), obstacle speed, obstacle heading relative to the UAV's heading at CPA, and the detection
range. The obstacle's initial state is that geometry extrapolated back to t = 0; a manoeuvring obstacle
then follows its drawn turn schedule, a pursuer its pursuit laws, so their realised unavoided miss differs
from the drawn one (both are recorded).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Literal, Union

import numpy as np
from pydantic import Field, model_validator
from scipy.stats import truncnorm

from .. import defaults as D
from ..core import engine as K
from ..core import switching
from ..core.geometry import wrap_angle
from ..core.kinematics import propagate_arc
from ..flight.engine import Batch, fly
from ..flight.laws import LawChoice
from ..flight.lowering import guidance_rows, initial_states, obstacle_rows, run_rows, uav_rows
from ..flight.sensors import SensorSpec
from ..scenarios import load_document
from ..scenarios.schema import AvoidanceSpec, SimulationSpec, UavSpec
from ..spec import (
    MAX_ANGLE,
    MAX_DURATION,
    MAX_RANGE,
    MAX_SPEED,
    Distance,
    Gain,
    Positive,
    Spec,
    Speed,
    TurnRateBound,
    check_steps,
    validate,
)

__all__ = ["CampaignSpec", "EncounterDraws", "builtin_campaign_ids", "draw_encounters", "load_campaign_spec", "lower"]


class Constant(Spec):
    """Every encounter the same ``value``."""

    kind: Literal["constant"]
    value: float

    def draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        return np.full(n, self.value)

    def bounds(self) -> tuple[float, float]:
        return self.value, self.value


class Uniform(Spec):
    """Uniform on [``low``, ``high``]."""

    kind: Literal["uniform"]
    low: float
    high: float

    @model_validator(mode="after")
    def _order(self) -> Uniform:
        if self.low > self.high:
            raise ValueError(f"uniform distribution needs low <= high (got {self.low:g} > {self.high:g})")
        return self

    def draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        return rng.uniform(self.low, self.high, n)

    def bounds(self) -> tuple[float, float]:
        return self.low, self.high


class Normal(Spec):
    """Normal distribution truncated to [low, high]."""

    kind: Literal["normal"]
    mean: float
    std: Positive
    low: float = -math.inf
    high: float = math.inf
    model_config = Spec.model_config | {"allow_inf_nan": True}

    @model_validator(mode="after")
    def _order(self) -> Normal:
        if any(math.isnan(v) for v in (self.mean, self.std, self.low, self.high)) or not math.isfinite(self.mean):
            raise ValueError("normal distribution parameters must be numbers (mean finite)")
        if self.low >= self.high:
            raise ValueError(f"normal distribution needs low < high (got {self.low:g} >= {self.high:g})")
        return self

    def draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        a, b = (self.low - self.mean) / self.std, (self.high - self.mean) / self.std
        return truncnorm.rvs(a, b, loc=self.mean, scale=self.std, size=n, random_state=rng)

    def bounds(self) -> tuple[float, float]:
        return self.low, self.high


Distribution = Annotated[Union[Constant, Uniform, Normal], Field(discriminator="kind")]


class EncounterSpec(Spec):
    """Distributions of the unavoided encounter's CPA parameters and of the detection range."""

    time_to_cpa: Distribution
    miss_distance: Distribution
    relative_heading: Distribution
    obstacle_speed: Distribution
    detection_range: Distribution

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
    encounter : EncounterSpec
        Distributions of the unavoided CPA geometry and the detection range.
    obstacle : StraightBehaviour or RandomTurnsBehaviour or PursuerBehaviour
        What the obstacle does.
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
    encounter: EncounterSpec
    obstacle: Behaviour
    bins: Bins = Bins()

    @model_validator(mode="after")
    def _horizon(self) -> CampaignSpec:
        high = self.encounter.time_to_cpa.bounds()[1]
        if high > self.simulation.horizon:
            raise ValueError(
                f"encounter.time_to_cpa must stay within simulation.horizon (upper bound {high:g} > {self.simulation.horizon:g})"
            )
        check_steps(self.simulation.horizon, self.simulation.control_rate)
        return self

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
    """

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

    COLUMNS = ("index", "time_to_cpa", "miss_distance", "relative_heading", "obstacle_speed", "detection_range", "weight")

    def columns(self) -> dict[str, np.ndarray]:
        return {name: getattr(self, name) for name in self.COLUMNS}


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
    e = spec.encounter
    tcpa = e.time_to_cpa.draw(rng, n)
    miss = e.miss_distance.draw(rng, n)
    heading = np.vectorize(wrap_angle, otypes=[float])(e.relative_heading.draw(rng, n)) if n else np.empty(0)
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
        seeds=rng.integers(0, np.iinfo(np.int64).max, n, dtype=np.int64).astype(np.uint64),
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
    n = draws.index.shape[0]
    avo = spec.avoidance
    uav, state, path = uav_rows(spec.uav, n)
    switch = {"mode": switching.DETECTION, "t_on": 0.0, "t_off": 0.0, "latched": 1.0 if avo.latched else 0.0}
    guidance = guidance_rows(
        avo, n, switch=switch if avoidance else None, acquire_range=draws.detection_range,
        release_range=draws.detection_range * avo.release_factor, law=law if avoidance else None, sensor=sensor,
    )  # fmt: skip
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
    stop = {"stop_distance": sim.collision_distance}
    if sim.early_stop and behaviour.kind != "pursuer":
        last_turn = draws.schedule_t[:, -1] if draws.schedule_t.shape[1] else 0.0
        stop.update(stop_range=draws.detection_range * avo.release_factor, stop_after=np.maximum(draws.time_to_cpa, last_turn))
    run = run_rows(sim.control_rate, path, n, **stop)

    at_cpa = nominal_states(spec, draws.time_to_cpa)
    psi_r = at_cpa[:, 2]
    v_r = at_cpa[:, 3:4] * np.column_stack([np.cos(psi_r), np.sin(psi_r)])
    psi_o = np.vectorize(wrap_angle, otypes=[float])(psi_r + draws.relative_heading) if n else np.empty(0)
    v_o = draws.obstacle_speed[:, None] * np.column_stack([np.cos(psi_o), np.sin(psi_o)])
    rel = v_o - v_r
    norm = np.hypot(rel[:, 0], rel[:, 1])
    parallel = norm < 1e-9
    rel[parallel] = v_r[parallel]
    norm = np.where(parallel, np.hypot(rel[:, 0], rel[:, 1]), norm)
    left = np.column_stack([-rel[:, 1], rel[:, 0]]) / np.where(norm > 0, norm, 1.0)[:, None]
    at_cpa_o = at_cpa[:, :2] + draws.miss_distance[:, None] * left
    start_o = at_cpa_o - v_o * draws.time_to_cpa[:, None]
    x0 = initial_states({**state, "x_o": start_o[:, 0], "y_o": start_o[:, 1], "psi_o": psi_o}, n)
    return Batch(
        guidance.law, x0, run, uav, obstacle, guidance.switch, guidance.sensor, guidance.params,
        draws.schedule_t, draws.schedule_w, spec.n_steps, draws.seeds,
    )
