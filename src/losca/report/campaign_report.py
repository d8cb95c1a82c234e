"""A campaign's report files: tables.md and the figures, next to its summary.json."""

from __future__ import annotations

from pathlib import Path

from ..evaluation.campaign import CampaignResult, report_markdown
from . import plots


def write_report(result: CampaignResult) -> list[Path]:
    """Write tables.md and the figures (risk ratio by speed, minimum-distance CDF) next to summary.json.

    Parameters
    ----------
    result : CampaignResult
        A finished campaign.

    Returns
    -------
    list of Path
        The files of the report, summary.json first.
    """
    out = result.out
    tables = out / "tables.md"
    tables.write_text(report_markdown(result.summary) + "\n", encoding="utf-8")
    return [
        out / "summary.json",
        tables,
        plots.campaign_risk_by_speed(result.summary, out / "risk_ratio_by_speed.png"),
        plots.campaign_min_distance_cdf(result.summary, out / "min_distance_cdf.png"),
    ]
