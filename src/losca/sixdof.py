"""6-DOF validation: the LOS law flown on a JSBSim fixed-wing model through an inner-loop autopilot.

Needs the ``[sixdof]`` extra (PyPI ``jsbsim``; the aircraft shipped in the wheel: J3Cub flies near the
paper's 23 m/s, c172p/c172x need about 30 m/s and more). The guidance is the kinematic engine's own
kernels — the sensor (:func:`~losca.core.sensors.sense`: detection, gimbal, frames, noise, latency,
dropouts), the guidance step (:func:`~losca.core.engine.guidance_step`, through ``guidance``: the switch and the law with its
memory) and the task/saturation — fed from the JSBSim state at the control rate; the obstacle and the virtual target stay kinematic
(exact arcs, :func:`~losca.core.kinematics.propagate_arc`).

Inner loop (gains below, tuned on J3Cub at 23 m/s):
turn-rate command -> coordinated-turn bank phi = atan(V omega / g), limited -> aileron PI-D on the bank
error; rudder against sideslip; altitude hold -> pitch command -> elevator PD; airspeed hold on the
throttle (PI). The engine is started and the aircraft trimmed (JSBSim's full trim) before the run.
JSBSim's frame: heading clockwise from north; ours counter-clockwise from east (psi = pi/2 - psi_true).
"""

from __future__ import annotations

import io
import math
import os
import sys
from contextlib import contextmanager, redirect_stdout
from dataclasses import dataclass, field, replace

import numpy as np

from . import defaults as D
from .core.dispatch import CommandNaNError, LawStepError
from .core.engine import (
    OBSTACLE,
    OBSTACLE_TURN_SCHEDULE,
    RUN,
    STATE,
    TASK_VIRTUAL_TARGET,
    UAV,
    guidance,
    obstacle_command,
    obstacle_hold,
    scheduled_rate,
    task_command,
)
from .core.geometry import wrap_angle
from .core.kinematics import propagate_arc
from .core.laws import saturate
from .core.sensors import SENSOR_MEMORY, is_ideal, queue_depth, sense
from .core.switching import NEVER, SWITCH, THREAT_MEMORY
from .errors import LoscaError, ParameterError, check_number, check_numbers
from .flight.engine import Batch, check_batch, entry_point, law_arguments, law_compiles
from .flight.sim import avoidance_intervals
from .reprs import compact_repr

__all__ = ["AutopilotGains", "JSBSimAircraft", "SixDofResult", "eta_loop_margins", "fly_sixdof", "in_run_figures", "steady_turn_error", "turn_rate_response"]

G = 9.80665
FT = 0.3048
EARTH_RADIUS = 6_371_000.0
AIRCRAFT = ("J3Cub", "c172p", "c172x")
TRIMMED_SPEEDS = {"J3Cub": (18.0, 46.0), "c172p": (26.0, 68.0), "c172x": (22.0, 64.0)}
"""Airspeeds [m/s] at which each aircraft trimmed in level flight at 300 m, tried every 2 m/s from 4 to
88 m/s (JSBSim 1.3.3, 2026-12-25; docs/sixdof.md): what an error says where a trim fails. A test checks
that each end trims and that 2 m/s beyond it does not."""


def _jsbsim():
    try:
        import jsbsim
    except ImportError:
        raise LoscaError("the 6-DOF model needs the 'sixdof' extra: pip install 'losca[sixdof]'") from None
    return jsbsim


@contextmanager
def _quiet():
    """JSBSim prints a banner at its first construction in a process, through Python's ``sys.stdout``
    (its default logger) or, in older versions, C++'s: keep our output clean, including where
    ``sys.stdout`` is not the process's (``losca.cli.main`` called from Python, a notebook)."""
    sys.stdout.flush()
    saved = os.dup(1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        with redirect_stdout(io.StringIO()):
            yield
    finally:
        os.dup2(saved, 1)
        os.close(devnull)
        os.close(saved)


@dataclass(frozen=True)
class AutopilotGains:
    """Inner-loop gains (SI: rad, m, s; surface commands normalised to [-1, 1])."""

    bank_limit: float = math.radians(35.0)
    bank_p: float = 6.0  # aileron per rad of bank error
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
    turn_i: float = 0.2  # course-rate integral: corrects the coordinated-turn bank for the achieved rate


READS = (
    "velocities/vt-fps", "attitude/phi-rad", "velocities/p-rad_sec", "aero/beta-rad", "position/h-sl-ft", "velocities/h-dot-fps",
    "attitude/theta-rad", "velocities/q-rad_sec", "velocities/v-north-fps", "velocities/v-east-fps", "position/lat-geod-deg", "position/long-gc-deg",
)  # fmt: skip
WRITES = ("fcs/aileron-cmd-norm", "fcs/rudder-cmd-norm", "fcs/elevator-cmd-norm", "fcs/throttle-cmd-norm")
"""The JSBSim properties read and written at every frame, through property nodes looked up once
(a lookup by name each time cost about a tenth of the 6-DOF run)."""


class JSBSimAircraft:
    """One JSBSim aircraft trimmed in level flight, steered by turn-rate commands.

    ``FGFDMExec`` is not picklable: build one per process.
    """

    def __init__(self, aircraft: str, x: float, y: float, heading: float, speed: float, altitude: float = 300.0,
                 dt: float = 0.01, gains: AutopilotGains = AutopilotGains(), lat0: float = 40.0, lon0: float = -80.0):  # fmt: skip
        if aircraft not in AIRCRAFT:
            raise ParameterError(f"aircraft must be one of {', '.join(AIRCRAFT)} (got {aircraft!r})")
        check_number("speed", speed, 1.0, 340.0, "m/s")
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
            try:
                fdm["simulation/do_simple_trim"] = 1
            except jsbsim.TrimFailureError:
                ranges = ", ".join(f"{a} {low:g}-{high:g}" for a, (low, high) in TRIMMED_SPEEDS.items())
                raise LoscaError(
                    f"JSBSim cannot trim the {aircraft} in level flight at {speed:g} m/s and {altitude:g} m; the aircraft trim at "
                    f"about {ranges} m/s: give the UAV a speed its aircraft can fly, or choose another aircraft (`aircraft`, --aircraft)"
                ) from None
        self.trim_throttle = fdm["fcs/throttle-cmd-norm"]
        self.trim_elevator = fdm["fcs/elevator-cmd-norm"]
        self.trim_pitch = fdm["attitude/theta-rad"]
        node = fdm.get_property_manager().get_node
        (self._vt, self._phi, self._p, self._beta, self._h, self._h_dot, self._theta, self._q,
         self._v_north, self._v_east, self._lat, self._lon) = (node(name).get_double_value for name in READS)  # fmt: skip
        self._aileron, self._rudder, self._elevator, self._throttle = (node(name).set_double_value for name in WRITES)
        self.bank_integral = 0.0
        self.speed_integral = 0.0
        self.turn_integral = 0.0
        self.bank_command = 0.0
        self.course_rate = 0.0

    def _to_geodetic(self, x: float, y: float) -> tuple[float, float]:
        lat = self.lat0 + math.degrees(y / EARTH_RADIUS)
        lon = self.lon0 + math.degrees(x / (EARTH_RADIUS * math.cos(math.radians(self.lat0))))
        return lat, lon

    def course(self) -> float:
        """Direction of the horizontal velocity, ccw from east [rad]: the Dubins model's heading psi_r.

        Not the body's yaw angle, which sideslip and the Dutch roll move away from the direction of flight.
        """
        return math.atan2(self._v_north(), self._v_east())

    def state(self) -> tuple[float, float, float, float]:
        """(x [m] east, y [m] north, course [rad] ccw from east, true airspeed [m/s])."""
        y = math.radians(self._lat() - self.lat0) * EARTH_RADIUS
        x = math.radians(self._lon() - self.lon0) * EARTH_RADIUS * math.cos(math.radians(self.lat0))
        return x, y, self.course(), self._vt() * FT

    def turn_rate(self) -> float:
        """Achieved turn rate: the course's rate over the last JSBSim frame, ccw positive [rad/s]."""
        return self.course_rate

    def bank(self) -> float:
        return self._phi()

    def step(self, turn_rate_command: float, speed_command: float, duration: float) -> None:
        """Hold the commands for ``duration`` [s] through the inner loop (JSBSim's frames at ``dt``)."""
        g, dt, run = self.gains, self.dt, self.fdm.run
        vt, phi, p, beta, h_sl, h_dot, theta, q = self._vt, self._phi, self._p, self._beta, self._h, self._h_dot, self._theta, self._q
        aileron_cmd, rudder_cmd, elevator_cmd, throttle_cmd = self._aileron, self._rudder, self._elevator, self._throttle
        for _ in range(max(1, round(duration / dt))):
            v = max(vt() * FT, 1.0)
            self.turn_integral = max(-0.1, min(0.1, self.turn_integral + (turn_rate_command - self.course_rate) * dt))
            wanted = turn_rate_command + g.turn_i * self.turn_integral
            # Our turn rate is ccw; JSBSim's bank is right-wing-down positive (a clockwise turn).
            bank_cmd = max(-g.bank_limit, min(g.bank_limit, math.atan(-v * wanted / G)))
            self.bank_command = bank_cmd
            bank = phi()
            error = bank_cmd - bank
            self.bank_integral = max(-0.5, min(0.5, self.bank_integral + error * dt))
            aileron = g.bank_p * error + g.bank_i * self.bank_integral - g.roll_rate_d * p()
            rudder = -g.yaw_damper * beta()
            h = h_sl() * FT
            climb = h_dot() * FT
            pitch_cmd = self.trim_pitch + max(-g.pitch_limit, min(g.pitch_limit, g.altitude_p * (self.altitude - h) - g.climb_d * climb))
            pitch_cmd += abs(math.sin(bank)) * 0.05  # a little back-pressure in the turn
            elevator = self.trim_elevator - (g.pitch_p * (pitch_cmd - theta()) - g.pitch_rate_d * q())
            speed_error = speed_command - v
            self.speed_integral = max(-5.0, min(5.0, self.speed_integral + speed_error * dt))
            throttle = self.trim_throttle + g.speed_p * speed_error + g.speed_i * self.speed_integral
            aileron_cmd(max(-1.0, min(1.0, aileron)))
            rudder_cmd(max(-1.0, min(1.0, rudder)))
            elevator_cmd(max(-1.0, min(1.0, elevator)))
            throttle_cmd(max(0.0, min(1.0, throttle)))
            before = self.course()
            run()
            self.course_rate = wrap_angle(self.course() - before) / dt


def steady_turn_error(aircraft: str = "J3Cub", speed: float = D.UAV_SPEED, turn_rate: float = 0.1, settle: float = 30.0, measure: float = 20.0,
                      gains: AutopilotGains = AutopilotGains()) -> float:  # fmt: skip
    """Relative steady-state error of the achieved turn rate for a constant command ``turn_rate`` [rad/s],
    held ``settle`` [s], then averaged over ``measure`` [s]."""
    if check_number("turn_rate", turn_rate, -1.0, 1.0, "rad/s") == 0.0:
        raise ParameterError("turn_rate must not be 0 rad/s (the error is relative to it)")
    check_number("settle", settle, 0.0, 3600.0, "s")
    check_number("measure", measure, 0.1, 3600.0, "s")
    craft = JSBSimAircraft(aircraft, 0.0, 0.0, 0.0, speed, gains=gains)
    craft.step(turn_rate, speed, settle)
    rates = []
    for _ in range(int(measure / 0.1)):
        craft.step(turn_rate, speed, 0.1)
        rates.append(craft.turn_rate())
    return abs(float(np.mean(rates)) - turn_rate) / abs(turn_rate)


LOOP_FREQUENCIES = tuple(float(w) for w in np.geomspace(0.1, 8.0, 20))
"""Frequencies of the measured turn-rate response [rad/s]: 0.1 to 8 rad/s, evenly on a log scale."""


def turn_rate_response(frequencies=LOOP_FREQUENCIES, aircraft: str = "J3Cub", speed: float = D.UAV_SPEED, amplitude: float = 0.03,
                       gains: AutopilotGains = AutopilotGains()) -> np.ndarray:  # fmt: skip
    """Measured frequency response H(j w) from the commanded to the achieved turn rate (course rate).

    For each frequency the trimmed aircraft is driven by ``amplitude sin(w t)`` [rad/s] about straight
    flight; after two periods (one below 0.5 rad/s) the achieved rate's first harmonic is fitted by least
    squares over three periods.

    Returns
    -------
    numpy.ndarray
        Complex H at each frequency (``abs`` the gain, ``angle`` the phase [rad]).
    """
    frequencies = check_numbers("frequencies [rad/s]", frequencies, 1e-3, 100.0)
    check_number("amplitude", amplitude, 1e-6, 1.0, "rad/s")
    response = []
    for w in frequencies:
        craft = JSBSimAircraft(aircraft, 0.0, 0.0, 0.0, speed, gains=gains)
        period = 2.0 * math.pi / w
        settle = (2 if w > 0.5 else 1) * period
        steps = int(round((settle + 3.0 * period) / craft.dt))
        t = np.arange(1, steps + 1) * craft.dt
        achieved = np.empty(steps)
        for i in range(steps):
            craft.step(amplitude * math.sin(w * (t[i] - craft.dt)), speed, craft.dt)
            achieved[i] = craft.turn_rate()
        fit = t >= settle
        basis = np.column_stack([np.sin(w * t[fit]), np.cos(w * t[fit]), np.ones(fit.sum())])
        in_phase, quadrature, _ = np.linalg.lstsq(basis, achieved[fit], rcond=None)[0]
        response.append(complex(in_phase, quadrature) / amplitude)
    return np.array(response)


def _where_phase(frequencies, response, phase_deg: float) -> float:
    """First frequency at which the (unwrapped) phase of H falls to ``phase_deg``, log-interpolated; NaN if never."""
    phase = np.degrees(np.unwrap(np.angle(response)))
    below = np.nonzero(phase <= phase_deg)[0]
    if below.size == 0 or below[0] == 0:
        return math.nan
    i = below[0]
    log_w = np.interp(phase_deg, [phase[i], phase[i - 1]], np.log([frequencies[i], frequencies[i - 1]]))
    return float(np.exp(log_w))


def _gain_at(frequencies, response, w: float) -> float:
    return float(np.exp(np.interp(math.log(w), np.log(frequencies), np.log(np.abs(response)))))


def eta_loop_margins(k: float, frequencies, response) -> dict:
    """Margins of the linearised eta loop, Eq. (3) with omega_ca = -k eta, on the measured airframe.

    eta' = omega - lambda' and omega = H(s) omega_cmd, so the loop broken at the command is
    L(s) = k H(s) / s. Interpolated on the measured grid (log frequency).

    Returns
    -------
    dict
        ``crossover_frequency`` [rad/s] (|L| = 1), ``phase_margin_deg`` (180 deg + arg L there),
        ``gain_margin`` (1 / |L| where arg L = -180 deg; inf if the phase never gets there on the grid),
        ``k_max_for_45deg`` [rad/s]: the largest gain whose phase margin is still 45 deg.
    """
    check_number("k", k, 1e-9, 1e6, "rad/s")
    w = check_numbers("frequencies [rad/s]", frequencies, 1e-9, math.inf)
    response = np.asarray(response, dtype=complex)
    if response.shape != w.shape or w.size < 2 or np.any(np.diff(w) <= 0.0):
        raise ParameterError(
            f"frequencies must increase and response must hold one value for each (got {w.size} frequencies, response of shape {response.shape})"
        )
    loop = k * np.abs(response) / w
    crossing = np.nonzero(loop <= 1.0)[0]
    if crossing.size == 0 or crossing[0] == 0:
        raise ParameterError(f"k = {k} puts the crossover outside the measured frequencies [{w[0]}, {w[-1]}] rad/s")
    i = crossing[0]
    crossover = float(np.exp(np.interp(0.0, [np.log(loop[i]), np.log(loop[i - 1])], np.log([w[i], w[i - 1]]))))
    phase = np.degrees(np.unwrap(np.angle(response)))
    phase_at = float(np.interp(math.log(crossover), np.log(w), phase))
    w180 = _where_phase(w, response, -90.0)
    w45 = _where_phase(w, response, -45.0)
    return {
        "k": k,
        "crossover_frequency": crossover,
        "phase_margin_deg": 90.0 + phase_at,
        "gain_margin": math.inf if math.isnan(w180) else w180 / (k * _gain_at(w, response, w180)),
        "k_max_for_45deg": math.nan if math.isnan(w45) else w45 / _gain_at(w, response, w45),
    }


BANK_SETTLE_S = 10.0
"""Avoidance time after which the bank angle's oscillation is measured [s]."""
TREND_WINDOW_S = 10.0
"""Width of the centred moving average that separates the manoeuvre from the oscillation about it [s]."""


def in_run_figures(result: SixDofResult) -> dict:
    """Figures measured on the 6-DOF run itself, over its avoidance interval (switch on).

    Returns
    -------
    dict
        ``turn_rate_error_rms`` [rad/s]: RMS of commanded minus achieved turn rate while avoiding;
        ``bank_oscillation_amplitude`` [deg]: the largest departure of the bank angle from its
        :data:`TREND_WINDOW_S` moving average (the manoeuvre itself), from :data:`BANK_SETTLE_S` after
        the switch first turns on to when it last turns off (NaN when avoidance is shorter);
        ``avoidance_time`` [s].
    """
    from scipy.ndimage import uniform_filter1d

    data = result.data
    on = data["switch"] != 0.0
    if not on.any():
        return {"turn_rate_error_rms": math.nan, "bank_oscillation_amplitude": math.nan, "avoidance_time": 0.0}
    error = data["omega_cmd"][on] - data["omega"][on]
    t = data["t"]
    first, last = t[on][0], t[on][-1]
    dt = float(t[1] - t[0])
    bank = np.degrees(data["bank"])
    trend = uniform_filter1d(bank, size=max(1, int(round(TREND_WINDOW_S / dt))), mode="nearest")
    late = on & (t >= first + BANK_SETTLE_S) & (t <= last)
    departure = np.abs(bank - trend)[late]
    return {
        "turn_rate_error_rms": float(np.sqrt(np.mean(error**2))),
        "bank_oscillation_amplitude": float(departure.max()) if departure.size else math.nan,
        "avoidance_time": float(last - first),
    }


@dataclass(frozen=True, eq=False)
class SixDofResult:
    """The 6-DOF run's time series at the control rate and its summary."""

    __repr__ = compact_repr

    data: dict[str, np.ndarray]
    min_distance: float
    time_of_min_distance: float
    avoidance_intervals: list = field(default_factory=list)


def fly_sixdof(batch: Batch, aircraft: str = "J3Cub", gains: AutopilotGains = AutopilotGains()) -> SixDofResult:
    """Fly the first encounter of ``batch`` (a lowered scenario or campaign row) with the UAV in JSBSim.

    Every LOS-only law and every sensor is flown through the kinematic engine's own guidance and
    sensor kernels at the control rate; the obstacle and the virtual target are kinematic.
    Full-information baselines are refused: they read the true state, which 6-DOF validation of an
    LOS-only law does not need.

    Parameters
    ----------
    batch : Batch
        Lowered encounters; row 0 is flown.
    aircraft : str
        JSBSim aircraft shipped in the wheel.
    gains : AutopilotGains
        Inner-loop gains.

    Returns
    -------
    SixDofResult
        The time series at the control rate and the minimum distance [m].
    """
    check_batch(batch)
    if batch.law.law.full_info:
        raise ParameterError(f"the 6-DOF run flies LOS-only laws only (got the full-info baseline {batch.law.name!r})")
    if batch.intruders is not None and not np.isnan(batch.intruders[0, :, 0]).all():
        raise ParameterError("the 6-DOF run flies the obstacle alone (the encounter has further intruders)")
    row = batch.rows(slice(0, 1))
    uav, obstacle, sw, sen = (tuple(getattr(row, g)[0]) for g in ("uav", "obstacle", "switch", "sensor"))
    with law_compiles(row.law.law):
        law, _, memory = law_arguments(row.law.key)
    params = np.ascontiguousarray(row.params[0], dtype=np.float64)
    x0 = row.x0[0]
    dt = float(row.run[0, RUN.dt])
    s = STATE
    virtual_target = uav[UAV.task] == TASK_VIRTUAL_TARGET
    speed = uav[UAV.vt_speed] if virtual_target else uav[UAV.speed]
    craft = JSBSimAircraft(aircraft, x0[s.x_r], x0[s.y_r], x0[s.psi_r], speed, gains=gains)
    x = list(x0)
    omega_max = uav[UAV.turn_rate_max]
    ideal = is_ideal(sen)
    depth = queue_depth(sen, dt)
    queues = np.empty(depth), np.empty(depth), np.empty(depth)
    sensing, rng, threat, on = SENSOR_MEMORY, np.uint64(row.seeds[0]), THREAT_MEMORY, 0.0
    uses_bearing = sw[SWITCH.mode] != NEVER
    scheduled = obstacle[OBSTACLE.kind] == OBSTACLE_TURN_SCHEDULE
    schedule_t, schedule_w = row.schedule_t[0], row.schedule_w[0]
    x_r, y_r, psi_r, x_o, y_o, psi_o, x_vt, y_vt, psi_vt = s.x_r, s.y_r, s.psi_r, s.x_o, s.y_o, s.psi_o, s.x_vt, s.y_vt, s.psi_vt
    rows = []
    step = None
    for i in range(row.n_steps + 1):
        t = i * dt
        x[x_r], x[y_r], x[psi_r], v_true = craft.state()
        d = math.hypot(x[x_o] - x[x_r], x[y_o] - x[y_r])
        sensing, rng, bearing, stamp, _ = sense(t, dt, x[x_r], x[y_r], x[psi_r], x[x_o], x[y_o], d, 0.0, uses_bearing, sen, ideal, sensing, rng, *queues)
        rng = np.uint64(rng)  # numba hands a uint64 back as a Python int
        state = tuple(x)
        rate = scheduled_rate(t, schedule_t, schedule_w)
        v_r, omega_tr = task_command(state, uav)
        v_o, omega_o = obstacle_command(state, obstacle, rate)
        arguments = (law, t, state, v_r, v_o, bearing, stamp, on, memory, threat, params, sw, omega_max)
        if step is None:
            with law_compiles(row.law.law):
                step = entry_point(guidance, *arguments)
        try:
            on, memory, threat, omega_ca = step(*arguments)
        except LawStepError:
            raise LoscaError(
                f"law {row.law.label!r}: its command raised an exception at t = {t:g} s of the 6-DOF run"
                " (its compiled step cannot pass the exception on: call the command with that step's inputs to see it)"
            ) from None
        except CommandNaNError:
            raise LoscaError(f"law {row.law.label!r} commanded a turn rate of NaN at t = {t:g} s of the 6-DOF run") from None
        omega_r = saturate(omega_tr + omega_ca, -omega_max, omega_max)
        rows.append((t, *x[:3], v_true, x[x_o], x[y_o], x[psi_o], d, omega_r, craft.turn_rate(), craft.bank(), omega_ca, on))
        if i == row.n_steps:
            break
        craft.step(omega_r, v_r, dt)
        if scheduled:
            x[x_o], x[y_o], x[psi_o], _, _ = obstacle_hold(
                x[x_o], x[y_o], x[psi_o], math.cos(x[psi_o]), math.sin(x[psi_o]), v_o, omega_o, t, dt, schedule_t, schedule_w
            )
        else:
            x[x_o], x[y_o], x[psi_o] = propagate_arc(x[x_o], x[y_o], x[psi_o], v_o, omega_o, dt)
        x[psi_o] = wrap_angle(x[psi_o])
        if virtual_target:
            x[x_vt], x[y_vt], x[psi_vt] = propagate_arc(x[x_vt], x[y_vt], x[psi_vt], uav[UAV.vt_speed], uav[UAV.vt_turn_rate], dt)
    names = ("t", "x_r", "y_r", "psi_r", "v_r", "x_o", "y_o", "psi_o", "d", "omega_cmd", "omega", "bank", "omega_ca", "switch")
    table = np.array(rows)
    data = {name: table[:, k] for k, name in enumerate(names)}
    k = int(np.argmin(data["d"]))
    return SixDofResult(data, float(data["d"][k]), float(data["t"][k]), avoidance_intervals(data["t"], data["switch"]))


def _fly_row(args) -> tuple[float, float]:
    """Worker: one campaign encounter in 6-DOF (each process builds its own JSBSim)."""
    batch, aircraft = args
    result = fly_sixdof(batch, aircraft)
    return result.min_distance, result.time_of_min_distance


def sixdof_campaign(spec, n: int, seed: int = 0, workers: int = 2, aircraft: str = "J3Cub", progress=None) -> dict:
    """The first ``n`` encounters of ``spec`` (same draws as ``losca campaign`` with ``seed``), flown with
    avoidance in 6-DOF and kinematically (full horizon, no early stop, for both)."""
    from concurrent.futures import ProcessPoolExecutor

    from .evaluation.encounters import draw_encounters, lower
    from .flight.engine import run_batch
    from .seeds import generator

    if n < 1 or n > spec.shard_size:
        raise ParameterError(f"n must lie in [1, {spec.shard_size}] (got {n})")
    if not 1 <= workers <= 64:
        raise ParameterError(f"workers must lie in [1, 64] (got {workers})")
    _jsbsim()
    draws = draw_encounters(spec, generator(seed, 0), 0, spec.shard_size)
    batch = lower(spec, draws, True).rows(slice(0, n))
    run = batch.run.copy()
    run[:, RUN.stop_range] = math.inf
    batch = replace(batch, run=run)
    kinematic = run_batch(batch).min_distance
    jobs = [(batch.rows(slice(j, j + 1)), aircraft) for j in range(n)]
    flown = []
    with ProcessPoolExecutor(max_workers=workers) as pool:
        for minimum, _ in pool.map(_fly_row, jobs):
            flown.append(minimum)
            if progress:
                progress(len(flown))
    sixdof = np.array(flown)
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
        "nmac_verdict_agreement": float(np.mean((sixdof < nmac) == (kinematic < nmac))),
        "min_distance_shift_mean": float(shift.mean()),
        "min_distance_shift_median": float(np.median(shift)),
        "min_distance_shift_p05_p95": [float(np.quantile(shift, 0.05)), float(np.quantile(shift, 0.95))],
        "min_distance_sixdof": sixdof.tolist(),
        "min_distance_kinematic": kinematic.tolist(),
    }
