"""Single runs: lower a scenario to the kernels' arrays, fly it, return a result object."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .core import layout as L
from .core.engine import U_VR, commands, obstacle_params, simulate_kernel, uav_params
from .errors import ScenarioError
from .geometry import min_miss_heading
from .jsonio import write_json
from .scenarios.schema import Scenario, UavSpec

__all__ = ["Problem", "SimulationResult", "build_problem", "simulate"]

LAW_SIDES = {"paper": 1.0, "paper-mirrored": -1.0}


@dataclass(frozen=True, eq=False)
class Problem:
    """A scenario lowered to the kernels' flat arrays (see :mod:`losca.core.layout`)."""

    scenario: Scenario
    obstacle_speed: float | None
    avoidance: bool
    p: np.ndarray
    x0: np.ndarray
    schedule_t: np.ndarray
    schedule_w: np.ndarray
    n_steps: int
    seed: int = 0

    @property
    def dt(self) -> float:
        """Control period [s]."""
        return float(self.p[L.P_DT])


def base_parameters(uav: UavSpec, control_rate: float, law: str | None, k: float) -> np.ndarray:
    """Parameter vector with the UAV, its task, the avoidance law (``law=None``: none) and the nominal
    path filled in; switch off, no early stop."""
    p = np.zeros(L.NP)
    task = uav.task
    p[L.P_DT] = 1.0 / control_rate
    p[L.P_VR] = uav.speed
    p[L.P_VR_MIN] = uav.speed_min
    p[L.P_VR_MAX] = uav.speed_max
    p[L.P_OMEGA_MAX] = uav.turn_rate_max
    if task.kind == "virtual-target":
        p[L.P_TASK] = L.TASK_VIRTUAL_TARGET
        p[L.P_VT_SPEED] = task.speed
        p[L.P_VT_RATE] = task.turn_rate
        p[L.P_ETA_V] = task.eta_v
        p[L.P_ETA_OMEGA] = task.eta_omega
        p[L.P_M_GAIN] = task.m
        p[L.P_BTR] = task.turn_rate_max
        nominal_path(p, task.x, task.y, task.heading, task.speed, task.turn_rate)
    else:
        p[L.P_TASK] = L.TASK_STRAIGHT
        p[L.P_OMEGA_TR] = task.turn_rate
        nominal_path(p, uav.x, uav.y, uav.heading, uav.speed, task.turn_rate)
    if law is None:
        p[L.P_LAW] = L.LAW_NONE
    else:
        p[L.P_LAW] = L.LAW_PAPER
        p[L.P_K] = k
        p[L.P_SIDE] = LAW_SIDES[law]
    p[L.P_SWITCH] = L.SWITCH_NEVER
    p[L.P_STOP_RANGE] = math.inf
    p[L.P_STOP_DISTANCE] = 0.0
    p[L.P_COAST] = 1.0
    p[L.P_PAN_LIMIT] = math.pi  # the ideal sensor: omnidirectional, exact, every step
    p[L.P_HALF_FOV] = math.pi
    p[L.P_SLEW_RATE] = math.inf
    p[L.P_R_ACQ] = p[L.P_R_REL] = math.inf
    return p


def _parameters(scenario: Scenario, avoidance: bool) -> np.ndarray:
    avo = scenario.avoidance
    p = base_parameters(scenario.uav, scenario.simulation.control_rate, avo.law if avoidance else None, avo.k)
    if avoidance:
        switch = avo.switch
        p[L.P_COAST_TIME] = avo.coast_time
        if switch.kind == "time":
            p[L.P_SWITCH] = L.SWITCH_TIME
            p[L.P_T_ON] = switch.t_on
            p[L.P_T_OFF] = math.inf if switch.t_off is None else switch.t_off
        else:
            p[L.P_SWITCH] = L.SWITCH_DETECTION
            p[L.P_R_ACQ] = switch.acquire_range
            p[L.P_R_REL] = switch.acquire_range if switch.release_range is None else switch.release_range
            p[L.P_LATCHED] = 1.0 if switch.latched else 0.0
    return p


def nominal_path(p: np.ndarray, x: float, y: float, heading: float, speed: float, turn_rate: float) -> None:
    """Store in ``p`` the nominal path (line or circle) the cross-track deviation is measured from."""
    if turn_rate == 0.0 or speed == 0.0:
        p[L.P_PATH_X], p[L.P_PATH_Y] = x, y
        p[L.P_PATH_UX], p[L.P_PATH_UY] = math.cos(heading), math.sin(heading)
        p[L.P_PATH_RADIUS] = 0.0
    else:
        radius = speed / turn_rate
        p[L.P_PATH_X] = x - radius * math.sin(heading)
        p[L.P_PATH_Y] = y + radius * math.cos(heading)
        p[L.P_PATH_UX] = p[L.P_PATH_UY] = 0.0
        p[L.P_PATH_RADIUS] = abs(radius)


def _uav_state(scenario: Scenario) -> np.ndarray:
    x = np.zeros(L.NX)
    x[L.X_XR], x[L.X_YR], x[L.X_PSIR] = scenario.uav.x, scenario.uav.y, scenario.uav.heading
    task = scenario.uav.task
    if task.kind == "virtual-target":
        x[L.X_XVT], x[L.X_YVT], x[L.X_PSIVT] = task.x, task.y, task.heading
    return x


def _place_obstacle(scenario: Scenario, x: np.ndarray, p: np.ndarray, speed: float) -> None:
    """Set the obstacle's initial state in ``x``, solving an ``[obstacle.at]`` placement if there is one."""
    obstacle = scenario.obstacle
    at = getattr(obstacle, "at", None)
    if at is None:
        x[L.X_XO], x[L.X_YO] = obstacle.x, obstacle.y
        x[L.X_PSIO] = obstacle.heading or 0.0
        return
    # The UAV's unavoided state at the placement time, flown by the same kernel.
    nominal = p.copy()
    nominal[L.P_LAW], nominal[L.P_SWITCH] = L.LAW_NONE, L.SWITCH_NEVER
    n = round(at.time / p[L.P_DT])
    empty = np.empty(0)
    at_t = simulate_kernel(x, nominal, empty, empty, n, 0.0, np.uint64(0), np.empty((0, L.NR)), np.empty(L.NS))
    u = commands(n * p[L.P_DT], tuple(at_t), 0.0, uav_params(nominal), obstacle_params(nominal), 0.0)
    if at.heading == "min-miss":
        heading = min_miss_heading(at.bearing, at.range, at_t[L.X_PSIR], u[U_VR], speed)
    else:
        heading = at.heading
    back = speed * n * p[L.P_DT]
    x[L.X_XO] = at_t[L.X_XR] + at.range * math.cos(at.bearing) - back * math.cos(heading)
    x[L.X_YO] = at_t[L.X_YR] + at.range * math.sin(at.bearing) - back * math.sin(heading)
    x[L.X_PSIO] = heading


def build_problem(scenario: Scenario, *, obstacle_speed: float | None = None, avoidance: bool = True) -> Problem:
    """Lower ``scenario`` to kernel arrays.

    Parameters
    ----------
    obstacle_speed : float, optional
        Override of ``obstacle.speed`` [m/s] (straight and turn-schedule obstacles only).
    avoidance : bool
        False flies the nominal task only (law and switch off).
    """
    obstacle = scenario.obstacle
    if obstacle_speed is not None:
        if not math.isfinite(obstacle_speed) or obstacle_speed < 0:
            raise ScenarioError(f"obstacle_speed must be a finite number >= 0 (got {obstacle_speed!r})")
        if obstacle.kind not in ("straight", "turn-schedule"):
            raise ScenarioError(
                f"obstacle_speed applies to 'straight' and 'turn-schedule' obstacles (scenario has {obstacle.kind!r})"
            )
    p = _parameters(scenario, avoidance)
    kind_code = {
        "static": L.OBSTACLE_STATIC,
        "straight": L.OBSTACLE_STRAIGHT,
        "turn-schedule": L.OBSTACLE_TURN_SCHEDULE,
        "attacker": L.OBSTACLE_ATTACKER,
    }[obstacle.kind]
    p[L.P_OBSTACLE] = kind_code
    speed = 0.0
    if obstacle.kind in ("straight", "turn-schedule"):
        speed = obstacle.speed if obstacle_speed is None else float(obstacle_speed)
    p[L.P_VO] = speed
    if obstacle.kind == "attacker":
        p[L.P_VO_MIN], p[L.P_VO_MAX] = obstacle.speed_min, obstacle.speed_max
        p[L.P_BO] = obstacle.turn_rate_max
        p[L.P_ETA_VO], p[L.P_ETA_WO] = obstacle.eta_v, obstacle.eta_omega
    if obstacle.kind == "turn-schedule":
        schedule_t = np.array([e.time for e in obstacle.schedule])
        schedule_w = np.array([e.turn_rate for e in obstacle.schedule])
    else:
        schedule_t = schedule_w = np.empty(0)
    x0 = _uav_state(scenario)
    _place_obstacle(scenario, x0, p, speed)
    n_steps = round(scenario.simulation.horizon * scenario.simulation.control_rate)
    return Problem(scenario, obstacle_speed, avoidance, p, x0, schedule_t, schedule_w, n_steps)


def avoidance_intervals(t: np.ndarray, switch: np.ndarray) -> list[tuple[float, float]]:
    """Maximal [start, end] time intervals with the switch on [s]."""
    on = switch != 0.0
    edges = np.flatnonzero(np.diff(np.concatenate(([False], on, [False])).astype(np.int8)))
    starts, ends = edges[::2], edges[1::2]
    return [(float(t[a]), float(t[min(b, len(t) - 1)])) for a, b in zip(starts, ends)]


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """A flown scenario: the time series at the control rate and its summary.

    ``data`` maps each name of :data:`losca.core.layout.RECORD_COLUMNS` to an array.
    """

    scenario_id: str
    obstacle_speed: float | None
    avoidance: bool
    safety_distance: float
    data: dict[str, np.ndarray]
    min_distance: float
    time_of_min_distance: float
    avoidance_intervals: list[tuple[float, float]] = field(default_factory=list)

    def summary(self) -> dict:
        """JSON-ready summary (SI units)."""
        return {
            "scenario": self.scenario_id,
            "obstacle_speed": self.obstacle_speed,
            "avoidance": self.avoidance,
            "min_distance": self.min_distance,
            "time_of_min_distance": self.time_of_min_distance,
            "safety_distance": self.safety_distance,
            "safety_distance_kept": self.min_distance >= self.safety_distance,
            "avoidance_intervals": [list(iv) for iv in self.avoidance_intervals],
        }

    def write(self, out_dir: Path, fmt: str = "csv") -> list[Path]:
        """Write ``timeseries.csv`` (or ``.parquet``) and ``summary.json`` into ``out_dir``."""
        out_dir.mkdir(parents=True, exist_ok=True)
        if fmt == "parquet":
            import pyarrow as pa
            import pyarrow.parquet as pq

            series = out_dir / "timeseries.parquet"
            pq.write_table(pa.table(self.data), series)
        else:
            series = out_dir / "timeseries.csv"
            table = np.column_stack([self.data[c] for c in L.RECORD_COLUMNS])
            np.savetxt(series, table, delimiter=",", header=",".join(L.RECORD_COLUMNS), comments="", fmt="%.17g")
        return [series, write_json(out_dir / "summary.json", self.summary())]


def simulate(scenario: Scenario, *, obstacle_speed: float | None = None, avoidance: bool = True) -> SimulationResult:
    """Fly ``scenario`` under zero-order hold at its control rate with exact arcs between samples."""
    problem = build_problem(scenario, obstacle_speed=obstacle_speed, avoidance=avoidance)
    return run_problem(problem)


def run_problem(problem: Problem) -> SimulationResult:
    """Fly an already lowered :class:`Problem`."""
    record = np.empty((problem.n_steps + 1, L.NR))
    summary = np.empty(L.NS)
    simulate_kernel(
        problem.x0, problem.p, problem.schedule_t, problem.schedule_w, problem.n_steps, 0.0, np.uint64(problem.seed), record, summary
    )
    data = {name: record[:, i].copy() for i, name in enumerate(L.RECORD_COLUMNS)}
    scenario = problem.scenario
    return SimulationResult(
        scenario_id=scenario.id,
        obstacle_speed=float(problem.p[L.P_VO]) if scenario.obstacle.kind in ("straight", "turn-schedule") else None,
        avoidance=problem.avoidance,
        safety_distance=scenario.safety_distance,
        data=data,
        min_distance=float(summary[L.S_MIN_D]),
        time_of_min_distance=float(summary[L.S_T_MIN_D]),
        avoidance_intervals=avoidance_intervals(data["t"], data["switch"]),
    )
