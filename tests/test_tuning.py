"""losca tune: the search stays on design specs, reports on held-out ones, and is seeded."""

import pytest

from losca import LoscaError
from losca.cli import main
from losca.evaluation.tuning import HELD_OUT_SPECS, parse_box, tune


def test_held_out_specs_cannot_be_tuned_on():
    with pytest.raises(LoscaError, match="near-miss-v1 is a held-out spec"):
        tune("biased", {"beta": (0.2, 1.0)}, ["near-miss-v1"], [], 10, 2, 0)
    assert {"near-miss-v1", "crossing-v1", "mitll-fwse-v1"} <= set(HELD_OUT_SPECS)


def test_a_spec_tuned_on_is_not_reported_as_held_out(tmp_path):
    """Neither by its id nor as a file of the same spec: a held-out figure must come from draws the search did not see."""
    from losca.scenarios import _builtin_files

    copy = tmp_path / "copy.toml"
    copy.write_text(_builtin_files("campaigns")["manoeuvring-v1"].read_text())
    for held_out in (["straight-line-v1"], ["crossing-v1", str(copy)]):
        with pytest.raises(LoscaError, match=r"^--held-out (straight-line|manoeuvring)-v1 is also a --design spec"):
            tune("biased", {"beta": (0.2, 1.0)}, ["straight-line-v1", "manoeuvring-v1"], held_out, 10, 2, 0)
    for design, held_out, flag in ((["straight-line-v1", str(copy), "manoeuvring-v1"], [], "--design"), (["straight-line-v1"], [str(copy), "manoeuvring-v1"], "--held-out")):
        with pytest.raises(LoscaError, match=rf"^{flag} manoeuvring-v1 is given twice: each spec counts once; name it once$"):
            tune("biased", {"beta": (0.2, 1.0)}, design, held_out, 10, 2, 0)  # it had flown twice and counted once


@pytest.mark.parametrize(
    "items, match",
    [(["gamma=0:1"], "has no parameter 'gamma'"), (["beta=1:0.5"], "LOW must be below HIGH"), (["beta=0:x"], "NAME=LOW:HIGH"), ([], "at least one")],
)
def test_box_errors_name_the_problem(items, match):
    with pytest.raises(LoscaError, match=match):
        parse_box("biased", items)


def test_tune_picks_a_pareto_point_and_reports_it_held_out():
    result = tune("biased", {"beta": (0.2, 1.2)}, ["straight-line-v1"], ["crossing-v1"], 300, 3, 5)
    again = tune("biased", {"beta": (0.2, 1.2)}, ["straight-line-v1"], ["crossing-v1"], 300, 3, 5)
    assert result.to_dict() == again.to_dict()
    chosen = result.chosen
    assert chosen["pareto"] and chosen["extra_path_length_mean"] <= 1.3 * result.reference["extra_path_length_mean"]
    front = [p for p in result.points if p["pareto"]]
    assert all(not (q["risk_ratio"] < chosen["risk_ratio"] and q["extra_path_length_mean"] <= 1.3 * result.reference["extra_path_length_mean"]) for q in front)
    assert set(result.held_out) == {"crossing-v1"} and "paper" in result.held_out["crossing-v1"]
    assert len(result.points) == 4  # the default and three drawn points


def test_tune_cli(capsys):
    assert main(["tune", "biased", "--design", "straight-line-v1", "--param", "beta=0.3:0.9", "--n", "200", "--points", "2", "--held-out", "near-miss-v1"]) == 0
    out = capsys.readouterr().out
    assert "## Held-out specs (never tuned on)" in out and "`near-miss-v1`" in out and "chosen" in out
    assert main(["tune", "biased", "--design", "mitll-fwse-v1", "--param", "beta=0.3:0.9"]) == 2
