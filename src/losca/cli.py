"""The ``losca`` command line. Errors print one line, no traceback, and exit with code 2."""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Optional

import typer
from rich.console import Console
from rich.table import Table

from .errors import LoscaError

app = typer.Typer(
    help="UAV collision avoidance from the line-of-sight angle alone (Cichella et al., 2017).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
console = Console(markup=False, highlight=False)


def _print_json(obj) -> None:
    from .jsonio import dumps

    typer.echo(dumps(obj))


@app.command()
def scenarios() -> None:
    """List the built-in scenarios."""
    from .scenarios import builtin_ids, load_scenario

    table = Table("id", "title")
    for sid in builtin_ids():
        table.add_row(sid, load_scenario(sid).title)
    console.print(table)


@app.command()
def run(
    scenario: str = typer.Argument(..., help="Built-in scenario id or path to a TOML file."),
    obstacle_speed: Optional[float] = typer.Option(None, help="Override the obstacle speed [m/s]."),
    no_avoidance: bool = typer.Option(False, "--no-avoidance", help="Fly the nominal task only."),
    out: Optional[Path] = typer.Option(None, help="Output folder (default ./losca-out/<id>)."),
    fmt: str = typer.Option("csv", "--format", help="Time-series format: csv or parquet."),
    as_json: bool = typer.Option(False, "--json", help="Print the summary as JSON."),
) -> None:
    """Fly one scenario; write the time series and summary.json."""
    from .scenarios import load_scenario
    from .sim import simulate

    if fmt not in ("csv", "parquet"):
        raise LoscaError(f"--format must be 'csv' or 'parquet' (got {fmt!r})")
    spec = load_scenario(scenario)
    result = simulate(spec, obstacle_speed=obstacle_speed, avoidance=not no_avoidance)
    files = result.write(out or Path("losca-out") / spec.id, fmt)
    summary = result.summary()
    if as_json:
        _print_json(summary)
        return
    table = Table(title=f"{spec.id}" + (" (no avoidance)" if no_avoidance else ""))
    table.add_column("quantity")
    table.add_column("value", justify="right")
    table.add_row("min distance [m]", f"{result.min_distance:.2f}")
    table.add_row("time of min distance [s]", f"{result.time_of_min_distance:.2f}")
    table.add_row("safety distance [m]", f"{result.safety_distance:g}")
    table.add_row("kept", "yes" if summary["safety_distance_kept"] else "NO")
    table.add_row("avoidance intervals [s]", ", ".join(f"[{a:g}, {b:g}]" for a, b in result.avoidance_intervals) or "none")
    console.print(table)
    console.print("wrote " + ", ".join(str(f) for f in files))


@app.command()
def certify(
    k: float = typer.Option(1.1, "--k", help="Gain k of Eq. (7) [1/s]."),
    vr: float = typer.Option(23.0, "--vr", help="Nominal UAV speed V_r [m/s]."),
    vr_min: float = typer.Option(18.0, "--vr-min", help="V_r,min [m/s]."),
    vr_max: float = typer.Option(32.0, "--vr-max", help="V_r,max [m/s]."),
    dd: float = typer.Option(40.0, "--dd", help="d_d [m]."),
    dsf: float = typer.Option(50.0, "--dsf", help="Safety distance d_sf [m]."),
    btr: float = typer.Option(0.0, "--btr", help="Tracking turn-rate bound b_tr [rad/s]."),
    cd: Optional[float] = typer.Option(None, "--cd", help="c_d (default: the largest (16) allows)."),
    lambda_v: Optional[float] = typer.Option(None, "--lambda-v", help="lambda_v (default: from the divisor)."),
    lambda_v_divisor: float = typer.Option(20.0, "--lambda-v-divisor", help="lambda_v = lambda_min(W)/(divisor lambda_max(P))."),
    vo_max: float = typer.Option(0.0, "--vo-max", help="Obstacle speed bound V_o,max tested in (11) [m/s]."),
    detection_radius: Optional[float] = typer.Option(None, "--detection-radius", help="Detection radius R [m] for (8)."),
    eta0: Optional[float] = typer.Option(None, "--eta0", help="eta(t0) [rad] for (8)."),
    mode: str = typer.Option("paper", "--mode", help="paper (the paper's reading) or strict (level-set, worst V_r)."),
    design: bool = typer.Option(False, "--design", help="Search d_d, c_d, lambda_v, k for the largest guaranteed V_o."),
    falsify: bool = typer.Option(False, "--falsify", help="Search the level-set boundary for V_dot >= 0 (exact dynamics)."),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object."),
) -> None:
    """Evaluate Lemma 1: P, W, lambda_v, c_d, every condition and the guaranteed obstacle speed."""
    from .certificate import MODES, CertificateInputs
    from .certificate import certify as evaluate

    if mode not in MODES:
        raise LoscaError(f"--mode must be 'paper' or 'strict' (got {mode!r})")
    inputs = CertificateInputs(
        k=k, vr=vr, vr_min=vr_min, vr_max=vr_max, dd=dd, dsf=dsf, btr=btr, cd=cd, lambda_v=lambda_v,
        lambda_v_divisor=lambda_v_divisor, obstacle_speed=vo_max, detection_radius=detection_radius, eta0=eta0,
    )  # fmt: skip
    if design:
        _certify_design(inputs, mode, as_json)
        return
    if falsify:
        _certify_falsify(inputs, mode, as_json)
        return
    both = {m: evaluate(inputs, m) for m in MODES}
    cert = both[mode]
    if as_json:
        out = cert.to_dict()
        out["side_by_side"] = {m: _headline(c) for m, c in both.items()}
        _print_json(out)
        return
    table = Table("quantity", "paper", "strict", title="Lemma 1, both readings")
    for key, label in _HEADLINE:
        values = [_headline(both[m])[key] for m in MODES]
        table.add_row(label, *[f"{v:.6g}" if isinstance(v, float) else str(v) for v in values])
    console.print(table)
    console.print(f"P = {cert.P}   eig(P) = {[round(e, 6) for e in cert.eig_P]}   ({mode} mode, W at V_r = {cert.worst_vr:g})")
    console.print(f"W = {[[round(v, 6) for v in row] for row in cert.W]}   eig(W) = {[round(e, 6) for e in cert.eig_W]}")
    conditions = Table("condition", "statement", "holds", "margin", title=f"conditions ({mode} mode)")
    for c in cert.conditions.values():
        conditions.add_row(c.name, c.statement, "holds" if c.holds else "FAILS", f"{c.margin:.6g}")
    console.print(conditions)
    if not cert.holds:
        console.print(f"Lemma 1 ({mode}) does NOT apply: a condition fails.")
    elif "(8)" in cert.conditions:
        console.print(f"Lemma 1 ({mode}) applies: d(t) >= d_sf is guaranteed.")
    else:
        console.print(f"Lemma 1 ({mode}) applies if the initial state satisfies (8): give --detection-radius and --eta0 to check it.")


_HEADLINE = (
    ("lambda_v", "lambda_v"),
    ("c_d", "c_d"),
    ("c_d_max", "c_d,max from (16)"),
    ("k_min", "gain lower bound k_min"),
    ("worst_vr", "V_r at which W is taken [m/s]"),
    ("obstacle_speed_max", "largest V_o,max from (11) [m/s]"),
    ("guaranteed_distance", "guaranteed distance [m]"),
    ("min_detection_radius", "smallest detection radius for eta0 [m]"),
    ("holds", "every condition holds"),
)


def _headline(cert) -> dict:
    return {
        "lambda_v": cert.lambda_v, "c_d": cert.c_d, "c_d_max": cert.c_d_max, "k_min": cert.k_min,
        "worst_vr": cert.worst_vr, "obstacle_speed_max": cert.obstacle_speed_max,
        "guaranteed_distance": cert.guaranteed_distance,
        "min_detection_radius": cert.min_detection_radius if cert.min_detection_radius is not None else "n/a",
        "holds": cert.holds,
    }  # fmt: skip


@app.command()
def reproduce(
    out: Path = typer.Option(Path("losca-out/reproduce"), help="Output folder."),
    horizon_cap: Optional[float] = typer.Option(None, help="Cap both scenarios' horizon [s] (smoke runs).", hidden=True),
) -> None:
    """Reproduce the paper: both scenarios, Figs. 3-10, summary.json and the claims table."""
    from .reproduce import reproduce as run_all

    if horizon_cap is not None and not horizon_cap > 0:
        raise LoscaError(f"--horizon-cap must be > 0 (got {horizon_cap:g})")
    start = time.perf_counter()
    result = run_all(out, horizon_cap=horizon_cap)
    table = Table("scenario", "V_o [m/s]", "min d with [m]", "min d without [m]", title="Minimum distances")
    for case in result.summary()["cases"]:
        speed = "attacker" if case["obstacle_speed"] is None else f"{case['obstacle_speed']:g}"
        table.add_row(case["scenario"], speed, f"{case['min_distance']:.1f}", f"{case['min_distance_without_avoidance']:.1f}")
    console.print(table)
    claims = Table("#", "source", "claim", "measured", "verdict", title="Claims table", show_lines=True)
    for i, c in enumerate(result.claims, 1):
        style = "red" if c.verdict.startswith("fails") else None
        claims.add_row(str(i), c.source, c.statement, c.measured, c.verdict, style=style)
    console.print(claims)
    console.print(f"wrote {len(result.files)} files to {out} in {time.perf_counter() - start:.1f} s")


@app.command()
def campaign(
    spec: str = typer.Argument(..., help="Built-in campaign id or path to a campaign TOML file."),
    n: int = typer.Option(10_000, "--n", help="Paired encounters (each flown with and without avoidance)."),
    seed: int = typer.Option(0, "--seed", help="Seed of the campaign's SeedSequence."),
    workers: Optional[int] = typer.Option(None, "--workers", help="Threads (local) or Dask worker processes (--dask local)."),
    dask: Optional[str] = typer.Option(None, "--dask", help="'local' for a Dask LocalCluster, or a scheduler address."),
    out: Optional[Path] = typer.Option(None, help="Output folder (default ./losca-out/campaign-<id>-<seed>)."),
    resume: bool = typer.Option(False, "--resume", help="Continue the campaign in --out, keeping its valid shards."),
    as_json: bool = typer.Option(False, "--json", help="Print summary.json."),
) -> None:
    """Risk ratio of the LOS-only law over many paired encounters, in resumable Parquet shards."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    from .campaign import plan_campaign, report_markdown, run_campaign, write_report
    from .encounters import load_campaign_spec

    plan = plan_campaign(load_campaign_spec(spec), n, seed)
    folder = out or Path("losca-out") / f"campaign-{plan.spec.id}-{seed}"
    start = time.perf_counter()
    progress_bar = None
    if console.is_terminal and not as_json:
        progress_bar = Progress(
            TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
            TextColumn("{task.fields[rate]:.0f} enc/s"), TimeRemainingColumn(), console=console,
        )  # fmt: skip
        task = progress_bar.add_task(plan.spec.id, total=plan.n, rate=0.0)
        progress_bar.start()

    def report(done: int, total: int) -> None:
        if progress_bar is not None:
            elapsed = max(time.perf_counter() - start, 1e-9)
            progress_bar.update(task, completed=done, rate=done / elapsed)

    try:
        result = run_campaign(plan, folder, workers=workers, dask=dask, resume=resume, progress=report)
    finally:
        if progress_bar is not None:
            progress_bar.stop()
    files = write_report(result)
    wall = time.perf_counter() - start
    if as_json:
        _print_json(result.summary)
        return
    typer.echo(report_markdown(result.summary))
    console.print(
        f"{result.computed_shards} shards computed, {result.reused_shards} reused, {result.recomputed_shards} recomputed"
        f" (invalid); {wall:.1f} s. Wrote {', '.join(str(f) for f in files)}"
    )


@app.command()
def bench(as_json: bool = typer.Option(False, "--json", help="Print one JSON object.")) -> None:
    """Engine throughput on straight-line-v1: batch (1 core, all cores), single run, solve_ivp; peak memory."""
    from .bench import run_bench

    figures = run_bench()
    if as_json:
        _print_json(figures)
        return
    table = Table("figure", "value", title=f"losca bench ({figures['spec']}, {figures['threads']} threads)")
    for key, value in figures.items():
        if key not in ("spec", "threads"):
            table.add_row(key, f"{value:.4g}" if isinstance(value, float) else str(value))
    console.print(table)


def main() -> None:
    """Console entry point: run the app, turning losca errors into one line and exit code 2."""
    try:
        app()
    except LoscaError as exc:
        typer.echo(f"error: {exc}", err=True)
        sys.exit(2)
