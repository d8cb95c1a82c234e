"""``losca report``: one self-contained HTML page for the output folder of ``reproduce``, ``campaign`` or
``compare`` — interactive plotly figures (the library embedded, no network fetch), tables, the run's
parameters and versions."""

from __future__ import annotations

import html
import json
import math
import platform
from pathlib import Path

from ..errors import LoscaError
from ..extras import require
from ..jsonio import write_text
from ..provenance import platform_line
from ..version import __version__

__all__ = ["write_report"]


def _load(path: Path) -> dict:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise LoscaError(f"{path} is unreadable ({type(exc).__name__}); rerun the command that wrote it") from None
    if not isinstance(data, dict):
        raise LoscaError(f"{path} does not hold a losca result")
    return data


def _kind(folder: Path) -> str:
    if (folder / "compare.json").is_file():
        return "compare"
    if (folder / "campaign.json").is_file() and (folder / "summary.json").is_file():
        return "campaign"
    if (folder / "summary.json").is_file() and (folder / "claims.md").is_file():
        return "reproduce"
    raise LoscaError(
        f"{folder} holds no output of losca reproduce, campaign or compare (summary.json with claims.md, campaign.json with "
        "summary.json, or compare.json); give such a folder"
    )


def _number(value, digits: int = 4) -> str:
    if value is None:
        return "n/a"
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return html.escape(str(value))


def _table(header: list[str], rows: list[list], table_id: str = "") -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{_number(c) if not isinstance(c, str) else html.escape(c)}</td>" for c in row) + "</tr>" for row in rows)
    ident = f' id="{table_id}"' if table_id else ""
    return f"<table{ident}><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _ci(value, ci) -> str:
    return f"{_number(value)} [{_number(ci[0])}, {_number(ci[1])}]"


def _flown_on(record_holder: dict) -> dict:
    """The run's own platform, where its output recorded one (``flown_on``)."""
    return {"flown on": platform_line(record_holder["flown_on"])} if "flown_on" in record_holder else {}


def _reproduce(folder: Path, go):
    summary = _load(folder / "summary.json")
    figures, sections = [], []
    rows = [
        [c["scenario"], "attacker" if c["obstacle_speed"] is None else c["obstacle_speed"], f"{c['min_distance']:.1f}", f"{c['min_distance_without_avoidance']:.1f}"]
        for c in summary["cases"]
    ]
    sections.append(("Minimum distances [m]", _table(["scenario", "V_o [m/s]", "with avoidance", "without"], rows, "cases")))
    claims = [[str(i), c["source"], c["statement"], c["measured"], c["verdict"]] for i, c in enumerate(summary["claims"], 1)]
    sections.append(("Claims table", _table(["#", "source", "claim", "measured", "verdict"], claims, "claims")))
    inputs = summary["certificate"]["inputs"]
    sections.append(("Certificate inputs (Lemma 1)", _table(["input", "value"], [[k, v] for k, v in inputs.items()], "parameters")))
    series = folder / "series.json"
    if series.is_file():
        for case in _load(series)["cases"]:
            label = "attacker" if case["obstacle_speed"] is None else f"V_o = {case['obstacle_speed']:g} m/s"
            fig = go.Figure()
            fig.add_scatter(x=case["t"], y=case["d"], name="with avoidance")
            fig.add_scatter(x=case["t"], y=case["d_without"], name="without avoidance", line={"dash": "dot"})
            fig.add_hline(y=case["safety_distance"], line={"color": "red"}, annotation_text="d_sf")
            fig.update_layout(title=f"{case['scenario']}, {label}: distance", xaxis_title="t [s]", yaxis_title="d [m]")
            figures.append(fig)
    return "Reproduction of Cichella et al. (2017)", figures, sections, _flown_on(summary)


def _campaign(folder: Path, go):
    summary = _load(folder / "summary.json")
    manifest = _load(folder / "campaign.json")
    overall = [
        ["encounters", summary["encounters"]],
        ["risk ratio [95% CI]", _ci(summary["risk_ratio"], summary["risk_ratio_ci"])],
        ["P(NMAC | avoidance) [95% CI]", _ci(summary["p_nmac_with"], summary["p_nmac_with_ci"])],
        ["P(NMAC | none) [95% CI]", _ci(summary["p_nmac_without"], summary["p_nmac_without_ci"])],
        ["induced NMACs [95% CI]", _ci(summary["induced_nmac"], summary["induced_nmac_ci"])],
        *(
            [
                ["LoWC risk ratio [95% CI]", _ci(summary["lowc_risk_ratio"], summary["lowc_risk_ratio_ci"])],
                ["P(LoWC | avoidance) [95% CI]", _ci(summary["p_lowc_with"], summary["p_lowc_with_ci"])],
                ["P(LoWC | none) [95% CI]", _ci(summary["p_lowc_without"], summary["p_lowc_without_ci"])],
                ["induced LoWCs [95% CI]", _ci(summary["induced_lowc"], summary["induced_lowc_ci"])],
            ]
            if "lowc_risk_ratio" in summary
            else []
        ),
        ["effective sample size", summary.get("effective_sample_size")],
        ["mean time in avoidance [s]", summary["time_in_avoidance_mean"]],
        ["mean max deviation [m]", summary["max_deviation_mean"]],
        ["mean extra path [m]", summary["extra_path_length_mean"]],
    ]
    sections = [("Risk ratio", _table(["quantity", "value"], overall, "overall"))]
    if "flown_on" in summary:
        sections.append(("Flown on", _table(["shards", "encounters", "platform"], [[g["shards"], g["encounters"], platform_line(g)] for g in summary["flown_on"]], "flown-on")))
    figures = []
    for key, title, unit in (("by_obstacle_speed", "obstacle speed", "m/s"), ("by_detection_range", "detection range", "m")):
        rows = summary[key]
        sections.append((f"By {title}", _table(
            [f"{title} [{unit}]", "encounters", "NMAC without", "NMAC with", "risk ratio [95% CI]"],
            [[f"[{r['low']:g}, {r['high']:g})", r["encounters"], r["nmac_without"], r["nmac_with"], _ci(r["risk_ratio"], r["risk_ratio_ci"])] for r in rows],
        )))  # fmt: skip
        centres = [0.5 * (r["low"] + r["high"]) for r in rows]
        ratio = [r["risk_ratio"] for r in rows]
        upper = [None if r["risk_ratio"] is None else r["risk_ratio_ci"][1] - r["risk_ratio"] for r in rows]
        lower = [None if r["risk_ratio"] is None else r["risk_ratio"] - r["risk_ratio_ci"][0] for r in rows]
        fig = go.Figure(go.Bar(x=centres, y=ratio, error_y={"type": "data", "array": upper, "arrayminus": lower}, name="risk ratio"))
        fig.update_layout(title=f"Risk ratio by {title} (95% CI; a bin with no unavoided NMAC has none)", xaxis_title=f"{title} [{unit}]", yaxis_title="risk ratio")
        figures.append(fig)
    hist = summary["min_distance_histogram"]
    fig = go.Figure()
    for arm, label in (("with", "with avoidance"), ("without", "without avoidance")):
        counts = hist[arm]
        total = sum(counts) or 1.0
        cumulative, running = [], 0.0
        for c in counts:
            running += c
            cumulative.append(running / total)
        fig.add_scatter(x=hist["edges"][1:] + [hist["edges"][-1]], y=cumulative, name=label, line={"shape": "hv"})
    fig.add_vline(x=summary.get("nmac_distance", summary.get("nmac_volume", {}).get("horizontal")), line={"color": "red"}, annotation_text="NMAC")
    fig.update_layout(
        title="Minimum-distance CDF (unavoided: a step at 0 when every encounter is a collision course)",
        xaxis={"type": "log", "title": "minimum distance [m]", "range": [math.log10(hist["edges"][1]), math.log10(hist["edges"][-1])]},
        yaxis={"title": "fraction of encounters", "range": [0, 1.02]},
    )
    figures.append(fig)
    spec = manifest["manifest"]["spec"]
    parameters = {"spec": spec["id"], "n": manifest["manifest"]["n"], "seed": manifest["manifest"]["seed"], "law": spec["avoidance"]["law"],
                  "law params": json.dumps(spec["avoidance"]["params"]), "sensor": json.dumps(spec["avoidance"]["sensor"]),
                  "shard format": manifest["manifest"]["format"], "losca (shards)": manifest.get("losca")}  # fmt: skip
    return f"Campaign {spec['id']}", figures, sections, parameters


def _compare(folder: Path, go):
    data = _load(folder / "compare.json")
    laws = data["laws"]
    lowc = all("lowc_risk_ratio" in s for s in laws.values())
    rows = [
        [law, "full-info" if s["full_info"] else "LOS-only", _ci(s["risk_ratio"], s["risk_ratio_ci"]), s["induced_nmac"],
         *([_ci(s["lowc_risk_ratio"], s["lowc_risk_ratio_ci"]), s["induced_lowc"]] if lowc else []),
         s["time_in_avoidance_mean"], s["max_deviation_mean"], s["extra_path_length_mean"]]
        for law, s in laws.items()
    ]  # fmt: skip
    head = ["law", "kind", "risk ratio [95% CI]", "induced NMACs", *(["LoWC risk ratio [95% CI]", "induced LoWCs"] if lowc else []),
            "mean time in avoidance [s]", "mean max deviation [m]", "mean extra path [m]"]  # fmt: skip
    sections = [("Laws on the same draws", _table(head, rows, "laws"))]
    fig = go.Figure()
    for law, s in laws.items():
        if s["risk_ratio"] is None:
            continue
        fig.add_scatter(
            x=[s["max_deviation_mean"]], y=[s["risk_ratio"]], mode="markers+text", text=[law], textposition="top center", name=law,
            error_y={"type": "data", "array": [s["risk_ratio_ci"][1] - s["risk_ratio"]], "arrayminus": [s["risk_ratio"] - s["risk_ratio_ci"][0]]},
            marker={"symbol": "square" if s["full_info"] else "circle"},
        )  # fmt: skip
    fig.update_layout(title="Risk ratio against mean maximum deviation (95% CI; squares: full-info)", xaxis_title="mean max deviation [m]", yaxis_title="risk ratio")
    parameters = {"spec": data["spec"], "sensor": data["sensor"], "n": data["n"], "seed": data["seed"], "losca (run)": data.get("losca"), **_flown_on(data)}
    return f"Law comparison on {data['spec']}, sensor {data['sensor']}", [fig], sections, parameters


BUILDERS = {"reproduce": _reproduce, "campaign": _campaign, "compare": _compare}

STYLE = """body{font-family:system-ui,sans-serif;margin:2em;max-width:80em}table{border-collapse:collapse;margin:1em 0}
td,th{border:1px solid #bbb;padding:.25em .6em;text-align:left;vertical-align:top}th{background:#eee}.plot{margin:1.5em 0}"""


def write_report(folder: Path, target: Path) -> str:
    """Write the HTML report of ``folder`` to ``target``.

    Parameters
    ----------
    folder : Path
        An output folder of ``losca reproduce``, ``campaign`` or ``compare``.
    target : Path
        The HTML file to write.

    Returns
    -------
    str
        The kind of folder: "reproduce", "campaign" or "compare".
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise LoscaError(f"{folder} is not a folder; give the --out folder of losca reproduce, campaign or compare")
    kind = _kind(folder)
    require("plotly", "HTML reports")
    go = require("plotly.graph_objects", "HTML reports")
    pio = require("plotly.io", "HTML reports")
    try:
        title, figures, sections, parameters = BUILDERS[kind](folder, go)
    except (KeyError, IndexError, TypeError, ValueError, AttributeError) as exc:
        what = f"field {exc.args[0]!r} missing" if isinstance(exc, KeyError) and exc.args else f"{type(exc).__name__}: {exc}"
        raise LoscaError(f"{folder} holds a {kind} output that losca report cannot read ({what}); rerun losca {kind} into a new --out") from None
    import plotly
    from plotly.offline import get_plotlyjs

    plots = "".join(
        f'<div class="plot">{pio.to_html(fig, include_plotlyjs=False, full_html=False, div_id=f"plot-{k}", config={"displaylogo": False})}</div>'
        for k, fig in enumerate(figures)
    )
    versions = {"losca (this report)": __version__, "plotly (this report)": plotly.__version__, "python (this report)": platform.python_version(), "folder": str(folder.resolve())}
    body = "".join(f"<h2>{html.escape(name)}</h2>{content}" for name, content in sections)
    meta = _table(["parameter", "value"], [[k, v] for k, v in {**parameters, **versions}.items()], "versions")
    page = (
        f'<!DOCTYPE html><html lang="en"><head><meta charset="utf-8"><title>{html.escape(title)}</title><style>{STYLE}</style>'
        f'<script type="text/javascript">{get_plotlyjs()}</script></head><body><h1>{html.escape(title)}</h1>'
        f"{body}<h2>Figures</h2>{plots}<h2>Run and versions</h2>{meta}</body></html>"
    )
    write_text(target, page)
    return kind
