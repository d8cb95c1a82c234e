"""DO-365 well clear against NASA DAIDALUS v2.0.4's gold alerting outputs, row by row."""

import json
import math
from importlib import resources

import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from losca.cli import main
from losca.core.separation import chord_closest, chord_inside, may_come_within, wcv_horizontal, wcv_vertical
from losca.wellclear import WellClearError, alerting_rows, format_csv, load_configuration, load_scenario, parse_scenario
from losca.wellclear.config import parse_configuration
from tests.paths import DATA

DAA = DATA / "daidalus"
TOLERANCE = 5e-7
"""The gold files print at most 6 decimals."""


def _fields(line):
    return [f.strip() for f in line.split(",")]


def _assert_rows_match(ours: str, gold: str, columns):
    ours_lines, gold_lines = ours.splitlines(), gold.splitlines()
    assert len(ours_lines) == len(gold_lines)
    assert ours_lines[:2] == gold_lines[:2]
    for a, b in zip(ours_lines[2:], gold_lines[2:]):
        fa, fb = _fields(a), _fields(b)
        for k in columns:
            if fa[k] == fb[k]:
                continue
            assert fa[k] not in ("", "infty") and fb[k] not in ("", "infty"), (fa[0], k, fa[k], fb[k])
            assert abs(float(fa[k]) - float(fb[k])) <= TOLERANCE, (fa[0], k, fa[k], fb[k])


def test_every_column_of_the_no_sum_gold_file():
    steps, _ = load_scenario(DAA / "H1.daa")
    ours = format_csv(alerting_rows(steps, load_configuration("DO_365B_no_SUM")))
    gold = (DAA / "DaidalusqAlerting-no_sum.csv").read_text()
    _assert_rows_match(ours, gold, range(18))
    assert ours == gold  # the same text, byte for byte
    levels = [int(_fields(line)[4]) for line in ours.splitlines()[2:]]
    assert levels.count(2) == 30 and levels.count(3) == 64  # the gold file's counts


def test_state_columns_of_the_sum_gold_file():
    steps, _ = load_scenario(DAA / "H1_SUM.daa")
    ours = format_csv(alerting_rows(steps, load_configuration("DO_365B_SUM"), ignore_sum=True))
    _assert_rows_match(ours, (DAA / "DaidalusAlerting-sum.csv").read_text(), range(8, 18))


def test_a_sum_configuration_is_refused_without_ignore_sum():
    steps, _ = load_scenario(DAA / "H1_SUM.daa")
    with pytest.raises(WellClearError, match="pass --ignore-sum"):
        alerting_rows(steps, load_configuration("DO_365B_SUM"))
    for not_a_flag in ("false", 0, None):  # read by its truth value, "false" would have ignored SUM
        with pytest.raises(WellClearError, match="ignore_sum must be True or False"):
            alerting_rows(steps, load_configuration("DO_365B_SUM"), ignore_sum=not_a_flag)


def test_cli_csv_and_json(tmp_path, capsys):
    conf = tmp_path / "DO_365B_no_SUM.conf"
    conf.write_text(resources.files("losca.wellclear").joinpath("data", "DO_365B_no_SUM.conf").read_text())
    assert main(["wellclear", str(DAA / "H1.daa"), "--config", str(conf), "--csv"]) == 0
    csv_text = capsys.readouterr().out
    _assert_rows_match(csv_text, (DAA / "DaidalusqAlerting-no_sum.csv").read_text(), range(18))
    assert main(["wellclear", str(DAA / "H1.daa"), "--config", "DO_365B_no_SUM", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert len(rows) == 230 and rows[0]["Time to Volume of Alert(1)"] == pytest.approx(165.268871, abs=TOLERANCE)
    assert rows[0]["Projected TCOA"] is None and max(r["Alert Level"] for r in rows) == 3


@pytest.mark.parametrize(
    "text, match",
    [
        ("NAME, lat, lon, alt, vx, vy, vz, time\n[none], [deg], [deg], [ft], [knot], [knot], [fpm], [s]\nA, 1, 2, x, 0, 0, 0, 0\n", "could not convert"),
        ("NAME, lat, lon, vx, vy, vz, time\n[none], [deg], [deg], [knot], [knot], [fpm], [s]\n", "needs position columns"),
        ("NAME, sx, sy, sz, vx, vy, vz, time\n[none], [parsec], [nmi], [ft], [knot], [knot], [fpm], [s]\nA,0,0,0,0,0,0,0\n", r"unknown unit \[parsec\]"),
        ("NAME, sx, sy, sz, vx, vy, vz, time\n[none], [nmi], [nmi], [ft], [knot], [knot], [fpm], [s]\nA,0,nan,0,0,0,0,0\n", r"bad.daa:3: sy must be a finite number \(got 'nan'\)"),
        ("NAME, sx, sy, sz, vx, vy, vz, time\n[none], [nmi], [nmi], [ft], [knot], [knot], [fpm], [s]\nA,0,0,0,0,0,0,inf\n", r"bad.daa:3: time must be a finite number \(got 'inf'\)"),
        # a huge speed overflowed the geodetic projection (math domain error); a latitude beyond the pole was projected
        ("NAME, lat, lon, alt, vx, vy, vz, time\n[none], [deg], [deg], [ft], [knot], [knot], [fpm], [s]\nA,34,-117,17000,1e308,200,0,0\n", r"bad.daa:3: a speed of 5.14444e\+307 m/s is beyond 1000 m/s"),
        ("NAME, lat, lon, alt, vx, vy, vz, time\n[none], [deg], [deg], [ft], [knot], [knot], [fpm], [s]\nA,134,-117,17000,0,200,0,0\n", r"bad.daa:3: lat must be in \[-90, 90\] deg \(got '134' \[deg\]\)"),
        ("NAME, sx, sy, sz, vx, vy, vz, time\n[none], [m], [m], [m], [knot], [knot], [fpm], [s]\nA,0,1e300,0,0,0,0,0\n", r"bad.daa:3: sy must be within \+-1e\+07 m \(got '1e300'\)"),
    ],
)
def test_malformed_scenarios_name_the_problem(text, match):
    with pytest.raises(WellClearError, match=match):
        parse_scenario(text, "bad.daa")



@pytest.mark.parametrize(
    "extra, match",
    [
        ("corective_region = NEAR\n", r"unknown key 'corective_region': neither a DAIDALUS v2 parameter nor one of an alerter that 'alerters' names \(DWC_Phase_I, DWC_Phase_II, DWC_Non_Coop\); check its spelling"),
        ("TCASII_alert_1_region = NEAR\n", r"unknown key 'TCASII_alert_1_region'"),
        ("alerting_m = 0\nalerting_n = 0\n", r"losca evaluates the M-of-N filter with integers 1 <= alerting_m <= alerting_n \(got 0, 0\)"),
        ("horizontal_nmac = 500.0 0\n", r"mine.conf: horizontal_nmac must be a finite number >= 0 \(got '500.0 0'\)"),
        ("DWC_Phase_I_alert_2_region = MIDDLE\n", r"mine.conf: DWC_Phase_I_alert_2_region must be one of NONE, FAR, MID, NEAR \(got 'MIDDLE'\)"),
        ("corrective_region = mid\n", r"mine.conf: corrective_region must be one of NONE, FAR, MID, NEAR \(got 'mid'\)"),
    ],
)
def test_a_configuration_key_that_is_no_daidalus_parameter_is_refused(extra, match):
    """A misspelt optional key (corrective_region, horizontal_nmac) would have left its default in force."""
    text = resources.files("losca.wellclear").joinpath("data", "DO_365B_no_SUM.conf").read_text()
    assert len(parse_configuration(text).values) == 182
    with pytest.raises(WellClearError, match=match):
        parse_configuration(text + extra, "mine.conf")

def test_cli_refuses_a_missing_file_in_one_line(tmp_path, capsys):
    assert main(["wellclear", str(tmp_path / "none.daa"), "--csv"]) == 2
    err = capsys.readouterr().err.strip()
    assert "none.daa" in err and len(err.splitlines()) == 1


def test_predicates_at_their_boundaries():
    d, z = 2200 * 0.3048, 450 * 0.3048
    assert wcv_horizontal(d, 0.0, 0.0, 0.0, d, 0.0) and not wcv_horizontal(d * 1.0001, 0.0, -100.0, 0.0, d, 0.0)
    assert wcv_horizontal(d * 1.5, 0.0, -50.0, 0.0, d, 35.0)  # tau_mod = (D^2 - 2.25 D^2) / (-75 D) = 11.2 s <= 35 s
    assert wcv_vertical(z, 5.0, z, 0.0) and not wcv_vertical(z * 1.01, -5.0, z, 0.0) and wcv_vertical(z * 1.5, -5.0, z, 45.0)  # t_coa = 41 s
    # a chord passing 100 m from the axis at 10 m height enters a 152.4 m x 30.48 m cylinder, not a 90 m one
    assert chord_inside(-500.0, 100.0, 1000.0, 0.0, 10.0, 0.0, 152.4, 30.48)
    assert not chord_inside(-500.0, 100.0, 1000.0, 0.0, 10.0, 0.0, 90.0, 30.48)
    # inside horizontally for s in [0.4, 0.6], vertically for s in [0.643, 0.786]: no entry
    assert not chord_inside(-500.0, 0.0, 1000.0, 0.0, 100.0, -140.0, 100.0, 10.0)


def test_the_detection_interval_starts_at_zero_exactly_when_the_kernels_predicate_says_violation():
    """The alerting's intervals and the kernels' WCV predicates are one definition: on random relative
    states, t_in = 0 if and only if WCV_TAUMOD and TCOA hold now (DO-365B en-route DWC: TTHR 35 s)."""
    import numpy as np

    from losca.wellclear import conflict_interval

    config = load_configuration("DO_365B_no_SUM")
    det = config.alerters[0].levels[1].detector
    rng = np.random.default_rng(8)
    agree = 0
    for s, v in zip(rng.uniform(-3000.0, 3000.0, (3000, 3)) * [1, 1, 0.2], rng.uniform(-150.0, 150.0, (3000, 3)) * [1, 1, 0.05]):
        now = wcv_horizontal(s[0], s[1], v[0], v[1], det.dthr, det.tthr) and wcv_vertical(s[2], v[2], det.zthr, det.tcoa)
        t_in, _ = conflict_interval(tuple(s), tuple(v), config.lookahead_time, det)
        assert (t_in == 0.0) == now
        agree += now
    assert agree > 100  # both kinds of state were drawn


_COORD = st.floats(-1e5, 1e5, allow_nan=False)


@settings(max_examples=2000, deadline=None)
@given(_COORD, _COORD, _COORD, _COORD, st.floats(1e-3, 1e4), st.floats(-1.0, 1.0))
@example(0.0, 0.0, 0.0, 1.4065012707704024e-161, 1.0, 0.0)  # a chord of 1e-161 m, once read as touching the circle
def test_the_steps_chord_filter_never_hides_an_entry_or_a_new_minimum(ax, ay, ex, ey, radius, nudge):
    """The step skips chord_inside and the minimum's sqrt where may_come_within is False; there, the chord
    never enters the radius and its distance is above it. Chords are also aimed to pass within 1e-12 of
    the radius on either side (``nudge``), where rounding decides."""
    ee = ex * ex + ey * ey
    if ee > 0.0:  # slide the chord sideways so that the line passes at radius (1 + 1e-12 nudge)
        ux, uy = -ey / math.sqrt(ee), ex / math.sqrt(ee)
        along = (ax * ex + ay * ey) / ee
        offset = radius * (1.0 + 1e-12 * nudge)
        ax, ay = along * ex + offset * ux, along * ey + offset * uy
    closest_sq, _ = chord_closest(ax, ay, ex, ey)
    ends_sq = ax * ax + ay * ay + (ax + ex) ** 2 + (ay + ey) ** 2
    if not may_come_within(closest_sq, radius, ends_sq):
        assert not chord_inside(ax, ay, ex, ey, 0.0, 0.0, radius, 1.0)
        assert math.sqrt(closest_sq) > radius


def test_the_chord_filter_passes_the_chords_that_come_near():
    """It filters: a chord 1 % beyond the radius is skipped, one at the radius is not."""
    assert not may_come_within(101.0**2, 100.0, 2 * 500.0**2)
    assert may_come_within(100.0**2, 100.0, 2 * 500.0**2)
    assert may_come_within(chord_closest(-500.0, 100.0, 1000.0, 0.0)[0], 100.0, 2 * 510.0**2)
