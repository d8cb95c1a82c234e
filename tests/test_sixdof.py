"""6-DOF validation on JSBSim (the [sixdof] extra): tracking, side-by-side distance, no files left."""

import math
import os

import numpy as np
import pytest

jsbsim = pytest.importorskip("jsbsim")

from losca import ParameterError, load_scenario  # noqa: E402
from losca.cli import main  # noqa: E402
from losca.flight.lowering import lower_scenario  # noqa: E402
from losca.flight.sim import simulate  # noqa: E402
from losca.scenarios import _builtin_files  # noqa: E402
from losca.sixdof import JSBSimAircraft, fly_sixdof, steady_turn_error  # noqa: E402


def test_jsbsims_banner_is_kept_out_of_our_output(capfd):
    """JSBSim 1.3 prints its banner through Python's sys.stdout, older ones through the C++ stream: under
    ``_quiet`` neither reaches stdout, in a new process or where sys.stdout is redirected."""
    from losca.sixdof import _quiet

    print("before", flush=True)
    with _quiet():
        print("through sys.stdout")
        os.write(1, b"through the file descriptor\n")
    print("after")
    assert capfd.readouterr().out == "before\nafter\n"


def test_steady_turn_rate_tracking_within_5_percent(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for rate in (0.05, 0.2, -0.1):
        assert steady_turn_error("J3Cub", 23.0, rate, settle=20.0, measure=10.0) < 0.05
    assert os.listdir(tmp_path) == []  # JSBSim left no output files behind


def test_level_flight_holds_altitude_and_speed():
    craft = JSBSimAircraft("J3Cub", 100.0, -50.0, 0.7, 23.0)
    x0, y0, psi0, v0 = craft.state()
    assert (x0, y0) == (pytest.approx(100.0, abs=0.5), pytest.approx(-50.0, abs=0.5))
    assert psi0 == pytest.approx(0.7, abs=1e-3) and v0 == pytest.approx(23.0, abs=0.3)
    craft.step(0.0, 23.0, 20.0)
    x, y, psi, v = craft.state()
    assert math.hypot(x - x0, y - y0) == pytest.approx(20.0 * 23.0, rel=0.03)
    assert abs(craft.fdm["position/h-sl-ft"] * 0.3048 - 300.0) < 3.0 and v == pytest.approx(23.0, abs=0.5)


def test_sixdof_smoke_on_a_short_horizon(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    scenario = load_scenario("paper-scenario-1-v1")
    short = scenario.model_copy(update={"simulation": scenario.simulation.model_copy(update={"horizon": 60.0})})
    result = fly_sixdof(lower_scenario(short, obstacle_speed=18.0))
    assert len(result.data["t"]) == 6001 and result.avoidance_intervals == [(33.0, 60.0)]
    assert np.abs(result.data["omega_cmd"]).max() <= 0.2 + 1e-12
    assert os.listdir(tmp_path) == []


@pytest.mark.slow
def test_sixdof_against_kinematic_minimum_distance_at_18_mps():
    """Stated tolerance: 10 % of the kinematic minimum distance (measured 225.2 m against 226.1 m)."""
    scenario = load_scenario("paper-scenario-1-v1")
    six = fly_sixdof(lower_scenario(scenario, obstacle_speed=18.0))
    kin = simulate(scenario, obstacle_speed=18.0)
    assert six.min_distance == pytest.approx(kin.min_distance, rel=0.10)
    assert six.time_of_min_distance == pytest.approx(kin.time_of_min_distance, abs=5.0)


def test_in_run_figures_the_paper_gain_flies_without_a_limit_cycle():
    """Measured on the run itself (scenario 1, V_o = 18 m/s, the paper's k = 1.1): bank within 3 deg of
    its 10 s moving average after the first 10 s of avoidance (2.2 deg measured, the manoeuvre's own
    curvature), turn-rate error 0.0075 rad/s RMS, the 6-DOF minimum distance within 1 % of the kinematic
    one (225.2 m against 226.1 m; the goal is 10 %)."""
    from losca.sixdof import in_run_figures

    spec = load_scenario("paper-scenario-1-v1")
    six = fly_sixdof(lower_scenario(spec, obstacle_speed=18.0))
    figures = in_run_figures(six)
    assert figures["bank_oscillation_amplitude"] < 3.0 and figures["turn_rate_error_rms"] < 0.015
    assert figures["avoidance_time"] > 100.0
    assert six.min_distance == pytest.approx(simulate(spec, obstacle_speed=18.0).min_distance, rel=0.01)


def test_eta_loop_margins_of_a_first_order_lag():
    """L(s) = k / (s (tau s + 1)): crossover w_c = sqrt((sqrt(1 + 4 k^2 tau^2) - 1) / 2) / tau, phase margin
    90 deg - atan(w_c tau), no -180 deg crossing (gain margin inf), 45 deg margin at k = sqrt(2) / tau."""
    from losca.sixdof import eta_loop_margins

    tau, k = 0.4, 1.1
    w = np.geomspace(0.01, 100.0, 4001)
    lag = 1.0 / (1j * w * tau + 1.0)
    margins = eta_loop_margins(k, w, lag)
    crossover = math.sqrt((math.sqrt(1.0 + 4.0 * k**2 * tau**2) - 1.0) / 2.0) / tau
    assert margins["crossover_frequency"] == pytest.approx(crossover, rel=1e-4)
    assert margins["phase_margin_deg"] == pytest.approx(90.0 - math.degrees(math.atan(crossover * tau)), abs=1e-3)
    assert margins["gain_margin"] == math.inf
    assert margins["k_max_for_45deg"] == pytest.approx(math.sqrt(2.0) / tau, rel=1e-4)
    with pytest.raises(ParameterError, match="outside the measured frequencies"):
        eta_loop_margins(1e4, w, lag)
    with pytest.raises(ParameterError, match=r"^k must be a number in \[1e-09, 1e\+06\] rad/s \(got nan\)$"):
        eta_loop_margins(math.nan, w, lag)
    with pytest.raises(ParameterError, match=r"got 4001 frequencies, response of shape \(4000,\)"):
        eta_loop_margins(k, w, lag[1:])


def test_the_six_dof_functions_name_a_wrong_argument_before_jsbsim_runs():
    from losca.sixdof import steady_turn_error, turn_rate_response

    with pytest.raises(ParameterError, match=r"^speed must be a number in \[1, 340\] m/s \(got nan\)$"):
        steady_turn_error(speed=math.nan)
    with pytest.raises(ParameterError, match="turn_rate must not be 0 rad/s"):
        steady_turn_error(turn_rate=0.0)
    with pytest.raises(ParameterError, match=r"frequencies \[rad/s\] must lie in \[0.001, 100\] \(got 0.0\)"):
        turn_rate_response(frequencies=[0.0])



def test_the_trimmed_speeds_the_error_gives_are_where_jsbsim_trims():
    """``TRIMMED_SPEEDS`` (what the error says) was measured every 2 m/s: each end trims, 2 m/s beyond does not."""
    from losca.errors import LoscaError
    from losca.sixdof import TRIMMED_SPEEDS

    for aircraft, (low, high) in TRIMMED_SPEEDS.items():
        for speed in (low, high):
            JSBSimAircraft(aircraft, 0.0, 0.0, 0.0, speed)
        for speed in (low - 2.0, high + 2.0):
            with pytest.raises(LoscaError, match=f"cannot trim the {aircraft} in level flight at {speed:g} m/s"):
                JSBSimAircraft(aircraft, 0.0, 0.0, 0.0, speed)

def test_a_speed_the_aircraft_cannot_trim_at_is_one_line_that_says_what_it_can(tmp_path, capsys):
    """A scenario flown at 60 m/s gave JSBSim's TrimFailureError with a traceback."""
    text = _builtin_files()["paper-scenario-1-v1"].read_text()
    text = text.replace("speed = 23.0\nspeed_min = 18.0\nspeed_max = 32.0", "speed = 60.0\nspeed_min = 18.0\nspeed_max = 64.0")
    (tmp_path / "fast.toml").write_text(text.replace('id = "paper-scenario-1-v1"', 'id = "fast-v1"'))
    assert main(["sixdof", str(tmp_path / "fast.toml"), "--obstacle-speed", "10", "--out", str(tmp_path / "out"), "--no-figures"]) == 2
    err = capsys.readouterr().err
    assert err == (
        "error: JSBSim cannot trim the J3Cub in level flight at 60 m/s and 300 m; the aircraft trim at about "
        "J3Cub 18-46, c172p 26-68, c172x 22-64 m/s: give the UAV a speed its aircraft can fly, or choose another aircraft (`aircraft`, --aircraft)\n"
    )
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_sixdof_campaign_runs_on_the_campaign_draws():
    from losca.evaluation.encounters import load_campaign_spec
    from losca.sixdof import sixdof_campaign

    result = sixdof_campaign(load_campaign_spec("straight-line-v1"), 6, seed=1, workers=2)
    assert result["encounters"] == 6 and len(result["min_distance_sixdof"]) == 6
    assert 0.0 <= result["nmac_rate_sixdof"] <= 1.0


def test_sixdof_flies_a_noisy_sensor_and_another_law(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    scenario = load_scenario("paper-scenario-1-v1")
    short = scenario.model_copy(update={"simulation": scenario.simulation.model_copy(update={"horizon": 60.0})})
    result = fly_sixdof(lower_scenario(short, obstacle_speed=18.0, law="biased:beta=0.5", sensor="camera-good"))
    assert np.isfinite(result.min_distance) and result.avoidance_intervals
    assert np.abs(result.data["omega_cmd"]).max() <= 0.2 + 1e-12
    with pytest.raises(ParameterError, match="flies LOS-only laws only"):
        fly_sixdof(lower_scenario(short, obstacle_speed=18.0, law="mvp"))


def test_sixdof_names_a_law_that_raises_or_commands_nan(tmp_path, monkeypatch, capfd):
    import losca.flight.laws as registry
    from losca import LoscaError, register_law
    from tests.plugin_law import FAULTY, NAN

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(registry, "_REGISTRY", dict(registry._REGISTRY))
    register_law(FAULTY)
    scenario = load_scenario("paper-scenario-1-v1")
    short = scenario.model_copy(update={"simulation": scenario.simulation.model_copy(update={"horizon": 60.0})})
    with pytest.raises(LoscaError, match=r"^law 'tests-faulty:t_fail=35': its command raised an exception at t = 35.01 s of the 6-DOF run"):
        fly_sixdof(lower_scenario(short, obstacle_speed=18.0, law="tests-faulty:t_fail=35"))
    with pytest.raises(LoscaError, match=r"^law 'tests-faulty:fault=nan:t_fail=0' commanded a turn rate of NaN at t = 33 s of the 6-DOF run$"):
        fly_sixdof(lower_scenario(short, obstacle_speed=18.0, law=NAN))
    assert capfd.readouterr().err == ""


@pytest.mark.slow
def test_sixdof_loop_margins_of_the_j3cub(capsys):
    """The measured airframe (J3Cub, 23 m/s): the paper's k = 1.1 crosses over near 1.2 rad/s with a phase
    margin of 67 deg (stated: > 60) and a gain margin of 9.7 (stated: > 5); 45 deg of margin down to k = 4.7."""
    import json

    from losca.cli import main

    assert main(["sixdof-loop", "--k", "1.1", "--k", "0.3", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    paper, gentle = result["margins"]
    assert paper["crossover_frequency"] == pytest.approx(1.19, abs=0.1)
    assert paper["phase_margin_deg"] > 60.0 and paper["gain_margin"] > 5.0
    assert gentle["phase_margin_deg"] > paper["phase_margin_deg"] and paper["k_max_for_45deg"] > 3.0
    assert result["gain"][0] == pytest.approx(1.0, abs=0.03)  # the slow turn follows its command
