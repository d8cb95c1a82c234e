"""The scenario schema: one pydantic model tree for built-in and user TOML files.

Units are SI (m, s, rad, m/s, rad/s). Unknown keys, wrong types and NaN/inf are errors.
"""

from __future__ import annotations

from typing import Annotated, Literal, Union

from pydantic import Field, model_validator

from .. import defaults as D
from ..errors import ScenarioError
from ..flight.laws import LawChoice, make_law
from ..flight.sensors import SensorSpec, sensor_profile
from ..spec import (
    Angle,
    ControlRate,
    Coordinate,
    Duration,
    Gain,
    PositiveSpeed,
    Range,
    Spec,
    Speed,
    Time,
    TurnRate,
    TurnRateBound,
    check_steps,
    validate,
)


class SimulationSpec(Spec):
    """Horizon and controller rate."""

    horizon: Duration
    control_rate: ControlRate = 100.0


class StraightTask(Spec):
    """Nominal flight at constant speed and constant turn rate (0: straight line)."""

    kind: Literal["straight"]
    turn_rate: TurnRate = 0.0


class VirtualTargetTask(Spec):
    """Track a virtual target with the laws (14), (15)."""

    kind: Literal["virtual-target"]
    x: Coordinate = 0.0
    y: Coordinate = 0.0
    heading: Angle = 0.0
    speed: PositiveSpeed = D.UAV_SPEED
    turn_rate: TurnRate = 0.1
    eta_v: Gain = 10.0
    eta_omega: Gain = 10.0
    m: Gain = 7.0
    turn_rate_max: TurnRateBound = D.TURN_RATE_MAX


class UavSpec(Spec):
    """The Dubins UAV, Eq. (1), with the bounds (4) and (13)."""

    x: Coordinate = 0.0
    y: Coordinate = 0.0
    heading: Angle = 0.0
    speed: Speed = D.UAV_SPEED
    speed_min: Speed = D.UAV_SPEED_MIN
    speed_max: Speed = D.UAV_SPEED_MAX
    turn_rate_max: TurnRateBound = D.TURN_RATE_MAX
    task: Annotated[Union[StraightTask, VirtualTargetTask], Field(discriminator="kind")]

    @model_validator(mode="after")
    def _bounds(self) -> UavSpec:
        if self.speed_min > self.speed_max:
            raise ValueError(f"uav.speed_min must be <= uav.speed_max (got {self.speed_min:g} > {self.speed_max:g})")
        if self.task.kind == "straight" and not (self.speed_min <= self.speed <= self.speed_max):
            raise ValueError(
                f"uav.speed must lie in [uav.speed_min, uav.speed_max] = [{self.speed_min:g}, {self.speed_max:g}]"
                f" (got {self.speed:g})"
            )
        if self.task.kind == "straight" and abs(self.task.turn_rate) > self.turn_rate_max:
            raise ValueError(
                f"uav.task.turn_rate must satisfy |turn_rate| <= uav.turn_rate_max = {self.turn_rate_max:g}"
                f" (got {self.task.turn_rate:g})"
            )
        return self


class Placement(Spec):
    """Obstacle placed relative to the UAV's unavoided path: at ``time`` it is ``range`` away along ``bearing``.

    ``heading = "min-miss"`` picks the heading that minimises the closest approach to the UAV's straight
    extrapolation after ``time`` (an exact collision course when the speed allows it).
    """

    time: Time
    bearing: Angle
    range: Range
    heading: Union[Angle, Literal["min-miss"]] = "min-miss"


class _PlacedObstacle(Spec):
    x: Coordinate | None = None
    y: Coordinate | None = None
    heading: Angle | None = None
    at: Placement | None = None

    @model_validator(mode="after")
    def _one_placement(self):
        absolute = self.x is not None or self.y is not None
        if absolute and self.at is not None:
            raise ValueError("obstacle: give either x, y (and heading) or an [obstacle.at] table, not both")
        if not absolute and self.at is None:
            raise ValueError("obstacle: a position is required: x and y, or an [obstacle.at] table")
        if absolute and (self.x is None or self.y is None):
            raise ValueError("obstacle: x and y must be given together")
        return self


class StaticObstacle(_PlacedObstacle):
    """A static obstacle (V_o = 0) at x, y or placed by ``[obstacle.at]``."""

    kind: Literal["static"]


class StraightObstacle(_PlacedObstacle):
    """Constant speed and heading, Eq. (2) with psi_o constant."""

    kind: Literal["straight"]
    speed: Speed


class TurnEntry(Spec):
    """One entry of a turn schedule: ``turn_rate`` held from ``time`` on."""

    time: Time
    turn_rate: TurnRate


class TurnScheduleObstacle(Spec):
    """Constant speed, piecewise-constant turn rate (each entry holds from its ``time`` on)."""

    kind: Literal["turn-schedule"]
    x: Coordinate
    y: Coordinate
    heading: Angle
    speed: Speed
    schedule: list[TurnEntry] = Field(min_length=1)

    @model_validator(mode="after")
    def _sorted(self) -> TurnScheduleObstacle:
        times = [e.time for e in self.schedule]
        if any(b <= a for a, b in zip(times, times[1:])):
            raise ValueError(f"obstacle.schedule times must increase strictly (got {times})")
        return self


class AttackerObstacle(Spec):
    """The pursuer of Section 4.2: knows the UAV's position, not its heading."""

    kind: Literal["attacker"]
    x: Coordinate
    y: Coordinate
    heading: Angle
    speed_min: Speed = D.UAV_SPEED_MIN
    speed_max: Speed = D.UAV_SPEED_MAX
    turn_rate_max: TurnRateBound = D.TURN_RATE_MAX
    eta_v: Gain = 10.0
    eta_omega: Gain = 10.0

    @model_validator(mode="after")
    def _bounds(self) -> AttackerObstacle:
        if self.speed_min > self.speed_max:
            raise ValueError(
                f"obstacle.speed_min must be <= obstacle.speed_max (got {self.speed_min:g} > {self.speed_max:g})"
            )
        return self


ObstacleSpec = Annotated[
    Union[StaticObstacle, StraightObstacle, TurnScheduleObstacle, AttackerObstacle], Field(discriminator="kind")
]


class TimeSwitch(Spec):
    """Avoidance on for t_on <= t < t_off; no t_off: latched."""

    kind: Literal["time"]
    t_on: Time
    t_off: Duration | None = None

    @model_validator(mode="after")
    def _order(self) -> TimeSwitch:
        if self.t_off is not None and self.t_off <= self.t_on:
            raise ValueError(
                f"avoidance.switch.t_off must be > avoidance.switch.t_on (got {self.t_off:g} <= {self.t_on:g})"
            )
        return self


class DetectionSwitch(Spec):
    """Binary detection: acquire at d <= acquire_range, release at d > release_range (unless latched)."""

    kind: Literal["detection"]
    acquire_range: Range
    release_range: Range | None = None
    latched: bool = True

    @model_validator(mode="after")
    def _hysteresis(self) -> DetectionSwitch:
        if self.release_range is not None and self.release_range < self.acquire_range:
            raise ValueError(
                "avoidance.switch.release_range must be >= avoidance.switch.acquire_range"
                f" (got {self.release_range:g} < {self.acquire_range:g})"
            )
        return self


class AvoidanceSpec(Spec):
    """The avoidance law (a registered name and its parameters), the bearing sensor (a profile name or
    a sensor table) and how long a bearing stays valid after its capture (``coast_time`` [s], plus
    the sensor's own frame period and latency). ``threat_rate`` [rad/s] > 0 counts a detection only
    while the filtered |lambda_dot| is at most it (a near-constant bearing). The same block in scenario
    files and campaign specs."""

    law: str = "paper"
    params: dict[str, Union[float, str]] = {}
    sensor: Union[str, SensorSpec] = "ideal"
    coast_time: Time = 1.0
    threat_rate: Annotated[float, Field(ge=0, le=10.0)] = 0.0

    @model_validator(mode="before")
    @classmethod
    def _old_form(cls, data):
        if isinstance(data, dict) and "k" in data:
            raise ValueError(
                f"avoidance.k is the old form: write law = \"{data.get('law', 'paper')}\" and params = {{ k = {data['k']!r} }} under [avoidance]"
            )
        return data

    @model_validator(mode="after")
    def _known(self):
        try:
            make_law(self.law, **self.params)
            sensor_profile(self.sensor)
        except ScenarioError as exc:
            raise ValueError(f"avoidance: {exc}") from None
        return self

    @property
    def law_choice(self) -> LawChoice:
        """The validated law."""
        return make_law(self.law, **self.params)

    @property
    def sensor_spec(self) -> SensorSpec:
        """The sensor (a profile resolved)."""
        return sensor_profile(self.sensor)


class IntruderSpec(Spec):
    """A further intruder: straight flight at constant speed from (x, y) with ``heading``, level at the obstacle's altitude."""

    x: Coordinate
    y: Coordinate
    heading: Angle = 0.0
    speed: Speed


class ScenarioAvoidance(AvoidanceSpec):
    """A scenario's avoidance: the common block plus the switch (by time, or by detection)."""

    switch: Annotated[Union[TimeSwitch, DetectionSwitch], Field(discriminator="kind")]


class Scenario(Spec):
    """One encounter: simulation settings, UAV, obstacle, further intruders (``[[intruders]]``, up to 7), avoidance."""

    id: str = Field(pattern=r"^[a-z0-9][a-z0-9-]*-v[0-9]+$")
    title: str = ""
    reconstruction: str = ""
    safety_distance: Range = D.SAFETY_DISTANCE
    simulation: SimulationSpec
    uav: UavSpec
    obstacle: ObstacleSpec
    intruders: list[IntruderSpec] = Field(default=[], max_length=7)
    avoidance: ScenarioAvoidance

    @model_validator(mode="after")
    def _grid(self) -> Scenario:
        dt = 1.0 / self.simulation.control_rate
        steps = self.simulation.horizon / dt
        check_steps(self.simulation.horizon, self.simulation.control_rate)
        if abs(steps - round(steps)) > 1e-6 * max(1.0, steps):
            raise ValueError(
                "simulation.horizon must be a whole number of control periods"
                f" (got {self.simulation.horizon:g} s at {self.simulation.control_rate:g} Hz)"
            )
        at = getattr(self.obstacle, "at", None)
        if at is not None:
            n = at.time / dt
            if abs(n - round(n)) > 1e-6 * max(1.0, n) or at.time > self.simulation.horizon:
                raise ValueError(
                    "obstacle.at.time must be a whole number of control periods within the horizon"
                    f" (got {at.time:g} s)"
                )
        return self


def scenario_from_dict(data: dict, source: str = "<dict>") -> Scenario:
    """Validate a parsed scenario document; raise :class:`ScenarioError` with one readable line."""
    return validate(Scenario, data, source)

