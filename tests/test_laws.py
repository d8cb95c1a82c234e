"""Laws and their saturation, and the switch."""

import inspect
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from losca import simulate
from losca.core import laws as law_module
from losca.core.laws import (
    attacker_speed,
    attacker_turn_rate,
    paper_law,
    saturate,
    tracking_speed,
    tracking_turn_rate,
)
from losca.core.layout import pack
from losca.core.switching import DETECTION, SWITCH, TIME, update_switch
from losca.flight.laws import SIGNATURES, get_law, law_names

finite = st.floats(-1e4, 1e4)
angle = st.floats(-10, 10)


def test_paper_law_signs():
    assert paper_law(0.0, math.pi / 2, 1.1, 1.0) == pytest.approx(0.0)  # tangent, obstacle on the left
    assert paper_law(0.2, math.pi / 2, 1.1, 1.0) == pytest.approx(-0.22)  # eta > 0: turn away (right)
    assert paper_law(math.pi, math.pi / 2, 1.1, -1.0) == pytest.approx(0.0)  # mirrored: obstacle on the right


FORBIDDEN = {"x_o", "y_o", "psi_o", "rel_x", "rel_y", "obstacle_vx", "obstacle_vy", "distance", "los_angle", "range_rate", "los_rate", "STATE", "OBSTACLE"}


def test_los_laws_cannot_read_range_or_obstacle_velocity():
    """Fails if an LOS-only law's code path gains access to the true state."""
    assert not {"rel_x", "rel_y", "obstacle_vx", "obstacle_vy"} & set(SIGNATURES["los"])
    los = [get_law(n) for n in law_names() if not get_law(n).full_info]
    assert {law.name for law in los} >= {"none", "paper", "mirrored", "biased", "adaptive"}
    for law in los:
        function = law.command.py_func
        assert tuple(inspect.signature(function).parameters) == SIGNATURES["los"], law.name
        assert not FORBIDDEN & set(function.__code__.co_names), law.name
    for fn in (law_module.tangent_step, law_module.filter_bearing, law_module.track_bearing, law_module.drift_decided, law_module.paper_law):
        assert not FORBIDDEN & set(fn.py_func.__code__.co_names), fn.__name__


@settings(deadline=None)
@given(finite, finite, angle, finite, finite, angle)
def test_tracking_laws_saturate(xr, yr, psir, xv, yv, psiv):
    v = tracking_speed(xr, yr, psir, xv, yv, psiv, 23.0, 10.0, 18.0, 32.0)
    w = tracking_turn_rate(xr, yr, psir, xv, yv, psiv, 0.1, 10.0, 7.0, 0.2)
    assert 18.0 <= v <= 32.0
    assert -0.2 <= w <= 0.2


@given(finite, finite, angle, finite, finite)
def test_attacker_laws_saturate(xo, yo, psio, xr, yr):
    assert 18.0 <= attacker_speed(xo, yo, psio, xr, yr, 10.0, 18.0, 32.0) <= 32.0
    assert -0.2 <= attacker_turn_rate(xo, yo, psio, xr, yr, 10.0, 0.2) <= 0.2


def test_tracking_on_target_gives_feedforward():
    assert tracking_speed(0, 0, 0.3, 0, 0, 0.3, 23.0, 10.0, 18.0, 32.0) == pytest.approx(23.0)
    assert tracking_turn_rate(0, 0, 0.3, 0, 0, 0.3, 0.1, 10.0, 7.0, 0.2) == pytest.approx(0.1)


def test_attacker_turns_toward_the_uav():
    assert attacker_turn_rate(0.0, 0.0, 0.0, 100.0, 50.0, 10.0, 0.2) > 0  # UAV to the left: turn left
    assert attacker_turn_rate(0.0, 0.0, 0.0, 100.0, -50.0, 10.0, 0.2) < 0


def test_saturate():
    assert saturate(5.0, -1.0, 1.0) == 1.0 and saturate(-5.0, -1.0, 1.0) == -1.0 and saturate(0.5, -1.0, 1.0) == 0.5


def test_total_turn_rate_saturated_in_runs(scenario1, scenario2):
    for result in (simulate(scenario1, obstacle_speed=23.0), simulate(scenario2)):
        assert np.abs(result.data["omega_r"]).max() <= 0.2
        assert np.abs(result.data["omega_r"]).max() == pytest.approx(0.2)  # the bound is reached
        assert result.data["v_r"].min() >= 18.0 and result.data["v_r"].max() <= 32.0


def _switch(**values):
    fields = {name: 0.0 for name in SWITCH._fields} | values
    return tuple(pack(SWITCH, fields))


def test_time_switch():
    p = _switch(mode=TIME, t_on=10.0, t_off=20.0)
    assert [update_switch(t, 0.0, 0.0, p) for t in (9.99, 10.0, 19.99, 20.0)] == [0.0, 1.0, 1.0, 0.0]


def test_detection_hysteresis_lives_in_the_sensor():
    from losca.core.sensors import SENSOR, track
    from losca.flight.sensors import SensorSpec, sensor_rows

    omni = tuple(sensor_rows(SensorSpec(), 500.0, 800.0))
    tracked, trace = 0.0, []
    for d in (900.0, 600.0, 500.0, 700.0, 800.0, 800.1, 700.0):
        tracked, _ = track(tracked, 0.0, 0.3, 0.0, d, omni)
        trace.append(tracked)
    assert trace == [0.0, 0.0, 1.0, 1.0, 1.0, 0.0, 0.0]
    narrow = tuple(sensor_rows(SensorSpec(half_fov_deg=math.degrees(0.5), pan_limit_deg=0.0, half_vfov_deg=20.0), 500.0, 800.0))
    assert narrow[SENSOR.half_fov] == pytest.approx(0.5)
    assert track(0.0, 0.0, 0.6, 0.0, 100.0, narrow)[0] == 0.0  # outside the field of regard
    assert track(1.0, 0.0, 0.6, 0.0, 100.0, narrow)[0] == 0.0  # leaves the field of view
    assert track(0.0, 0.0, 0.1, math.radians(19.0), 100.0, narrow)[0] == 1.0
    assert track(0.0, 0.0, 0.1, math.radians(21.0), 100.0, narrow)[0] == 0.0  # above the vertical field of view
    assert track(1.0, 0.0, 0.1, math.radians(-21.0), 100.0, narrow)[0] == 0.0  # leaves it below
    assert track(0.0, 0.0, 0.1, math.radians(89.0), 100.0, omni)[0] == 1.0


def test_detection_switch_follows_the_bearing_stream():
    released = _switch(mode=DETECTION, latched=0.0)
    assert [update_switch(0.0, s, on, released) for s, on in ((0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0))] == [0.0, 1.0, 1.0, 0.0]
    latched = _switch(mode=DETECTION, latched=1.0)
    assert update_switch(0.0, 0.0, 1.0, latched) == 1.0


def test_switch_recorded_every_step(scenario1):
    result = simulate(scenario1)
    t, switch = result.data["t"], result.data["switch"]
    assert np.all(switch[t < 33.0] == 0.0) and np.all(switch[t >= 33.0] == 1.0)
    assert result.avoidance_intervals == [(33.0, 300.0)]


def test_bearing_filter_is_calibrated_on_a_noisy_drift():
    """Bearings at 30 Hz with 0.5 deg noise, 5 s: on a rate that walks as the filter assumes, the rate error is
    unbiased and its spread is the filter's own standard deviation (stated: within 15 %, 600 streams); on a
    constant drift the filter is conservative (spread below its standard deviation) and resolves 0.004 rad/s."""
    from losca.core.laws import track_bearing

    sigma, walk, h, rng = math.radians(0.5), 1e-5, 1.0 / 30.0, np.random.default_rng(7)
    for walking in (True, False):
        errors, stds = [], []
        for _ in range(600):
            memory, bearing, rate = (0.0, 0.0, 0.0, 0.0, 0.0, -math.inf, 0.0), 0.3, 0.2 * rng.standard_normal()
            for i in range(151):
                if i:
                    step = math.sqrt(walk * h) * rng.standard_normal() if walking else 0.0
                    bearing += rate * h + step * h / 2.0
                    rate += step
                memory = track_bearing(bearing + sigma * rng.standard_normal(), i * h, *memory, sigma * sigma, walk, 0.2)
            errors.append(memory[1] - rate)
            stds.append(math.sqrt(memory[4]))
        errors = np.array(errors)
        assert abs(errors.mean()) < 3.0 * errors.std() / math.sqrt(errors.size)
        if walking:
            assert errors.std() == pytest.approx(np.mean(stds), rel=0.15)
        else:
            assert errors.std() < np.mean(stds) < 0.004


def test_turn_law_turns_at_the_full_rate_then_holds_the_heading(scenario1):
    """The open-loop manoeuvre of the hindsight bound: 5 s at the 0.2 rad/s limit from the switch-on is
    1.0 rad exactly (exact arcs), after which the heading reached is held."""
    data = simulate(scenario1, law="turn:side=right:duration=5").data
    t, psi = data["t"], np.unwrap(data["psi_r"])
    on = t[np.argmax(data["switch"] > 0.0)]
    turning = (t >= on) & (t <= on + 5.0)
    np.testing.assert_allclose(np.diff(psi[turning]) / np.diff(t[turning]), -0.2, atol=1e-9)
    held = (t >= on + 5.0) & (data["switch"] > 0.0)
    assert held.sum() > 100
    np.testing.assert_allclose(psi[held], psi[turning][-1], atol=0.2 * 0.02 + 1e-9)  # the hold starts within one 50 Hz step
    np.testing.assert_allclose(psi[held], psi[held][0], atol=1e-9)
    left = simulate(scenario1, law="turn:duration=5").data
    assert np.unwrap(left["psi_r"])[-1] - left["psi_r"][0] > 0.9


def _fly_escape(bearing_of_t, seconds=20.0, dt=0.02, **params):
    from losca.flight.laws import make_law

    law = make_law("escape", **params)
    command, params = law.law.command, tuple(float(v) for v in law.row())
    memory = tuple(float(v) for v in law.law.memory.values())
    out = []
    for i in range(int(seconds / dt)):
        t = i * dt
        omega, memory = command(t, 0.0, 23.0, bearing_of_t(t), t, 1.0, 1.0, params, memory)
        out.append((t, omega))
    return np.array(out)


@pytest.mark.parametrize(
    ("offset_deg", "rate", "turn", "duration"),
    [(-15.0, 0.01, -1.0, 2.0), (15.0, -0.01, 1.0, 2.0), (15.0, 0.002, 1.0, 4.0), (45.0, 0.01, -1.0, 2.0), (-100.0, 0.002, 1.0, 2.0)],
)
def test_escape_turns_as_its_table_says_then_flies_the_tangent(offset_deg, rate, turn, duration):
    """The table's cell from the relative bearing, mirrored by the drift's sign, and the drift rate (fast
    above 0.006 rad/s): a bearing 15 deg right drifting left fast turns right for 2 s, its mirror image
    left; 15 deg left drifting on slowly turns left for 4 s; 45 deg left drifting on fast turns right
    for 2 s; 100 deg right drifting slowly forward turns left for 2 s (``early`` = wait: nothing is
    commanded before the decision)."""
    from losca.laws.escape import FULL_RATE

    run = _fly_escape(lambda t: math.radians(offset_deg) + rate * t, early="wait")
    turning = np.abs(run[:, 1]) == FULL_RATE
    assert turning.any() and np.all(np.sign(run[turning, 1]) == turn)
    start, end = run[turning, 0][0], run[turning, 0][-1]
    assert np.all(turning[(run[:, 0] >= start) & (run[:, 0] <= end)])
    assert end - start == pytest.approx(duration, abs=0.021)
    assert start < 2.05 and np.all(run[run[:, 0] < start, 1] == 0.0)
    after = run[run[:, 0] > end + 0.03, 1]
    assert after.size and np.all(np.abs(after) < 10.0)


@pytest.mark.parametrize(("offset_deg", "rate"), [(75.0, 0.002), (75.0, -0.002), (-120.0, 0.003), (15.0, -0.002), (-15.0, 0.002), (45.0, 0.01)])
def test_escape_turns_at_the_first_bearing_where_the_drift_cannot_change_the_direction(offset_deg, rate):
    """``early`` = turn: 75 deg left, the table's slow cells turn right whichever way the bearing drifts,
    so the turn begins at the first bearing instead of at the decision and ends when it would have ended;
    120 deg right, left; within 30 deg of the nose, toward the intruder's side. 45 deg left the slow cells
    turn left, and a fast drift then decides a right turn: left from the first bearing, right from the
    decision."""
    from losca.laws.escape import COMMITTED, FULL_RATE, bearing_bin

    def bearing(t):
        return math.radians(offset_deg) + rate * t

    early, waiting = _fly_escape(bearing), _fly_escape(bearing, early="wait")
    committed = COMMITTED[bearing_bin(math.radians(offset_deg))]
    assert committed == {75.0: -1.0, -120.0: 1.0, 15.0: 1.0, -15.0: -1.0, 45.0: 1.0}[offset_deg]
    decided = waiting[np.abs(waiting[:, 1]) == FULL_RATE, 0][0]
    before = early[:, 0] < decided
    assert decided > 0.02
    np.testing.assert_array_equal(early[before, 1], committed * FULL_RATE)
    np.testing.assert_array_equal(early[~before], waiting[~before])


def _benchmark(name):
    """A script of benchmarks/ as a module, in sys.modules under its name (numba's cache of its kernels
    names the module they come from, and a script run later finds them there)."""
    import importlib.util
    import sys
    from pathlib import Path

    if name in sys.modules:
        return sys.modules[name]
    path = Path(__file__).resolve().parents[1] / "benchmarks" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def _turning_encounter(seconds, rate=50.0):
    """Exact bearings of a straight intruder (1000 m ahead, 100 m left, 60 m/s head-on) from a UAV at 23 m/s
    turning left at 0.2 rad/s from heading 0: the times [s], the UAV's heading [rad] and position [m], the
    intruder's position [m] and the bearings [rad]."""
    t = np.arange(int(seconds * rate) + 1) / rate
    psi = 0.2 * t
    own = np.stack([23.0 / 0.2 * np.sin(psi), 23.0 / 0.2 * (1.0 - np.cos(psi))], axis=1)
    intruder = np.stack([1000.0 - 60.0 * t, np.full_like(t, 100.0)], axis=1)
    bearing = np.arctan2(intruder[:, 1] - own[:, 1], intruder[:, 0] - own[:, 0])
    return t, psi, own, intruder, bearing


@pytest.mark.slow
def test_the_ranging_benchmark_fits_a_straight_intruder_from_bearings_taken_in_a_turn():
    """`benchmarks/escape_ranging.py`'s LOS-only fit: exact bearings over half a second of the UAV's turn
    give the intruder's relative position and velocity to a centimetre and a centimetre per second (the
    normal equations lose about ten digits: the range is observable only through the turn)."""
    ranging = _benchmark("escape_ranging")
    t, psi, own, intruder, bearing = _turning_encounter(0.5)
    normal, rhs = (0.0,) * 10, (0.0,) * 4
    for k in range(t.size):
        normal, rhs = ranging.take_in_bearing(normal, rhs, bearing[k], t[k], own[k, 0], own[k, 1])
    rel_x, rel_y, vx, vy = ranging.fitted_intruder(normal, rhs, 0.0, t[-1], own[-1, 0], own[-1, 1])
    np.testing.assert_allclose([rel_x, rel_y], intruder[-1] - own[-1], atol=1e-2)
    np.testing.assert_allclose([vx, vy], [-60.0, 0.0], atol=1e-2)


def test_the_ranging_benchmarks_polar_step_moves_a_straight_intruder_exactly():
    """The modified-polar prediction (bearing, bearing rate, range rate / range, 1 / range) of
    `benchmarks/escape_ranging.py` agrees with the Cartesian geometry 2 s into the UAV's turn to 1e-12."""
    ranging = _benchmark("escape_ranging")
    t, psi, own, intruder, bearing = _turning_encounter(2.0)

    def polar(k):
        r = intruder[k] - own[k]
        v = np.array([-60.0, 0.0]) - 23.0 * np.array([np.cos(psi[k]), np.sin(psi[k])])
        q = r @ r
        return np.array([np.arctan2(r[1], r[0]), (r[0] * v[1] - r[1] * v[0]) / q, (r @ v) / q, 1.0 / np.sqrt(q)])

    v0, v1 = 23.0 * np.array([np.cos(psi[0]), np.sin(psi[0])]), 23.0 * np.array([np.cos(psi[-1]), np.sin(psi[-1])])
    moved = own[-1] - own[0]
    predicted = ranging.polar_step(polar(0), t[-1], v0[0], v0[1], v1[0], v1[1], moved[0], moved[1])
    np.testing.assert_allclose(predicted, polar(-1), rtol=1e-12, atol=1e-15)


@pytest.mark.slow
@pytest.mark.parametrize(("turn_rate", "planned"), [(0.0, True), (0.05, False)])
def test_the_ranging_benchmarks_gated_law_plans_on_a_straight_intruder_and_stops_on_a_turning_one(turn_rate, planned):
    """`ranging-gated` of `benchmarks/escape_ranging.py`, flown step by step on exact bearings: against a
    straight intruder it flies a plan within a second and keeps it; against one that starts turning at
    0.05 rad/s 3 s in, a bearing strays from the fit within 2 s and `escape` commands again."""
    ranging = _benchmark("escape_ranging")
    params = tuple(float(p.default) for p in ranging.RANGING_GATED.params.values())
    memory = ranging.GATED_MEMORY
    own, psi, intruder, heading = np.zeros(2), 0.0, np.array([1000.0, 100.0]), math.pi
    modes = []
    for step in range(251):
        t = step / 50.0
        bearing = math.atan2(intruder[1] - own[1], intruder[0] - own[0])
        omega, memory = ranging.ranging_gated(t, psi, 23.0, bearing, t, 1.0, 1.0, params, memory)
        modes.append(memory[0])
        rate = min(max(omega, -0.2), 0.2)
        if rate != 0.0:
            own += 23.0 / rate * np.array([math.sin(psi + rate / 50.0) - math.sin(psi), math.cos(psi) - math.cos(psi + rate / 50.0)])
        else:
            own += 23.0 / 50.0 * np.array([math.cos(psi), math.sin(psi)])
        psi += rate / 50.0
        heading += (turn_rate if t >= 3.0 else 0.0) / 50.0
        intruder += 60.0 / 50.0 * np.array([math.cos(heading), math.sin(heading)])
    modes = np.array(modes)
    assert modes[0] == ranging.TURNING
    assert not np.isin(modes[50:150], (ranging.TURNING, ranging.STRAYED)).any()
    if planned:
        assert not np.isin(modes[50:], (ranging.TURNING, ranging.STRAYED)).any()
    else:
        strayed = np.flatnonzero(modes == ranging.STRAYED)
        assert 150 < strayed[0] <= 250 and (modes[strayed[0]:] == ranging.STRAYED).all()


@pytest.mark.slow
def test_the_ranging_benchmarks_plans_on_the_exact_state_at_once_leave_the_hindsight_bound():
    """With no delay, `plan-after-turn` is the hindsight bound made causal: on 2,000 draws of the design
    spec it leaves the NMACs the bound leaves, encounter by encounter."""
    from losca.evaluation.encounters import draw_encounters, load_campaign_spec, lower
    from losca.evaluation.hindsight import fly_family
    from losca.flight.engine import run_batch
    from losca.flight.laws import make_law, register_law
    from losca.seeds import generator

    ranging = _benchmark("escape_ranging")
    register_law(ranging.PLAN_AFTER_TURN, replace=True)
    spec = load_campaign_spec("fast-traffic-design-v1")
    draws = draw_encounters(spec, generator(2, 0), 0, 2000)
    bound = spec.nmac(run_batch(lower(spec, draws, False)))
    for _, result in fly_family(spec, draws):
        bound &= spec.nmac(result)
    planned = spec.nmac(run_batch(lower(spec, draws, True, make_law(ranging.PLAN_AFTER_TURN.name))))
    assert bound.sum() > 20
    np.testing.assert_array_equal(planned, bound)


@pytest.mark.slow
def test_escape_table_is_what_the_design_specs_give():
    """`benchmarks/escape_table.py` derives the table on the design specs (from the hindsight bound's
    choices, then with the law in the loop); the law flies exactly that table (about 20 min on 2 cores)."""
    from losca.flight.laws import register_law
    from losca.laws.escape import TABLE

    module = _benchmark("escape_table")
    register_law(module.ONE_TURN, replace=True)
    assert module.in_loop_table(10000, 1, module.table(5000, 1)) == [(float(d), float(t)) for d, t in TABLE]
