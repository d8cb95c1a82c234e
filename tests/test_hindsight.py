"""The hindsight bound (losca.evaluation.hindsight, `losca bound`)."""

import json

import numpy as np
import pytest

from losca.errors import ParameterError
from losca.evaluation.compare import compare_laws
from losca.evaluation.encounters import load_campaign_spec
from losca.evaluation.hindsight import DURATIONS, hindsight_bound
from losca.flight.laws import make_law
from losca.flight.sensors import sensor_profile
from tests.conftest import losca_cli


@pytest.fixture(scope="module")
def fast():
    spec = load_campaign_spec("fast-traffic-design-v1")
    return spec, hindsight_bound(spec, sensor_profile("ideal"), 400, 3)


def test_bound_is_below_every_manoeuvre_and_every_law(fast):
    """Per encounter the bound keeps the best choice, so its risk ratio is at most each manoeuvre's and at
    most any one-sided turn law's on the same draws; it induces nothing (flying straight is a choice)."""
    spec, result = fast
    b = result.bound
    assert len(result.manoeuvres) == 2 * len(DURATIONS)
    assert b["induced_nmac"] == 0.0 and b["nmac_without"] > 50
    assert b["risk_ratio"] <= min(m["risk_ratio"] for m in result.manoeuvres.values())
    (sided,) = compare_laws(spec, [make_law("sided")], sensor_profile("ideal"), 400, 3)
    assert sided.summary["nmac_without"] == b["nmac_without"]
    assert 0.0 < b["risk_ratio"] < sided.summary["risk_ratio"]
    lo, hi = b["risk_ratio_ci"]
    assert lo <= b["risk_ratio"] <= hi
    assert sum(row["nmac_without"] for row in b["by_obstacle_speed"]) == b["nmac_without"]


def test_bound_clears_every_collision_course_of_straight_line():
    """Every straight-line-v1 collision course is detected 1-2 km out; some full-rate turn clears each."""
    result = hindsight_bound(load_campaign_spec("straight-line-v1"), None, 200, 1, durations=(4.0, 10.0))
    assert result.bound["nmac_without"] == 200 and result.bound["nmac_with"] == 0
    assert max(m["risk_ratio"] for m in result.manoeuvres.values()) > 0.0
    with pytest.raises(ParameterError, match=r"durations must lie in \[0.001, 100000\] \(got 0.0\)"):
        hindsight_bound(load_campaign_spec("straight-line-v1"), None, 10, 1, durations=(0.0,))


def test_bound_cli(tmp_path):
    out = losca_cli("bound", "straight-line-v1", "--n", "50", "--seed", "1", "--laws", "paper", "--json", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert data["spec"] == "straight-line-v1" and data["n"] == 50 and np.isfinite(data["bound"]["risk_ratio"])
    (paper,) = compare_laws(load_campaign_spec("straight-line-v1"), [make_law("paper")], None, 50, 1)
    assert data["laws"]["paper"]["risk_ratio"] == paper.summary["risk_ratio"]
    assert data["laws"]["paper"]["nmac_without"] == data["bound"]["nmac_without"] == 50
    bad = losca_cli("bound", "straight-line-v1", "--n", "0", cwd=tmp_path)
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1 and not list(tmp_path.iterdir())
