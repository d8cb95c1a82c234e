"""6-DOF validation: the LOS law flown on a JSBSim fixed-wing model through an inner-loop autopilot.

Needs the ``[sixdof]`` extra (PyPI ``jsbsim``; the aircraft shipped in the wheel: J3Cub flies near the
paper's 23 m/s, c172p/c172x need about 30 m/s and more). The guidance is the kinematic engine's own
kernels — the sensor's detector (:func:`~losca.core.sensors.track`, ideal bearings), the guidance step
(:func:`~losca.core.engine.guidance_step`: the law's memory, the switch and the law) and the
task/saturation (:func:`~losca.core.engine.commands`) —
fed from the JSBSim state at the control rate; the obstacle and the virtual target stay kinematic
(exact arcs, :func:`~losca.core.kinematics.propagate_arc`).

Inner loop (gains below, tuned on J3Cub at 23 m/s):
turn-rate command -> coordinated-turn bank phi = atan(V omega / g), limited -> aileron PI-D on the bank
error; rudder against sideslip; altitude hold -> pitch command -> elevator PD; airspeed hold on the
throttle (PI). The engine is started and the aircraft trimmed (JSBSim's full trim) before the run.
JSBSim's frame: heading clockwise from north; ours counter-clockwise from east (psi = pi/2 - psi_true).
"""

from __future__ import annotations

import math
import os
import sys
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np

from .core import layout as L
from .core.engine import U_OMEGA_O, U_OMEGA_R, U_VO, U_VR, commands, guidance_step, obstacle_params, scheduled_rate, uav_params
from .core.geometry import los_angle, wrap_angle
from .core.kinematics import propagate_arc
from .core.laws import initial_law_state, law_params
from .core.sensors import is_ideal, sensor_params, track
from .core.switching import switch_params
from .errors import LoscaError, ParameterError
from .sim import Problem, avoidance_intervals

__all__ = ["AutopilotGains", "JSBSimAircraft", "SixDofResult", "fly_sixdof", "steady_turn_error"]

G = 9.80665
FT = 0.3048
EARTH_RADIUS = 6_371_000.0
AIRCRAFT = ("J3Cub", "c172p", "c172x")


def _jsbsim():
    try:
        import jsbsim
    except ImportError:
        raise LoscaError("the 6-DOF model needs the 'sixdof' extra: pip install 'losca[sixdof]'") from None
    return jsbsim


@contextmanager
def _quiet():
    """JSBSim prints a banner on stdout at construction: keep our output clean."""
    sys.stdout.flush()
    saved = os.dup(1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        yield
    finally:
        os.dup2(saved, 1)
        os.close(devnull)
        os.close(saved)


@dataclass(frozen=True)
class AutopilotGains:
    """Inner-loop gains (SI: rad, m, s; surface commands normalised to [-1, 1])."""

    bank_limit: float = math.radians(35.0)
    bank_p: float = 2.0  # aileron per rad of bank error
    bank_i: float = 0.3
    roll_rate_d: float = 0.15  # aileron per rad/s of roll rate
    yaw_damper: float = 1.0  # rudder per rad of sideslip (and per rad/s of yaw-rate error, scaled)
    altitude_p: float = 0.015  # pitch command per m of altitude error [rad/m]
    climb_d: float = 0.03  # pitch command per m/s of climb rate
    pitch_limit: float = math.radians(12.0)
    pitch_p: float = 3.0  # elevator per rad of pitch error
    pitch_rate_d: float = 0.8
    speed_p: float = 0.25  # throttle per m/s of airspeed error
    speed_i: float = 0.08
    turn_i: float = 0.5  # turn-rate integral: corrects the coordinated-turn bank for the achieved rate


class JSBSimAircraft:
    """One JSBSim aircraft trimmed in level flight, steered by turn-rate commands.

    ``FGFDMExec`` is not picklable: build one per process.
    """

    def __init__(self, aircraft: str, x: float, y: float, heading: float, speed: float, altitude: float = 300.0,
                 dt: float = 0.01, gains: AutopilotGains = AutopilotGains(), lat0: float = 40.0, lon0: float = -80.0):  # fmt: skip
        if aircraft not in AIRCRAFT:
            raise ParameterError(f"aircraft must be one of {', '.join(AIRCRAFT)} (got {aircraft!r})")
        jsbsim = _jsbsim()
        with _quiet():
            self.fdm = jsbsim.FGFDMExec(jsbsim.get_default_root_dir())
            self.fdm.set_debug_level(0)
            if not self.fdm.load_model(aircraft):
                raise LoscaError(f"JSBSim could not load {aircraft!r}")
        self.fdm.disable_output()
        self.fdm.set_dt(dt)
        self.dt, self.gains, self.lat0, self.lon0 = dt, gains, lat0, lon0
        self.altitude, self.speed = altitude, speed
        lat, lon = self._to_geodetic(x, y)
        fdm = self.fdm
        fdm["ic/h-sl-ft"] = altitude / FT
        fdm["ic/vt-kts"] = speed / 0.514444
        fdm["ic/psi-true-deg"] = math.degrees(math.pi / 2 - heading)
        fdm["ic/lat-geod-deg"], fdm["ic/long-gc-deg"] = lat, lon
        fdm["ic/gamma-deg"] = 0.0
        with _quiet():
            fdm.run_ic()
            fdm["propulsion/magneto_cmd"] = 3
            fdm["fcs/mixture-cmd-norm"] = 1.0
            fdm["propulsion/set-running"] = -1
            fdm["fcs/throttle-cmd-norm"] = 0.6
            fdm["simulation/do_simple_trim"] = 1
        self.trim_throttle = fdm["fcs/throttle-cmd-norm"]
        self.trim_elevator = fdm["fcs/elevator-cmd-norm"]
        self.trim_pitch = fdm["attitude/theta-rad"]
        self.bank_integral = 0.0
        self.speed_integral = 0.0
        self.turn_integral = 0.0
        self.bank_command = 0.0

    def _to_geodetic(self, x: float, y: float) -> tuple[float, float]:
        lat = self.lat0 + math.degrees(y / EARTH_RADIUS)
        lon = self.lon0 + math.degrees(x / (EARTH_RADIUS * math.cos(math.radians(self.lat0))))
        return lat, lon

    def state(self) -> tuple[float, float, float, float]:
        """(x [m] east, y [m] north, heading [rad] ccw from east, true airspeed [m/s])."""
        f = self.fdm
        y = math.radians(f["position/lat-geod-deg"] - self.lat0) * EARTH_RADIUS
        x = math.radians(f["position/long-gc-deg"] - self.lon0) * EARTH_RADIUS * math.cos(math.radians(self.lat0))
        return x, y, wrap_angle(math.pi / 2 - f["attitude/psi-rad"]), f["velocities/vt-fps"] * FT

    def turn_rate(self) -> float:
        """Achieved turn rate, ccw positive [rad/s]."""
        return -self.fdm["velocities/psidot-rad_sec"]

    def bank(self) -> float:
        return self.fdm["attitude/phi-rad"]

    def step(self, turn_rate_command: float, speed_command: float, duration: float) -> None:
        """Hold the commands for ``duration`` [s] through the inner loop (JSBSim's frames at ``dt``)."""
        f, g = self.fdm, self.gains
        for _ in range(max(1, round(duration / self.dt))):
            v = max(f["velocities/vt-fps"] * FT, 1.0)
            self.turn_integral = max(-0.1, min(0.1, self.turn_integral + (turn_rate_command - self.turn_rate()) * self.dt))
            wanted = turn_rate_command + g.turn_i * self.turn_integral
            # Our turn rate is ccw; JSBSim's bank is right-wing-down positive (a clockwise turn).
            bank_cmd = max(-g.bank_limit, min(g.bank_limit, math.atan(-v * wanted / G)))
            self.bank_command = bank_cmd
            error = bank_cmd - f["attitude/phi-rad"]
            self.bank_integral = max(-0.5, min(0.5, self.bank_integral + error * self.dt))
            aileron = g.bank_p * error + g.bank_i * self.bank_integral - g.roll_rate_d * f["velocities/p-rad_sec"]
            rudder = -g.yaw_damper * f["aero/beta-rad"]
            h = f["position/h-sl-ft"] * FT
            climb = f["velocities/h-dot-fps"] * FT
            pitch_cmd = self.trim_pitch + max(-g.pitch_limit, min(g.pitch_limit, g.altitude_p * (self.altitude - h) - g.climb_d * climb))
            pitch_cmd += abs(math.sin(f["attitude/phi-rad"])) * 0.05  # a little back-pressure in the turn
            elevator = self.trim_elevator - (g.pitch_p * (pitch_cmd - f["attitude/theta-rad"]) - g.pitch_rate_d * f["velocities/q-rad_sec"])
            speed_error = speed_command - v
            self.speed_integral = max(-5.0, min(5.0, self.speed_integral + speed_error * self.dt))
            throttle = self.trim_throttle + g.speed_p * speed_error + g.speed_i * self.speed_integral
            f["fcs/aileron-cmd-norm"] = max(-1.0, min(1.0, aileron))
            f["fcs/rudder-cmd-norm"] = max(-1.0, min(1.0, rudder))
            f["fcs/elevator-cmd-norm"] = max(-1.0, min(1.0, elevator))
            f["fcs/throttle-cmd-norm"] = max(0.0, min(1.0, throttle))
            f.run()


def steady_turn_error(aircraft: str = "J3Cub", speed: float = 23.0, turn_rate: float = 0.1, settle: float = 30.0, measure: float = 20.0) -> float:
    """Relative steady-state error of the achieved turn rate for a constant command."""
    craft = JSBSimAircraft(aircraft, 0.0, 0.0, 0.0, speed)
    craft.step(turn_rate, speed, settle)
    rates = []
    for _ in range(int(measure / 0.1)):
        craft.step(turn_rate, speed, 0.1)
        rates.append(craft.turn_rate())
    return abs(float(np.mean(rates)) - turn_rate) / abs(turn_rate)


@dataclass(frozen=True, eq=False)
class SixDofResult:
    """The 6-DOF run's time series at the control rate and its summary."""

    data: dict[str, np.ndarray]
    min_distance: float
    time_of_min_distance: float
    avoidance_intervals: list = field(default_factory=list)


def fly_sixdof(problem: Problem, aircraft: str = "J3Cub", gains: AutopilotGains = AutopilotGains()) -> SixDofResult:
    """Fly ``problem`` (from :func:`losca.sim.build_problem` or a campaign row) with the UAV in JSBSim.

    The bearing is ideal (exact while the detector tracks); the obstacle and virtual target are kinematic.
    """
    p, x0 = problem.p, problem.x0
    uav, law, obstacle, sw, sen = uav_params(p), law_params(p), obstacle_params(p), switch_params(p), sensor_params(p)
    if not is_ideal(sen):
        raise ParameterError("the 6-DOF run supports the ideal sensor only")
    if int(p[L.P_LAW]) >= L.LAW_FULL_INFO:
        raise ParameterError("the 6-DOF run flies the LOS-only laws only")
    dt = problem.dt
    speed = float(p[L.P_VR]) if int(p[L.P_TASK]) == L.TASK_STRAIGHT else float(p[L.P_VT_SPEED])
    craft = JSBSimAircraft(aircraft, x0[L.X_XR], x0[L.X_YR], x0[L.X_PSIR], speed, gains=gains)
    x = list(x0)
    law_state = initial_law_state(law)
    on, tracked, gimbal = 0.0, 0.0, 0.0
    bearing, stamp = math.nan, -math.inf
    rows = []
    for i in range(problem.n_steps + 1):
        t = i * dt
        x[L.X_XR], x[L.X_YR], x[L.X_PSIR], v_true = craft.state()
        d = math.hypot(x[L.X_XO] - x[L.X_XR], x[L.X_YO] - x[L.X_YR])
        lam = los_angle(x[L.X_XR], x[L.X_YR], x[L.X_XO], x[L.X_YO])
        tracked, gimbal = track(tracked, gimbal, wrap_angle(lam - x[L.X_PSIR]), d, sen)
        if tracked:
            bearing, stamp = lam, t
        rate = scheduled_rate(t, problem.schedule_t, problem.schedule_w)
        state = tuple(x)
        on, law_state, omega_ca = guidance_step(t, state, bearing, stamp, on, law_state, law, sw, uav, obstacle, rate, (0.0, 0.0))
        u = commands(t, state, omega_ca, uav, obstacle, rate)
        rows.append((t, *x[:3], v_true, x[L.X_XO], x[L.X_YO], x[L.X_PSIO], d, u[U_OMEGA_R], craft.turn_rate(), craft.bank(), omega_ca, on))
        if i == problem.n_steps:
            break
        craft.step(u[U_OMEGA_R], u[U_VR], dt)
        x[L.X_XO], x[L.X_YO], x[L.X_PSIO] = propagate_arc(x[L.X_XO], x[L.X_YO], x[L.X_PSIO], u[U_VO], u[U_OMEGA_O], dt)
        x[L.X_PSIO] = wrap_angle(x[L.X_PSIO])
        if int(p[L.P_TASK]) == L.TASK_VIRTUAL_TARGET:
            x[L.X_XVT], x[L.X_YVT], x[L.X_PSIVT] = propagate_arc(x[L.X_XVT], x[L.X_YVT], x[L.X_PSIVT], p[L.P_VT_SPEED], p[L.P_VT_RATE], dt)
    names = ("t", "x_r", "y_r", "psi_r", "v_r", "x_o", "y_o", "psi_o", "d", "omega_cmd", "omega", "bank", "omega_ca", "switch")
    table = np.array(rows)
    data = {name: table[:, k] for k, name in enumerate(names)}
    k = int(np.argmin(data["d"]))
    return SixDofResult(data, float(data["d"][k]), float(data["t"][k]), avoidance_intervals(data["t"], data["switch"]))


def _fly_row(args) -> tuple[float, float]:
    """Worker: one campaign encounter in 6-DOF (each process builds its own JSBSim)."""
    p, x0, schedule_t, schedule_w, n_steps, aircraft = args
    result = fly_sixdof(Problem(None, None, True, p, x0, schedule_t, schedule_w, n_steps), aircraft)
    return result.min_distance, result.time_of_min_distance


def sixdof_campaign(spec, n: int, seed: int = 0, workers: int = 2, aircraft: str = "J3Cub") -> dict:
    """The first ``n`` encounters of ``spec`` (same draws as ``losca campaign`` with ``seed``), flown with
    avoidance in 6-DOF and kinematically (full horizon, no early stop, for both)."""
    from concurrent.futures import ProcessPoolExecutor

    from .encounters import draw_encounters, lower
    from .engine import run_batch

    if n < 1 or n > spec.shard_size:
        raise ParameterError(f"n must lie in [1, {spec.shard_size}] (got {n})")
    if not 1 <= workers <= 64:
        raise ParameterError(f"workers must lie in [1, 64] (got {workers})")
    _jsbsim()
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(0,)))
    draws = draw_encounters(spec, rng, 0, spec.shard_size)
    batch = lower(spec, draws, True).rows(slice(0, n))
    batch.p[:, L.P_STOP_RANGE] = math.inf
    kinematic = run_batch(batch).min_distance
    jobs = [(batch.p[j], batch.x0[j], batch.schedule_t[j], batch.schedule_w[j], batch.n_steps, aircraft) for j in range(n)]
    with ProcessPoolExecutor(max_workers=workers) as pool:
        sixdof = np.array([m for m, _ in pool.map(_fly_row, jobs)])
    nmac = spec.nmac_distance
    shift = sixdof - kinematic
    return {
        "spec": spec.id,
        "encounters": n,
        "seed": seed,
        "aircraft": aircraft,
        "nmac_rate_sixdof": float(np.mean(sixdof < nmac)),
        "nmac_rate_kinematic": float(np.mean(kinematic < nmac)),
        "nmac_verdicts_differ": int(np.sum((sixdof < nmac) != (kinematic < nmac))),
        "min_distance_shift_mean": float(shift.mean()),
        "min_distance_shift_median": float(np.median(shift)),
        "min_distance_shift_p05_p95": [float(np.quantile(shift, 0.05)), float(np.quantile(shift, 0.95))],
        "min_distance_sixdof": sixdof.tolist(),
        "min_distance_kinematic": kinematic.tolist(),
    }
