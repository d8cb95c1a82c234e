"""Zero-order-hold engine: exact arcs, the continuous reference, batch == single, determinism."""

import math
import time
import types

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from losca import simulate
from losca.core.engine import RECORD_COLUMNS, RUN, STATE, SUMMARY
from losca.core.kinematics import half_angle_sin_cos, propagate_arc
from losca.flight.engine import fly
from losca.flight.lowering import lower_scenario
from losca.flight.reference import simulate_reference
from tests.conftest import run, with_rate


@given(
    st.floats(-1e3, 1e3), st.floats(-1e3, 1e3), st.floats(-4, 4), st.floats(0, 40), st.floats(-0.5, 0.5), st.floats(0.001, 5)
)
def test_arc_keeps_the_turn_centre_and_radius(x, y, psi, v, w, dt):
    if abs(w) < 1e-3:
        return
    x1, y1, psi1 = propagate_arc(x, y, psi, v, w, dt)
    cx, cy = x - v / w * math.sin(psi), y + v / w * math.cos(psi)
    assert math.hypot(x1 - cx, y1 - cy) == pytest.approx(abs(v / w), rel=1e-9, abs=1e-9)
    assert psi1 == pytest.approx(psi + w * dt)


def test_arc_straight_limit_is_continuous():
    straight = np.array(propagate_arc(1.0, 2.0, 0.7, 23.0, 0.0, 0.01))
    for w in (1e-14, 1e-9, 1e-6, 1e-3):
        curved = np.array(propagate_arc(1.0, 2.0, 0.7, 23.0, w, 0.01))
        np.testing.assert_allclose(curved[:2], straight[:2], rtol=0, atol=23 * 0.01 * w * 0.01)
        assert curved[2] == pytest.approx(0.7 + w * 0.01, abs=1e-15)
    np.testing.assert_allclose(straight[:2], [1.0 + 0.23 * math.cos(0.7), 2.0 + 0.23 * math.sin(0.7)], rtol=1e-15)


def test_a_straight_hold_skips_the_series_with_its_exact_values():
    for h in (0.0, -0.0):
        sin_h, cos_h, sinc = half_angle_sin_cos(h)
        assert (sin_h, cos_h, sinc) == (0.0, 1.0, 1.0) and math.copysign(1.0, sin_h) == math.copysign(1.0, h)
    tiny = half_angle_sin_cos(1e-300)  # the series' own branch, next to 0
    assert tiny == (1e-300, 1.0, 1.0)


@given(st.floats(-0.3, 0.3), st.floats(0.001, 2.0))
def test_two_half_holds_equal_one_hold(w, dt):
    a = propagate_arc(*propagate_arc(5.0, -3.0, 0.3, 20.0, w, dt / 2), 20.0, w, dt / 2)
    b = propagate_arc(5.0, -3.0, 0.3, 20.0, w, dt)
    np.testing.assert_allclose(a, b, atol=1e-9)


def _max_position_error(problem, result):
    ref = simulate_reference(problem)
    sample = slice(None, None, 50)
    states = ref.state(result.data["t"][sample])
    err_r = np.hypot(states[:, STATE.x_r] - result.data["x_r"][sample], states[:, STATE.y_r] - result.data["y_r"][sample])
    err_o = np.hypot(states[:, STATE.x_o] - result.data["x_o"][sample], states[:, STATE.y_o] - result.data["y_o"][sample])
    return max(err_r.max(), err_o.max())


@pytest.mark.parametrize("speed", [0.0, 10.0, 18.0, 23.0])
def test_zero_order_hold_at_1khz_matches_continuous_reference(scenario1, speed):
    problem = lower_scenario(with_rate(scenario1, 1000.0), obstacle_speed=speed)
    assert _max_position_error(problem, run(problem)) < 0.1


def test_hold_error_converges_at_first_order(scenario1):
    errors = []
    for rate in (50.0, 500.0):
        problem = lower_scenario(with_rate(scenario1, rate), obstacle_speed=18.0)
        errors.append(_max_position_error(problem, run(problem)))
    assert 7.0 < errors[0] / errors[1] < 13.0


def test_scenario2_matches_continuous_reference(scenario2):
    problem = lower_scenario(with_rate(scenario2, 1000.0))
    assert _max_position_error(problem, run(problem)) < 0.1


def test_detection_switch_reference(scenario1):
    from losca.scenarios.schema import DetectionSwitch

    avoidance = scenario1.avoidance.model_copy(
        update={
            "switch": DetectionSwitch(kind="detection", acquire_range=700.0, release_range=900.0, latched=False),
            "coast_time": 0.0,
        }
    )
    scenario = with_rate(scenario1, 1000.0).model_copy(update={"avoidance": avoidance})
    problem = lower_scenario(scenario, obstacle_speed=18.0)
    result = run(problem)
    assert result.avoidance_intervals, "the detector must acquire"
    assert _max_position_error(problem, result) < 0.5


def _batch(batches):
    from dataclasses import replace

    stacked = {name: np.concatenate([getattr(b, name) for b in batches]) for name in ("x0", "run", "uav", "obstacle", "switch", "sensor", "schedule_t", "schedule_w", "seeds")}
    return fly(replace(batches[0], **stacked).with_law(batches[0].law)).summaries


def test_batch_row_equals_single_run(scenario1):
    for avoidance in (True, False):
        batches = [lower_scenario(scenario1, obstacle_speed=v, avoidance=avoidance) for v in (0.0, 10.0, 18.0, 23.0)]
        summaries = _batch(batches)
        for batch, row in zip(batches, summaries):
            single = run(batch)
            assert abs(row[SUMMARY.min_distance] - single.min_distance) <= 1e-9
            assert abs(row[SUMMARY.time_of_min_distance] - single.time_of_min_distance) <= 1e-9


def test_the_thread_count_and_the_slices_change_no_bit(monkeypatch):
    from losca.evaluation.encounters import draw_encounters, load_campaign_spec, lower
    from losca.flight import engine

    if engine.available_threads() < 2:
        pytest.skip("one core: no second thread to compare with")
    spec = load_campaign_spec("multi-intruder-v1")
    batch = lower(spec, draw_encounters(spec, np.random.default_rng(5), 0, 37), avoidance=True)
    one = fly(batch, threads=1)
    monkeypatch.setattr(engine, "MAX_CHUNK", 3)  # 13 slices of 3 rows or fewer, taken in turn by 2 threads
    two = fly(batch, threads=2)
    for name in ("summaries", "finals", "distances"):
        assert getattr(one, name).tobytes() == getattr(two, name).tobytes(), name
    assert np.isfinite(one.summaries[:, SUMMARY.min_distance]).all()


def test_an_error_in_one_slice_stops_the_other_threads():
    from losca.flight.engine import _fly_slices

    flown = []

    def entry(rows):
        flown.append(len(rows))
        if len(flown) == 3:
            raise FloatingPointError("slice 3")
        time.sleep(0.01)  # the other thread takes its next slice meanwhile

    with pytest.raises(FloatingPointError, match="slice 3"):
        _fly_slices(entry, (), (np.zeros(1000),), 1000, 2)  # 16 slices of 63 rows or fewer
    assert 3 <= len(flown) <= 4 and sum(flown) < 1000


class _Dispatcher:
    """A stand-in for a numba dispatcher whose ``compile`` adds an overload under ``answer(signature)``."""

    def __init__(self, answer):
        self.overloads, self.answer = {}, answer

    def compile(self, signature):
        self.overloads[self.answer(signature)] = types.SimpleNamespace(entry_point=("entry", signature))


def _lock_is_free() -> bool:
    import fcntl

    from losca.core import lock_path

    with open(lock_path(), "a") as handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return False
        fcntl.flock(handle, fcntl.LOCK_UN)
        return True


def test_numba_saves_into_its_cache_holding_the_lock(tmp_path, monkeypatch):
    """numba saves cache entries unlocked; two processes saving two laws' kernels at once can damage an index."""
    import importlib

    from numba.core import caching, config

    import losca.core

    monkeypatch.setattr(config, "CACHE_DIR", str(tmp_path / "cache"))  # the probe's cache and the lock, both here
    assert losca.core.lock_path() == str(tmp_path / "cache" / "losca-cache.lock")
    held = []
    save = caching.IndexDataCacheFile.save

    def save_and_look(self, key, data):
        held.append(not _lock_is_free())
        save(self, key, data)

    monkeypatch.setattr(caching.IndexDataCacheFile, "save", save_and_look)
    (tmp_path / "cache_probe.py").write_text("from numba import njit\n\n\n@njit(cache=True)\ndef probe(x):\n    return x + 1\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    assert importlib.import_module("cache_probe").probe(1) == 2
    assert held == [True] and _lock_is_free()


def test_a_cache_that_answers_with_another_kernel_says_the_fix(tmp_path, monkeypatch):
    from numba.core import config

    from losca.errors import LoscaError
    from losca.flight.engine import entry_point

    monkeypatch.setattr(config, "CACHE_DIR", str(tmp_path))
    dispatcher = _Dispatcher(lambda signature: ("another function's kernel",))
    dispatcher.py_func = run
    with pytest.raises(LoscaError, match=rf"numba cache {tmp_path} gives another kernel for run .*delete that folder"):
        entry_point(dispatcher, 1.0, 2)


def test_the_entry_point_is_compiled_without_flying(scenario1):
    from losca.core.dispatch import compiled_entry
    from losca.core.engine import simulate_batch
    from losca.flight.engine import _kernel_arguments, law_arguments

    batch = lower_scenario(scenario1, obstacle_speed=18.0)
    arguments = (*law_arguments(batch.law.key), *_kernel_arguments(batch, record=False))
    summaries = arguments[-3]
    summaries[:] = -7.0
    entry = compiled_entry(simulate_batch, *arguments)
    assert (summaries == -7.0).all()
    entry(*arguments)
    assert summaries[0, SUMMARY.min_distance] == pytest.approx(run(batch).min_distance, abs=1e-9)


def test_same_input_same_bits(scenario2):
    a, b = simulate(scenario2), simulate(scenario2)
    for name in RECORD_COLUMNS:
        assert a.data[name].tobytes() == b.data[name].tobytes()


def test_min_distance_is_not_above_the_samples(scenario1):
    result = simulate(scenario1, obstacle_speed=23.0)
    assert result.min_distance <= result.data["d"].min()
    assert result.min_distance > result.data["d"].min() - 0.3


def test_bench_says_which_speed_goals_its_figures_meet():
    from losca.bench import goals

    figures = {
        "batch_to_floor_ratio": 0.5, "parallel_efficiency": 0.85, "campaign_projected_s_for_1e6_pairs": 320.0,
        "time_exponent": {"encounters": 0.99, "horizon": 0.94},
    }  # fmt: skip
    checked = goals(figures)
    assert [(g["figure"], g["measured"], g["met"]) for g in checked] == [
        ("batch_to_floor_ratio", 0.5, True),
        ("parallel_efficiency", 0.85, False),
        ("campaign_projected_s_for_1e6_pairs", 320.0, False),
        ("time_exponent.encounters", 0.99, True),
        ("time_exponent.horizon", 0.94, False),
    ]
    assert [(g["low"], g["high"]) for g in checked] == [(0.5, None), (0.9, None), (None, 60.0), (0.95, 1.05), (0.95, 1.05)]
    assert goals({**figures, "parallel_efficiency": math.nan})[1]["met"] is None  # one core: no speedup to measure


def test_the_bench_floor_flies_the_same_encounters_as_the_engine():
    """The floor is a yardstick only if it flies what the engine flies: paper law, ideal bearing."""
    from dataclasses import replace

    from losca.bench import _stepping, floor_inputs, floor_loop
    from losca.evaluation.encounters import draw_encounters, load_campaign_spec, lower
    from losca.flight.engine import run_batch
    from losca.seeds import generator

    spec = load_campaign_spec("straight-line-v1")
    batch = replace(_stepping(lower(spec, draw_encounters(spec, generator(0, 0), 0, 40), True)), n_steps=9000)
    args = floor_inputs(batch)
    steps = floor_loop(*args)
    engine = run_batch(batch, 1)
    assert steps == engine.steps.sum() == 40 * 9000
    np.testing.assert_allclose(args[-1], engine.min_distance, rtol=0, atol=1e-6)


def test_the_bench_flies_every_step_alike_where_the_obstacle_recedes():
    """The horizon's exponent on alike steps is that only if every control period is integrated and the
    range opens at the same rate throughout (so no step can lower the minimum)."""
    from losca.bench import RECEDING_SPEED, _receding, _stepping
    from losca.evaluation.encounters import draw_encounters, load_campaign_spec, lower
    from losca.seeds import generator

    spec = load_campaign_spec("straight-line-v1")
    batch = _receding(_stepping(lower(spec, draw_encounters(spec, generator(0, 0), 0, 30), False)))
    flown = fly(batch, 1)

    def distance(state):
        return np.hypot(state[:, STATE.x_o] - state[:, STATE.x_r], state[:, STATE.y_o] - state[:, STATE.y_r])

    start = distance(batch.x0)
    horizon = batch.n_steps * batch.run[0, RUN.dt]
    assert flown.summaries[:, SUMMARY.holds].sum() == 30 * batch.n_steps
    np.testing.assert_allclose(flown.summaries[:, SUMMARY.min_distance], start, rtol=1e-12)
    np.testing.assert_allclose(distance(flown.finals), start + RECEDING_SPEED * horizon, rtol=1e-9)


def test_turn_schedules_switch_at_their_exact_instants():
    """A random-turns obstacle changes its turn rate at the drawn times, between control steps (the hold is
    split there): its flown position equals the piecewise-exact arc to 1e-6 m."""
    import math

    from losca.core.kinematics import propagate_arc
    from losca.evaluation.encounters import draw_encounters, load_campaign_spec, lower
    from losca.flight.engine import fly
    from losca.seeds import generator

    spec = load_campaign_spec("manoeuvring-v1")
    draws = draw_encounters(spec, generator(4, 0), 0, 6)
    batch = lower(spec, draws, False)
    batch = type(batch)(**{**batch.__dict__, "run": batch.run.copy()})
    batch.run[:, 2] = math.inf  # no early stop: compare at a fixed time
    flown = fly(batch, threads=1, record=True)
    dt = batch.dt[0]
    for j in range(6):
        times, rates = batch.schedule_t[j], batch.schedule_w[j]
        assert np.any(np.abs(times / dt - np.round(times / dt)) > 1e-3)  # off the control grid
        end = float(times[-1]) + 3.3
        i = int(round(end / dt))
        end = i * dt
        x, y, psi = batch.x0[j, 3], batch.x0[j, 4], batch.x0[j, 5]
        now, rate = 0.0, 0.0
        for tk, wk in zip(times, rates):
            x, y, psi = propagate_arc(x, y, psi, batch.obstacle[j, 1], rate, tk - now)
            now, rate = tk, wk
        x, y, psi = propagate_arc(x, y, psi, batch.obstacle[j, 1], rate, end - now)
        series = flown.series(j)
        assert abs(series["x_o"][i] - x) < 1e-6 and abs(series["y_o"][i] - y) < 1e-6


def test_a_recorded_run_is_nan_after_its_early_stop():
    from losca.evaluation.encounters import draw_encounters, load_campaign_spec, lower

    spec = load_campaign_spec("straight-line-v1")
    batch = lower(spec, draw_encounters(spec, np.random.default_rng(1), 0, 2), avoidance=True)
    flown = fly(batch, threads=1, record=True)
    for j in range(2):
        steps = int(flown.summaries[j, SUMMARY.steps])
        assert steps < batch.n_steps  # the early stop came first
        flown_rows = flown.records[j, : steps + 1, : RECORD_COLUMNS.index("psi_vt") + 1]  # time and states
        assert np.isfinite(flown_rows).all()
        assert np.isnan(flown.records[j, steps + 1 :]).all()


def test_a_borrowed_view_shares_the_data_and_has_no_meminfo():
    from numba import njit, types
    from numba.extending import intrinsic
    from numba.np.arrayobj import make_array

    from losca.core.views import borrowed

    @intrinsic
    def has_meminfo(typingctx, array):
        def codegen(context, builder, signature, args):
            meminfo = make_array(array)(context, builder, value=args[0]).meminfo
            return builder.icmp_unsigned("!=", meminfo, meminfo.type(None))

        return types.boolean(array), codegen

    @njit
    def probe(owner):
        view = borrowed(owner)
        view[1:, 0] = -1.0  # read back through the owner below, in this function
        return has_meminfo(owner), has_meminfo(view), has_meminfo(view[1:]), view.shape, view.strides, owner[2, 0], view[0, 1]

    owner = np.arange(12.0).reshape(4, 3)
    owned, viewed, sliced, shape, strides, written, read = probe(owner)
    assert owned and not viewed and not sliced
    assert shape == owner.shape and strides == owner.strides
    assert written == -1.0 and read == 1.0
    assert owner[:, 0].tolist() == [0.0, -1.0, -1.0, -1.0]


@pytest.mark.parametrize(("spec_name", "sensor"), [("straight-line-v1", "ideal"), ("near-miss-v1", "camera-good")])
def test_the_shared_and_the_specialised_kernel_fly_the_same_bits(spec_name, sensor):
    """The paper law (memory, parameters) through its step and inlined: every output, both arms, same bits."""
    from losca.evaluation.encounters import draw_encounters, load_campaign_spec, lower
    from losca.flight.sensors import sensor_profile
    from losca.seeds import generator

    spec = load_campaign_spec(spec_name)
    draws = draw_encounters(spec, generator(3, 0), 0, 60)
    for avoidance in (True, False):
        batch = lower(spec, draws, avoidance=avoidance, sensor=sensor_profile(sensor))
        shared, specialised = fly(batch, 1, kernel="shared"), fly(batch, 1, kernel="specialised")
        for name in ("summaries", "finals", "distances"):
            assert getattr(shared, name).tobytes() == getattr(specialised, name).tobytes(), name
        if avoidance:
            assert (shared.summaries[:, SUMMARY.steps_on] > 0).all()
    one = batch.rows(slice(0, 1))
    assert fly(one, 1, True, "shared").records.tobytes() == fly(one, 1, True, "specialised").records.tobytes()


def test_a_new_law_flies_without_a_kernel_of_its_own(scenario1, monkeypatch):
    """A law registered now compiles (or loads) its step, not a batch kernel; a law past the specialising
    threshold flies the kernel specialised to it, with the same bits."""
    from numba.core import event

    import losca.flight.engine as engine
    import losca.flight.laws as registry
    from losca import Law, Param, make_law, register_law
    from losca.core.dispatch import KERNEL_LAWS
    from losca.flight.lowering import lower_scenario
    from tests.plugin_law import abeam_command

    compiled = []

    class Count(event.Listener):
        def on_start(self, ev):
            pass

        def on_end(self, ev):
            compiled.append(getattr(getattr(ev.data["dispatcher"], "py_func", None), "__name__", "?"))

    batch = lower_scenario(scenario1, obstacle_speed=18.0)
    shared = fly(batch, 1, kernel="shared")  # the shared kernel itself, loaded or compiled
    law = Law("tests-fresh", abeam_command, params={"k": Param(0.8, 0.01, 10.0, "1/s", "gain"),
              "offset": Param(1.6, 0.0, 3.1, "rad", "relative bearing to hold")}, memory={"side": 0.0})  # fmt: skip
    monkeypatch.setattr(registry, "_REGISTRY", dict(registry._REGISTRY))
    monkeypatch.setitem(KERNEL_LAWS, law.key, None)
    register_law(law)
    with event.install_listener("numba:compile", Count()):
        fresh = fly(batch.with_law(make_law(law.name)), 1)
    assert "simulate_batch" not in compiled and "simulate_kernel" not in compiled
    assert fresh.summaries[0, SUMMARY.steps_on] > 0 and fresh.summaries.tobytes() != shared.summaries.tobytes()

    monkeypatch.setitem(engine._FLOWN, (batch.law.key, True), engine.SPECIALISE_AFTER)
    monkeypatch.delitem(engine._ENTRY_POINTS, (batch.law.key, True), raising=False)
    specialised = fly(batch, 1)
    assert (batch.law.key, True) in engine._ENTRY_POINTS
    assert specialised.summaries.tobytes() == shared.summaries.tobytes()


def test_a_kernel_in_numbas_cache_is_at_hand_without_loading_it(tmp_path, monkeypatch):
    """``entry_at_hand`` reads numba's cache index: a function compiled for one type in another module
    object (a new process, in effect) is at hand for that type only, and asking compiles nothing."""
    import importlib.util

    import numba
    from numba.core import config

    from losca.core.dispatch import entry_at_hand

    monkeypatch.setattr(config, "CACHE_DIR", str(tmp_path / "cache"))
    (tmp_path / "cached_function.py").write_text("import numba\n\n\n@numba.njit(cache=True)\ndef twice(x):\n    return 2 * x\n")

    def fresh_module():
        spec = importlib.util.spec_from_file_location("cached_function", tmp_path / "cached_function.py")
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return module

    first = fresh_module().twice
    assert not entry_at_hand(first, 1.5)
    assert first(1.5) == 3.0 and entry_at_hand(first, 1.5)
    later = fresh_module().twice
    assert not later.overloads
    assert entry_at_hand(later, 2.5) and not entry_at_hand(later, 2) and not entry_at_hand(later, "a")
    assert not later.overloads
    assert not entry_at_hand(numba.njit(lambda x: 2 * x), 1.5)  # no cache: only this process's overloads


def test_auto_flies_the_specialised_kernel_at_once_where_it_is_at_hand(scenario1, monkeypatch):
    """A law whose specialised kernel is compiled (here, in this process) flies it from its first batch,
    with the shared kernel's bits; where numba's cache answered that it had none, the shared one."""
    from losca.flight import engine

    batch = lower_scenario(scenario1, obstacle_speed=18.0)
    engine.compiled_kernel(batch, True)
    shared = fly(batch, 1, kernel="shared")
    monkeypatch.setattr(engine, "_ENTRY_POINTS", {})
    monkeypatch.setattr(engine, "_AT_HAND", {})
    flown = fly(batch, 1)
    assert set(engine._ENTRY_POINTS) == {(batch.law.key, True)}
    assert engine._FLOWN[(batch.law.key, True)] < engine.SPECIALISE_AFTER
    assert flown.summaries.tobytes() == shared.summaries.tobytes()
    monkeypatch.setitem(engine._AT_HAND, (batch.law.key, True), False)
    monkeypatch.setattr(engine, "_ENTRY_POINTS", {})
    fly(batch, 1)
    assert set(engine._ENTRY_POINTS) == {(None, True)}


def test_only_rows_whose_switch_can_turn_on_count_toward_the_specialised_kernel(scenario1):
    """An unavoided arm (its switch never turns on) flies the same law's rows without engaging it: its
    steps leave the law's count toward SPECIALISE_AFTER alone; an avoided arm's add rows x steps."""
    from losca.flight import engine

    avoided = lower_scenario(scenario1, obstacle_speed=18.0).rows(np.zeros(3, dtype=int))
    unavoided = lower_scenario(scenario1, obstacle_speed=18.0, avoidance=False).rows(np.zeros(3, dtype=int))
    which = (avoided.law.key, True)
    assert unavoided.law.key == avoided.law.key
    fly(unavoided, 1)
    assert engine._FLOWN.get(which, 0) == 0
    fly(avoided, 1)
    assert engine._FLOWN[which] == 3 * avoided.n_steps


def test_fly_names_the_kernels_it_knows(scenario1):
    from losca.errors import ParameterError
    from losca.flight.lowering import lower_scenario

    with pytest.raises(ParameterError, match=r"kernel must be one of auto, shared, specialised \(got 'fast'\)"):
        fly(lower_scenario(scenario1, obstacle_speed=18.0), kernel="fast")


def test_a_turning_stretch_finds_the_minimum_and_the_nmac_of_every_hold():
    """A coasted stretch against a turning obstacle tests only the holds its bound leaves: on random
    stretches, many passing within the NMAC circle, most with a minimum so far just above the stretch's,
    it finds the very minimum, time and NMAC verdict that testing every hold's chord from the same
    positions finds (a bound a tenth as wide fails here)."""
    from losca.core.engine import MOTION_ARC, UAV, _holds_enter, _holds_minimum, heading_directions, turning_stretch_minimum

    rng = np.random.default_rng(5)
    uav = (0.0,) * len(UAV)  # a tuple, as the kernel passes it: the compiled functions are the kernel's
    dt, radius, near = 0.02, 50.0, 0
    for case in range(600):
        v_r, v_o, omega = rng.uniform(10, 30), rng.uniform(1, 40), rng.choice([-1, 1]) * rng.uniform(0.005, 0.3)
        span, i = int(rng.integers(3, 1500)), int(rng.integers(0, 5000))
        psi_o = rng.uniform(-math.pi, math.pi)
        miss = (rng.uniform(-120, 120), rng.uniform(-3000, 3000), rng.uniform(-25, 25))[case % 3]
        ahead = rng.uniform(0, 1) * span * dt  # where along the stretch the obstacle's start lies near the UAV's path
        x = (0.0, 0.0, 0.0, v_r * ahead - v_o * ahead * math.cos(psi_o), miss - v_o * ahead * math.sin(psi_o), psi_o, 0.0, 0.0, 0.0)
        u = (v_r, 0.0, 0.0, 0.0, v_o, omega)
        dirs = heading_directions(x)
        args = (x, dirs, u, uav, i, span, dt, MOTION_ARC, np.empty(0), np.empty(0))
        lowest, _ = _holds_minimum(x, dirs, u, uav, i, 0, span, dt, MOTION_ARC, np.empty(0), np.empty(0), math.inf, -1.0)
        start = lowest + rng.uniform(0.0, 40.0) if case % 4 else math.hypot(x[3], x[4]) * rng.uniform(0.5, 1.5)  # the minimum so far
        found = turning_stretch_minimum(*args, start, -1.0, 0.0, radius, 1e9)
        every = _holds_minimum(x, dirs, u, uav, i, 0, span, dt, MOTION_ARC, np.empty(0), np.empty(0), start, -1.0)
        entered = _holds_enter(x, dirs, u, uav, i, 0, span, dt, MOTION_ARC, np.empty(0), np.empty(0), 0.0, radius, 1e9)
        assert found == (*every, entered), case
        near += entered
    assert 50 < near < 550
