"""Encounters from the MIT LL models: the pairing weights, the placement, the tracked intruder in the
kernel, the vertical field of view, weighted campaigns."""

import csv
import math

import numpy as np
import pytest
from scipy.integrate import quad

from losca.core.engine import OBSTACLE_TRACK, SUMMARY
from losca.evaluation.encounters import campaign_from_dict, draw_encounters, load_campaign_spec, lower
from losca.evaluation.model_encounters import Proposal, relative_speed_norm
from losca.flight.engine import fly, run_batch
from losca.flight.sensors import sensor_profile
from losca.seeds import generator
from tests.paths import DATA
from tests.test_campaign import _spec_dict

KT_FT_S = 1.0 / 0.592483801295896
"""ft/s per knot as the pairing tool writes its metadata (speeds in kt = ft/s x 0.592483801295896)."""


def test_upstream_weight_formula_reproduces_the_pairing_tools_weight():
    """Encounter 1 of the pairing tool's example metadata (level flight) with UncorVsUncor.ini's
    proposals: w = 4 sqrt(A) E(k) (1 / (2 maxHMD)) / q(hmd) / a(vmd), in ft and ft/s."""
    row = next(csv.DictReader((DATA / "mitll" / "metaData_extracted.csv").open()))
    v1, v2 = float(row["ownSpeedAtTCA_kt"]) * KT_FT_S, float(row["intSpeedAtTCA_kt"]) * KT_FT_S
    hmd = Proposal(edges=[-18240, -1500, -500, 0, 500, 1500, 18240], proportions=[1 / 1.5, 1 / 1.25, 1, 1, 1 / 1.25, 1 / 1.5])
    vmd = Proposal(edges=[-1500, -500, -100, 0, 100, 500, 1500], proportions=[1 / 2, 1 / 1.5, 1, 1, 1 / 1.5, 1 / 2])
    dh = float(row["intHeightAtTCA_ft"]) - float(row["ownHeightAtTCA_ft"])
    w = relative_speed_norm(v1, v2, 0.0, "upstream") * (1 / (2 * 60761.15)) / hmd.density(np.array([float(row["hmd"])])) / vmd.acceptance(np.array([dh]))
    assert float(w[0]) == pytest.approx(float(row["w"]), rel=1e-12)


@pytest.mark.parametrize("v1, v2, rate", [(23.0, 50.0, 0.0), (23.0, 23.0, 3.0), (40.0, 5.0, -2.0), (0.0, 30.0, 1.0)])
def test_exact_weight_is_the_mean_relative_speed_over_headings(v1, v2, rate):
    mean = quad(lambda psi: math.sqrt(v1**2 + v2**2 - 2 * v1 * v2 * math.cos(psi) + rate**2), -math.pi, math.pi, epsabs=1e-12)[0] / (2 * math.pi)
    assert float(relative_speed_norm(v1, v2, rate)) == pytest.approx(mean, rel=1e-10)


def test_proposal_density_integrates_to_one_and_acceptance_peaks_at_one():
    p = Proposal(edges=[-3.0, -1.0, 0.0, 2.0], proportions=[1.0, 2.0, 0.5])
    x = np.linspace(-3.0, 2.0, 500_001)[:-1] + 5e-6
    assert p.density(x).sum() * 1e-5 == pytest.approx(1.0, rel=1e-6)
    assert p.acceptance(np.array([-0.5, 1.0, 5.0])).tolist() == [1.0, 0.25, 0.0]
    draws = p.draw(np.random.default_rng(0), 200_000)
    assert np.mean(draws < -1.0) == pytest.approx(1 / 3.5, abs=0.005)


@pytest.fixture(scope="module")
def fwse():
    spec = load_campaign_spec("mitll-fwse-v1")
    draws = draw_encounters(spec, generator(11, 0), 0, 600)
    return spec, draws, run_batch(lower(spec, draws, False))


def test_the_unavoided_miss_is_the_drawn_one(fwse):
    """Placement puts the straight-line CPA at t_CPA with |hmd|; the re-check keeps the sampled (manoeuvring)
    tracks within 500 ft of it; straight intruders realise it to 1e-6 m."""
    spec, draws, unavoided = fwse
    error = np.abs(unavoided.min_distance - np.abs(draws.miss_distance))
    assert error.max() < spec.encounter.max_hmd_shift
    exact = error < 1e-6
    assert exact.mean() > 0.3
    assert np.allclose(unavoided.time_of_min_distance[exact], spec.encounter.time_to_cpa, atol=1e-6)
    assert np.allclose(unavoided.vertical_separation[exact], np.abs(draws.extra["vertical_miss"][exact]), atol=1e-6)
    assert np.all(draws.weight > 0) and np.all(np.isfinite(draws.weight))
    assert np.all(draws.obstacle_speed > 0)


def test_the_kernel_flies_the_sampled_track_exactly(fwse):
    spec, draws, _ = fwse
    batch = lower(spec, draws, False).rows(slice(0, 3))
    assert np.all(batch.obstacle[:, 1 - 1 + 0] == OBSTACLE_TRACK)
    flown = fly(batch, threads=1, record=True)
    for j in range(3):
        series = flown.series(j)
        steps = round(1.0 / batch.dt[j])
        last = len(series["t"]) // steps
        k = np.arange(last)
        assert np.allclose(series["x_o"][k * steps], batch.track[j, k, 0], atol=1e-9)
        assert np.allclose(series["y_o"][k * steps], batch.track[j, k, 1], atol=1e-9)
        mid = k[:-1] * steps + steps // 2
        assert np.allclose(series["x_o"][mid], 0.5 * (batch.track[j, k[:-1], 0] + batch.track[j, k[:-1] + 1, 0]), atol=1e-9)


def test_nmac_and_lowc_flags_agree_with_the_recorded_separation(fwse):
    """The chord tests against a dense check of the recorded samples (they may only add entries that
    happen between samples)."""
    spec, draws, unavoided = fwse
    batch = lower(spec, draws, False)
    pick = np.flatnonzero(unavoided.nmac)[:5].tolist() + np.flatnonzero(unavoided.lowc & ~unavoided.nmac)[:5].tolist() + np.flatnonzero(~unavoided.lowc)[:5].tolist()
    sub = batch.rows(np.array(pick))
    flown = fly(sub, threads=1, record=True)
    dthr, zthr, _, _ = spec.encounter.well_clear.thresholds()
    for j in range(len(pick)):
        s = flown.series(j)
        t = s["t"]
        h_o = np.interp(t, np.arange(sub.track.shape[1]), sub.track[j, :, 2])
        dz = np.abs(h_o - sub.uav[j, 12])
        nmac = np.any((s["d"] < spec.encounter.nmac.horizontal) & (dz < spec.encounter.nmac.vertical))
        lowc = np.any((s["d"] <= dthr) & (dz <= zthr))
        assert flown.summaries[j, SUMMARY.nmac] == float(nmac) or (nmac is np.False_ and flown.summaries[j, SUMMARY.nmac] == 1.0)
        assert flown.summaries[j, SUMMARY.lowc] == float(lowc) or (lowc is np.False_ and flown.summaries[j, SUMMARY.lowc] == 1.0)
    assert unavoided.nmac.sum() >= 5


def test_the_camera_does_not_see_far_above_or_below(fwse):
    """Encounters whose intruder stays outside the camera's vertical field of view until the camera would
    otherwise have acquired it are acquired later with camera-good than with an unlimited vertical view."""
    spec, draws, _ = fwse
    good = sensor_profile("camera-good")
    unlimited = good.model_copy(update={"half_vfov_deg": 90.0})
    first_good = run_batch(lower(spec, draws, True, sensor=good)).first_detection
    first_open = run_batch(lower(spec, draws, True, sensor=unlimited)).first_detection
    assert np.all(first_good >= first_open - 1e-9)
    assert np.mean(first_good > first_open + 0.1) > 0.02
    assert np.all(first_good[np.abs(draws.extra["vertical_miss"]) < 20.0] <= first_open[np.abs(draws.extra["vertical_miss"]) < 20.0] + 2.0)


def test_model_specs_refuse_an_obstacle_block_and_a_fractional_horizon():
    from losca import ScenarioError

    data = _spec_dict("mitll-fwse-v1")
    with pytest.raises(ScenarioError, match="remove \\[obstacle\\]"):
        campaign_from_dict({**data, "obstacle": {"kind": "straight"}})
    with pytest.raises(ScenarioError, match="whole seconds"):
        campaign_from_dict({**data, "simulation": {**data["simulation"], "horizon": 50.5}})
    bad = {**data, "encounter": {**data["encounter"], "horizontal_miss": {"edges": [-100.0, 0.0, 200.0], "proportions": [1.0, 1.0]}}}
    with pytest.raises(ScenarioError, match="symmetric about 0"):
        campaign_from_dict(bad)
