"""A campaign's report files: tables.md and the figures, next to its summary.json."""

from __future__ import annotations

from pathlib import Path

from ..errors import check_flag
from ..evaluation.campaign import CampaignResult, report_markdown
from ..jsonio import write_text


def write_report(result: CampaignResult, figures: bool = True) -> list[Path]:
    """Write tables.md and the figures (risk ratio by speed, minimum-distance CDF) next to summary.json.

    Parameters
    ----------
    result : CampaignResult
        A finished campaign.
    figures : bool
        Draw the figures (matplotlib); without them only tables.md is written.

    Returns
    -------
    list of Path
        The files of the report, summary.json first.
    """
    figures = check_flag("figures", figures)
    out = result.out
    tables = write_text(out / "tables.md", report_markdown(result.summary) + "\n")
    if not figures:
        return [out / "summary.json", tables]
    from . import plots

    return [
        out / "summary.json",
        tables,
        plots.campaign_risk_by_speed(result.summary, out / "risk_ratio_by_speed.png"),
        plots.campaign_min_distance_cdf(result.summary, out / "min_distance_cdf.png"),
    ]
