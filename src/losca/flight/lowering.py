"""The one lowering path: from specs (scenario or campaign) to the kernel rows of a :class:`Batch`.

Scenarios (:func:`lower_scenario`) and campaign encounters (``losca.evaluation.encounters.lower``)
are lowered by the same functions below, driven by the law and sensor registries: the UAV and its
task (:func:`uav_rows`), the run settings (:func:`run_rows`), the guidance — law, sensor, switch —
(:func:`guidance_rows`) and the obstacle (:func:`obstacle_rows`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..core import engine as K
from ..core import switching
from ..core.layout import pack
from ..core.sensors import SENSOR
from ..errors import ScenarioError, check_flag, check_number
from ..spec import MAX_SPEED
from .engine import Batch, fly
from .laws import LawChoice, as_law_choice, make_law
from .sensors import SensorSpec, sensor_profile, sensor_rows

__all__ = ["Guidance", "guidance_rows", "lower_scenario", "nominal_path", "obstacle_rows", "run_rows", "uav_rows"]

NO_LAW = "none"


def nominal_path(x: float, y: float, heading: float, speed: float, turn_rate: float) -> dict:
    """The nominal path (line or circle) the cross-track deviation is measured from.

    Parameters
    ----------
    x, y : float
        A point of the path [m] (the start).
    heading : float
        Heading there [rad].
    speed : float
        Speed along it [m/s].
    turn_rate : float
        Constant turn rate [rad/s] (0: a straight line).

    Returns
    -------
    dict
        The RUN fields path_x, path_y [m], path_ux, path_uy, path_radius [m].
    """
    if turn_rate == 0.0 or speed == 0.0:
        return {"path_x": x, "path_y": y, "path_ux": math.cos(heading), "path_uy": math.sin(heading), "path_radius": 0.0}
    radius = speed / turn_rate
    return {
        "path_x": x - radius * math.sin(heading), "path_y": y + radius * math.cos(heading),
        "path_ux": 0.0, "path_uy": 0.0, "path_radius": abs(radius),
    }  # fmt: skip


def uav_rows(uav, n: int) -> tuple[np.ndarray, dict, dict]:
    """The UAV's rows (layout UAV), its initial state fields and its nominal path.

    Parameters
    ----------
    uav : losca.scenarios.schema.UavSpec
        The UAV and its task.
    n : int
        Encounters.

    Returns
    -------
    tuple
        (rows (n, len(UAV)), initial-state fields of STATE [m, rad], RUN path fields).
    """
    task = uav.task
    values = {
        "task": K.TASK_STRAIGHT, "speed": uav.speed, "speed_min": uav.speed_min, "speed_max": uav.speed_max,
        "turn_rate_max": uav.turn_rate_max, "turn_rate": 0.0, "vt_speed": 0.0, "vt_turn_rate": 0.0,
        "eta_v": 0.0, "eta_omega": 0.0, "m": 0.0, "vt_turn_rate_max": 0.0, "altitude": 0.0,
    }  # fmt: skip
    state = {"x_r": uav.x, "y_r": uav.y, "psi_r": uav.heading, "x_vt": 0.0, "y_vt": 0.0, "psi_vt": 0.0}
    if task.kind == "virtual-target":
        values.update(
            task=K.TASK_VIRTUAL_TARGET, vt_speed=task.speed, vt_turn_rate=task.turn_rate, eta_v=task.eta_v,
            eta_omega=task.eta_omega, m=task.m, vt_turn_rate_max=task.turn_rate_max,
        )  # fmt: skip
        state.update(x_vt=task.x, y_vt=task.y, psi_vt=task.heading)
        path = nominal_path(task.x, task.y, task.heading, task.speed, task.turn_rate)
    else:
        values["turn_rate"] = task.turn_rate
        path = nominal_path(uav.x, uav.y, uav.heading, uav.speed, task.turn_rate)
    return np.tile(pack(K.UAV, values), (n, 1)), state, path


def run_rows(
    control_rate: float, path: dict, n: int, *, stop_range=math.inf, stop_after=0.0, stop_distance=0.0, nmac=(0.0, 0.0), well_clear=(0.0, 0.0, 0.0, 0.0)
) -> np.ndarray:
    """Run rows (layout :data:`~losca.core.engine.RUN`), with exact coasting on.

    Parameters
    ----------
    control_rate : float
        Control rate [Hz].
    path : dict
        The nominal path (:func:`nominal_path`).
    n : int
        Encounters.
    stop_range : float or ndarray
        Early stop once the range opens beyond it [m] (inf: never) ...
    stop_after : float or ndarray
        ... from this time on [s].
    stop_distance : float or ndarray
        Early stop once the range falls below it [m] (0: never).
    nmac : (float, float)
        The NMAC cylinder's horizontal radius and half height [m] ((0, 0): not evaluated).
    well_clear : (float, float, float, float)
        DTHR, ZTHR [m], TTHR, TCOA [s] of the well-clear test (DTHR 0: not evaluated).

    Returns
    -------
    ndarray (n, len(RUN))
    """
    values = {
        "dt": 1.0 / control_rate, "coast": 1.0, "stop_range": stop_range, "stop_after": stop_after, "stop_distance": stop_distance, **path,
        "nmac_radius": nmac[0], "nmac_height": nmac[1],
        **dict(zip(("wc_dthr", "wc_zthr", "wc_tthr", "wc_tcoa"), well_clear)),
    }  # fmt: skip
    return np.broadcast_to(pack(K.RUN, values), (n, len(K.RUN))).copy()


@dataclass(frozen=True)
class Guidance:
    """The guidance of one arm of N encounters.

    Parameters
    ----------
    law : LawChoice
        The law.
    params : ndarray (N, len(law.params))
        Its parameter rows.
    switch : ndarray (N, len(SWITCH))
        Switch rows (layout :data:`~losca.core.switching.SWITCH`).
    sensor : ndarray (N, len(SENSOR))
        Sensor rows (layout :data:`~losca.core.sensors.SENSOR`).
    """

    law: LawChoice
    params: np.ndarray
    switch: np.ndarray
    sensor: np.ndarray


def guidance_rows(
    avoidance, n: int, *, switch: dict | None, acquire_range=math.inf, release_range=math.inf,
    law: LawChoice | None = None, sensor: SensorSpec | str | None = None,
) -> Guidance:
    """Lower an ``[avoidance]`` block (scenario or campaign) for ``n`` encounters.

    Parameters
    ----------
    avoidance : losca.scenarios.schema.AvoidanceSpec or None
        The block (None: the law ``none``, unless ``law`` is given).
    n : int
        Encounters.
    switch : dict or None
        The switch fields mode, t_on, t_off [s], latched. None flies the unavoided arm: the switch never
        turns on (the engine applies no command then) and the sensor is ideal; the law is kept, so that
        both arms of an encounter fly one compiled kernel.
    acquire_range, release_range : float or ndarray
        The detector's ranges [m].
    law, sensor : optional
        Overrides of the block's law and sensor.
    """
    chosen = law if law is not None else (avoidance.law_choice if avoidance is not None else make_law(NO_LAW))
    if avoidance is None or switch is None or chosen.name == NO_LAW:
        values = {"mode": switching.NEVER, "t_on": 0.0, "t_off": 0.0, "latched": 0.0, "coast_time": 0.0, "threat_rate": 0.0, "threat_tau": 0.0}
        sensor_spec, acquire_range, release_range = sensor_profile("ideal"), math.inf, math.inf
    else:
        sensor_spec = sensor_profile(sensor if sensor is not None else avoidance.sensor_spec)
        values = {
            **switch, "coast_time": avoidance.coast_time + sensor_spec.delay, "threat_rate": avoidance.threat_rate,
            "threat_tau": chosen.params.get("tau", 0.5),
        }  # fmt: skip
    return Guidance(
        chosen,
        np.tile(chosen.row(), (n, 1)),
        np.broadcast_to(pack(switching.SWITCH, values), (n, len(switching.SWITCH))).copy(),
        np.broadcast_to(sensor_rows(sensor_spec, acquire_range, release_range), (n, len(SENSOR))).copy(),
    )


def intruder_rows(x, y, psi, speed, altitude=0.0) -> np.ndarray:
    """Further intruders' rows (layout :data:`~losca.core.engine.INTRUDER`), shape (N, J, len(INTRUDER)).

    Parameters
    ----------
    x, y, psi, speed : ndarray (N, J)
        Initial positions [m], headings [rad] and speeds [m/s]; NaN ``x`` pads an encounter with fewer.
    altitude : float or ndarray (N, J)
        Level altitudes [m].
    """
    x = np.asarray(x, dtype=float)
    rows = np.empty((*x.shape, len(K.INTRUDER)))
    fields = {"x": x, "y": y, "psi": psi, "speed": speed, "altitude": altitude}
    for name, value in fields.items():
        rows[..., getattr(K.INTRUDER, name)] = value
    return rows


def obstacle_rows(
    kind: float, n: int, *, speed=0.0, speed_min=0.0, speed_max=0.0, turn_rate_max=0.0, eta_v=0.0, eta_omega=0.0, altitude=0.0, track_dt=0.0
) -> np.ndarray:
    """Obstacle rows (layout :data:`~losca.core.engine.OBSTACLE`).

    Parameters
    ----------
    kind : float
        Kind code (``OBSTACLE_*`` of :mod:`losca.core.engine`).
    n : int
        Encounters.
    speed, speed_min, speed_max : float or ndarray
        Speed of a static, straight or turn-schedule obstacle; an attacker's speed limits [m/s].
    turn_rate_max : float or ndarray
        An attacker's turn-rate bound [rad/s].
    eta_v, eta_omega : float or ndarray
        An attacker's speed and turn gains (Section 4.2).
    altitude : float or ndarray
        A level obstacle's altitude [m] (the UAV's is in its row).
    track_dt : float
        A tracked obstacle's sample period [s].

    Returns
    -------
    ndarray (n, len(OBSTACLE))
    """
    values = {
        "kind": kind, "speed": speed, "speed_min": speed_min, "speed_max": speed_max,
        "turn_rate_max": turn_rate_max, "eta_v": eta_v, "eta_omega": eta_omega, "altitude": altitude, "track_dt": track_dt,
    }  # fmt: skip
    return np.broadcast_to(pack(K.OBSTACLE, values), (n, len(K.OBSTACLE))).copy()


def initial_states(state: dict, n: int) -> np.ndarray:
    """Initial states (n, len(STATE)) from a mapping of STATE fields (missing fields 0)."""
    return np.broadcast_to(pack(K.STATE, {name: state.get(name, 0.0) for name in K.STATE._fields}), (n, len(K.STATE))).copy()


_SCENARIO_KINDS = {
    "static": K.OBSTACLE_STATIC, "straight": K.OBSTACLE_STRAIGHT,
    "turn-schedule": K.OBSTACLE_TURN_SCHEDULE, "attacker": K.OBSTACLE_ATTACKER,
}  # fmt: skip


def _scenario_switch(avoidance) -> tuple[dict, float, float]:
    sw = avoidance.switch
    if sw.kind == "time":
        t_off = math.inf if sw.t_off is None else sw.t_off
        return {"mode": switching.TIME, "t_on": sw.t_on, "t_off": t_off, "latched": 0.0}, math.inf, math.inf
    release = sw.acquire_range if sw.release_range is None else sw.release_range
    return {"mode": switching.DETECTION, "t_on": 0.0, "t_off": 0.0, "latched": 1.0 if sw.latched else 0.0}, sw.acquire_range, release


def as_scenario(scenario):
    """``scenario`` itself if it is a :class:`~losca.scenarios.schema.Scenario`, or the one a built-in id or a
    TOML path names (:func:`~losca.scenarios.load_scenario`)."""
    from ..scenarios import load_scenario
    from ..scenarios.schema import Scenario

    return scenario if isinstance(scenario, Scenario) else load_scenario(scenario)


def lower_scenario(
    scenario, *, obstacle_speed: float | None = None, avoidance: bool = True,
    law: LawChoice | str | None = None, sensor: SensorSpec | str | None = None,
) -> Batch:
    """Lower ``scenario`` to a one-row :class:`Batch`.

    Parameters
    ----------
    scenario : losca.scenarios.schema.Scenario, str or Path
        The scenario, or a built-in id or a TOML path (:func:`as_scenario`).
    obstacle_speed : float, optional
        Override of ``obstacle.speed`` [m/s] (straight and turn-schedule obstacles only).
    avoidance : bool
        False flies the nominal task only (law ``none``, switch off).
    law : LawChoice or str, optional
        Override of the scenario's law (``"biased:beta=0.5"`` or a :class:`LawChoice`).
    sensor : SensorSpec or str, optional
        Override of the scenario's sensor (a profile name or a spec).
    """
    scenario = as_scenario(scenario)
    avoidance = check_flag("avoidance", avoidance, ScenarioError)
    obstacle = scenario.obstacle
    if obstacle_speed is not None:
        obstacle_speed = check_number("obstacle_speed", obstacle_speed, 0.0, MAX_SPEED, "m/s", ScenarioError)
        if obstacle.kind not in ("straight", "turn-schedule"):
            raise ScenarioError(f"obstacle_speed applies to 'straight' and 'turn-schedule' obstacles (scenario has {obstacle.kind!r})")
    if law is not None:
        law = as_law_choice(law)
    uav, state, path = uav_rows(scenario.uav, 1)
    run = run_rows(scenario.simulation.control_rate, path, 1)
    switch, acquire, release = _scenario_switch(scenario.avoidance)
    guidance = guidance_rows(
        scenario.avoidance, 1, switch=switch if avoidance else None, acquire_range=acquire, release_range=release, law=law, sensor=sensor
    )
    speed = 0.0
    if obstacle.kind in ("straight", "turn-schedule"):
        speed = obstacle.speed if obstacle_speed is None else float(obstacle_speed)
    if obstacle.kind == "attacker":
        rows = obstacle_rows(
            K.OBSTACLE_ATTACKER, 1, speed_min=obstacle.speed_min, speed_max=obstacle.speed_max,
            turn_rate_max=obstacle.turn_rate_max, eta_v=obstacle.eta_v, eta_omega=obstacle.eta_omega,
        )  # fmt: skip
    else:
        rows = obstacle_rows(_SCENARIO_KINDS[obstacle.kind], 1, speed=speed)
    if obstacle.kind == "turn-schedule":
        schedule_t = np.array([[e.time for e in obstacle.schedule]])
        schedule_w = np.array([[e.turn_rate for e in obstacle.schedule]])
    else:
        schedule_t = schedule_w = np.zeros((1, 0))
    intruders = None
    if scenario.intruders:
        further = scenario.intruders
        intruders = intruder_rows(
            [[i.x for i in further]], [[i.y for i in further]], [[i.heading for i in further]], [[i.speed for i in further]],
            rows[0, K.OBSTACLE.altitude],
        )  # fmt: skip
    batch = Batch(
        guidance.law, initial_states(state, 1), run, uav, rows, guidance.switch, guidance.sensor, guidance.params,
        schedule_t, schedule_w, round(scenario.simulation.horizon * scenario.simulation.control_rate), np.zeros(1, dtype=np.uint64),
        intruders=intruders,
    )  # fmt: skip
    return _place_obstacle(scenario, batch, speed)


def _place_obstacle(scenario, batch: Batch, speed: float) -> Batch:
    """Set the obstacle's initial state, solving an ``[obstacle.at]`` placement if there is one."""
    obstacle = scenario.obstacle
    x0 = batch.x0.copy()
    s = K.STATE
    at = getattr(obstacle, "at", None)
    if at is None:
        x0[0, s.x_o], x0[0, s.y_o], x0[0, s.psi_o] = obstacle.x, obstacle.y, obstacle.heading or 0.0
        return replace(batch, x0=x0)
    from ..geometry import min_miss_heading

    # The UAV's unavoided state at the placement time, flown by the same kernel.
    dt = float(batch.run[0, K.RUN.dt])
    n = round(at.time / dt)
    nominal = guidance_rows(None, 1, switch=None, law=batch.law)
    unavoided = replace(batch, params=nominal.params, switch=nominal.switch, sensor=nominal.sensor, n_steps=n)
    at_t = tuple(fly(unavoided, threads=1).finals[0])
    v_r, _ = K.task_command(at_t, tuple(batch.uav[0]))
    heading = min_miss_heading(at.bearing, at.range, at_t[s.psi_r], v_r, speed) if at.heading == "min-miss" else at.heading
    back = speed * n * dt
    x0[0, s.x_o] = at_t[s.x_r] + at.range * math.cos(at.bearing) - back * math.cos(heading)
    x0[0, s.y_o] = at_t[s.y_r] + at.range * math.sin(at.bearing) - back * math.sin(heading)
    x0[0, s.psi_o] = heading
    return replace(batch, x0=x0)
