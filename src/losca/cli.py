"""The ``losca`` command line. Errors print one line, no traceback, and exit with code 2; nothing is
written when a command refuses its input."""

from __future__ import annotations

import gc
import io
import math
import os
import sys
import time
from contextlib import contextmanager
from enum import Enum
from pathlib import Path
from typing import Optional

import typer
from rich.console import Console
from rich.table import Table

from . import defaults as D
from .errors import LoscaError
from .version import __version__

app = typer.Typer(
    help="UAV collision avoidance from the line-of-sight angle alone (Cichella et al., 2017).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)
console = Console(markup=False, highlight=False)


class Format(str, Enum):
    csv = "csv"
    parquet = "parquet"


class Mode(str, Enum):
    paper = "paper"
    strict = "strict"


class Profile(str, Enum):
    ideal = "ideal"
    camera_good = "camera-good"
    camera_poor = "camera-poor"


class Conditioning(str, Enum):
    markov = "markov"
    upstream = "upstream"


class Aircraft(str, Enum):
    J3Cub = "J3Cub"
    c172p = "c172p"
    c172x = "c172x"


_FIGURES = typer.Option(True, "--figures/--no-figures", help="Draw the figures; --no-figures writes the JSON (and tables) only, and needs no [plots] extra.")
"""The option of every command that draws a figure beside its results (``reproduce`` aside: its figures are the result)."""


def _version(value: bool) -> None:
    if value:
        typer.echo(f"losca {__version__}")
        raise typer.Exit()


@app.callback()
def _main(
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True, help="Print the version and exit."),
) -> None:
    """UAV collision avoidance from the line-of-sight angle alone (Cichella et al., 2017)."""


def _print_json(obj) -> None:
    from .jsonio import dumps

    typer.echo(dumps(obj))


def _print_table(table: Table) -> None:
    """Print a table whole: a cell too wide for the console (80 columns where the output is not a
    terminal) folds onto further lines, where rich would cut it short with an ellipsis."""
    for column in table.columns:
        column.overflow = "fold"
    console.print(table)


def _print_mapping(title: str, mapping: dict, skip: tuple[str, ...] = ()) -> None:
    """A two-column table of a flat result mapping (floats to four significant digits)."""
    table = Table("quantity", "value", title=title)
    for key, value in mapping.items():
        if key not in skip:
            table.add_row(key, f"{value:.4g}" if isinstance(value, float) else str(value))
    _print_table(table)


def _output_folder(out: Path, force: bool) -> Path:
    """Check ``out`` before any work, writing nothing: usable (:func:`~losca.jsonio.check_output_folder`),
    and empty or new unless ``--force``."""
    from .jsonio import check_output_folder

    check_output_folder(out)
    if out.exists() and any(out.iterdir()) and not force:
        raise LoscaError(f"--out {out} is not empty; pass --force to write into it, or choose another --out")
    return out


def _written(write, out: Path):
    """Run ``write()``; a file-system failure (a full disk, a race on the folder) is one line, not a
    traceback. Either, or an interrupt (Ctrl-C), takes back what ``write`` put into ``out``: the folder if
    ``write`` made it, otherwise every entry that was not there before (a file replaced under ``--force``
    stays replaced)."""
    before = {entry.name for entry in out.iterdir()} if out.is_dir() else None
    try:
        return write()
    except OSError as exc:
        _take_back(out, before)
        raise LoscaError(_cannot_write(out, exc)) from None
    except KeyboardInterrupt:
        _take_back(out, before)
        raise


def _take_back(out: Path, before: set[str] | None) -> None:
    import shutil

    if before is None:
        shutil.rmtree(out, ignore_errors=True)
        return
    try:
        entries = [entry for entry in out.iterdir() if entry.name not in before]
    except OSError:
        return
    for entry in entries:
        if entry.is_dir() and not entry.is_symlink():
            shutil.rmtree(entry, ignore_errors=True)
        else:
            entry.unlink(missing_ok=True)


def _cannot_write(out: Path, exc: OSError) -> str:
    reason = exc.strerror or str(exc) or type(exc).__name__
    return f"--out {out}: cannot write {exc.filename} ({reason})" if exc.filename else f"--out {out}: cannot write ({reason})"


@contextmanager
def _progress(description: str, total: int, quiet: bool):
    """A progress bar with rate and ETA on a terminal (nothing otherwise); yields ``advance(done)``."""
    if quiet or not console.is_terminal or total <= 0:
        yield lambda done: None
        return
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    start = time.perf_counter()
    bar = Progress(
        TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TextColumn("{task.fields[rate]:.3g}/s"),
        TimeElapsedColumn(), TimeRemainingColumn(), console=console, transient=True,
    )  # fmt: skip
    task = bar.add_task(description, total=total, rate=0.0)
    bar.start()
    try:
        yield lambda done: bar.update(task, completed=done, rate=done / max(time.perf_counter() - start, 1e-9))
    finally:
        bar.stop()


def _law_and_sensor(law: Optional[str], sensor: Optional[Profile]):
    from .flight.laws import parse_law
    from .flight.sensors import sensor_profile

    return (parse_law(law) if law is not None else None), (sensor_profile(sensor.value) if sensor is not None else None)


@app.command()
def scenarios(as_json: bool = typer.Option(False, "--json", help="Print id -> title as JSON.")) -> None:
    """List the built-in scenarios and campaign specs."""
    from .evaluation.encounters import builtin_campaign_ids, load_campaign_spec
    from .scenarios import builtin_ids, load_scenario

    found = {sid: load_scenario(sid).title for sid in builtin_ids()}
    specs = {cid: load_campaign_spec(cid).title for cid in builtin_campaign_ids()}
    if as_json:
        _print_json({"scenarios": found, "campaigns": specs})
        return
    for title, entries in (("Scenarios (losca run, losca sixdof)", found), ("Campaign specs (losca campaign, losca compare)", specs)):
        table = Table("id", "title", title=title)
        for key, value in entries.items():
            table.add_row(key, value)
        _print_table(table)


@app.command()
def run(
    scenario: str = typer.Argument(..., help="Built-in scenario id or path to a TOML file."),
    obstacle_speed: Optional[float] = typer.Option(None, min=0.0, max=1000.0, help="Override the obstacle speed [m/s]."),
    law: Optional[str] = typer.Option(None, "--law", help="Override the scenario's law: name or name:key=value:... (see `losca laws`)."),
    sensor: Optional[Profile] = typer.Option(None, "--sensor", help="Override the scenario's sensor."),
    no_avoidance: bool = typer.Option(False, "--no-avoidance", help="Fly the nominal task only."),
    out: Optional[Path] = typer.Option(None, help="Output folder (default ./losca-out/<id>)."),
    force: bool = typer.Option(False, "--force", help="Write into a non-empty --out."),
    fmt: Format = typer.Option(Format.csv, "--format", help="Time-series format."),
    fail_on_violation: bool = typer.Option(False, "--fail-on-violation", help="Exit 1 when the run loses d_sf."),
    as_json: bool = typer.Option(False, "--json", help="Print the summary as JSON."),
) -> None:
    """Fly one scenario; write the time series and summary.json."""
    from .flight.sim import simulate
    from .scenarios import load_scenario

    spec = load_scenario(scenario)
    chosen, sensor_spec = _law_and_sensor(law, sensor)
    folder = _output_folder(out or Path("losca-out") / spec.id, force)
    if fmt is Format.parquet:
        from .extras import require

        require("pyarrow", "Parquet time series")
    result = simulate(spec, obstacle_speed=obstacle_speed, avoidance=not no_avoidance, law=chosen, sensor=sensor_spec)
    files = _written(lambda: result.write(folder, fmt.value), folder)
    summary = result.summary()
    if as_json:
        _print_json(summary)
    else:
        table = Table(title=f"{spec.id}" + (" (no avoidance)" if no_avoidance else f" ({result.law}, sensor {result.sensor})"))
        table.add_column("quantity")
        table.add_column("value", justify="right")
        table.add_row("min distance [m]", f"{result.min_distance:.2f}")
        table.add_row("time of min distance [s]", f"{result.time_of_min_distance:.2f}")
        table.add_row("safety distance [m]", f"{result.safety_distance:g}")
        table.add_row("kept", "yes" if summary["safety_distance_kept"] else "NO")
        table.add_row("avoidance intervals [s]", ", ".join(f"[{a:g}, {b:g}]" for a, b in result.avoidance_intervals) or "none")
        _print_table(table)
        console.print("wrote " + ", ".join(str(f) for f in files))
    if fail_on_violation and not summary["safety_distance_kept"]:
        raise typer.Exit(1)


@app.command()
def certify(
    k: float = typer.Option(D.GAIN, "--k", min=1e-6, max=100.0, help="Gain k of Eq. (7) [1/s], in [1e-6, 100]."),
    vr: float = typer.Option(D.UAV_SPEED, "--vr", min=0.1, max=1000.0, help="Nominal UAV speed V_r [m/s]."),
    vr_min: float = typer.Option(D.UAV_SPEED_MIN, "--vr-min", min=0.1, max=1000.0, help="V_r,min [m/s]."),
    vr_max: float = typer.Option(D.UAV_SPEED_MAX, "--vr-max", min=0.1, max=1000.0, help="V_r,max [m/s]."),
    dd: float = typer.Option(D.DD, "--dd", min=0.01, max=1e6, help="d_d of Lemma 1 [m]."),
    dsf: float = typer.Option(D.SAFETY_DISTANCE, "--dsf", min=0.01, max=1e6, help="Safety distance d_sf [m]."),
    btr: float = typer.Option(0.0, "--btr", min=0.0, max=10.0, help="Tracking turn-rate bound b_tr [rad/s]."),
    cd: Optional[float] = typer.Option(None, "--cd", min=1e-9, max=10.0, help="c_d (default: the largest (16) allows)."),
    lambda_v: Optional[float] = typer.Option(None, "--lambda-v", min=1e-12, max=1e3, help="lambda_v [1/s] (default: from the divisor)."),
    lambda_v_divisor: float = typer.Option(20.0, "--lambda-v-divisor", min=2.0, max=1e6, help="lambda_v = lambda_min(W)/(divisor lambda_max(P)), divisor in [2, 1e6]."),
    vo_max: float = typer.Option(0.0, "--vo-max", min=0.0, max=1000.0, help="Obstacle speed bound V_o,max tested in (11) [m/s]."),
    detection_radius: Optional[float] = typer.Option(None, "--detection-radius", min=0.01, max=1e6, help="Detection radius R [m] for (8)."),
    eta0: Optional[float] = typer.Option(None, "--eta0", min=-3.1416, max=3.1416, help="eta(t0) [rad] for (8)."),
    mode: Mode = typer.Option(Mode.paper, "--mode", help="paper (the paper's reading) or strict (level set, worst V_r)."),
    design: bool = typer.Option(False, "--design", help="Search d_d, c_d, lambda_v, k for the largest guaranteed V_o."),
    falsify: bool = typer.Option(False, "--falsify", help="Search the level-set boundary for V_dot >= 0 (exact dynamics)."),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object."),
) -> None:
    """Evaluate Lemma 1: P, W, lambda_v, c_d, every condition and the guaranteed obstacle speed."""
    from .theory.certificate import MODES, CertificateInputs
    from .theory.certificate import certify as evaluate

    mode = mode.value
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
    _print_table(table)
    console.print(f"P = {cert.P}   eig(P) = {[round(e, 6) for e in cert.eig_P]}   ({mode} mode, W at V_r = {cert.worst_vr:g})")
    console.print(f"W = {[[round(v, 6) for v in row] for row in cert.W]}   eig(W) = {[round(e, 6) for e in cert.eig_W]}")
    conditions = Table("condition", "statement", "holds", "margin", title=f"conditions ({mode} mode)")
    for c in cert.conditions.values():
        conditions.add_row(c.name, c.statement, "holds" if c.holds else "FAILS", f"{c.margin:.6g}")
    _print_table(conditions)
    if not cert.holds:
        console.print(f"Lemma 1 ({mode}) does NOT apply: a condition fails.")
    elif "(8)" in cert.conditions:
        console.print(f"Lemma 1 ({mode}) applies: d(t) >= d_sf is guaranteed.")
    else:
        console.print(f"Lemma 1 ({mode}) applies if the initial state satisfies (8): give --detection-radius and --eta0 to check it.")


def _certify_design(inputs, mode: str, as_json: bool) -> None:
    from .theory.design import design_search

    objective = "radius" if inputs.obstacle_speed > 0 and inputs.detection_radius is None else "speed"
    result = design_search(inputs, mode, objective)
    if as_json:
        _print_json(result.to_dict())
        return
    goal = "smallest detection radius for V_o = %g m/s" % inputs.obstacle_speed if objective == "radius" else "largest guaranteed V_o"
    if result.best is None:
        console.print(f"No design satisfies every condition ({mode} mode, {goal}); {result.evaluated} designs evaluated.")
        return
    unit = "m/s" if objective == "speed" else "m"
    table = Table("k [1/s]", "d_d [m]", "c_d", "lambda_v [1/s]", f"objective [{unit}]", title=f"Design search ({mode} mode): {goal}")
    for d in result.table:
        table.add_row(f"{d.k:.4g}", f"{d.dd:.4g}", f"{d.cd:.4g}", f"{d.lambda_v:.4g}", f"{d.objective:.5g}")
    _print_table(table)
    from .theory.design import DD_RANGE, DETECTION_RADIUS_MAX, GAIN_RANGE

    limit = "" if inputs.detection_radius is not None else f", detection within {DETECTION_RADIUS_MAX:g} m (d_d / c_d)"
    console.print(f"searched k in [{GAIN_RANGE[0]:g}, {GAIN_RANGE[1]:g}] 1/s, d_d in [{DD_RANGE[0]:g}, {DD_RANGE[1]:g}] m{limit}")
    best = result.best
    failing = [c.name for c in best.certificate.conditions.values() if not c.holds and not (objective == "radius" and c.name == "(8)")]
    console.print(
        f"optimum: k = {best.k:.5g}, d_d = {best.dd:.5g} m, c_d = {best.cd:.5g}, lambda_v = {best.lambda_v:.5g}: "
        f"{'largest V_o' if objective == 'speed' else 'smallest R'} = {best.objective:.5g} {unit}"
        f" ({'every condition holds' if not failing else 'FAILS ' + ', '.join(failing)}; {result.evaluated} designs evaluated)"
    )


def _certify_falsify(inputs, mode: str, as_json: bool) -> None:
    from .theory.falsify import falsify

    result = falsify(inputs, mode, claimed_obstacle_speed=inputs.obstacle_speed if inputs.obstacle_speed > 0 else None)
    if as_json:
        _print_json(result.to_dict())
        return
    kind = "ball ||x|| = c_d/d_d" if mode == "paper" else "level set x'Px = lambda_min(P) (c_d/d_d)^2"
    console.print(
        f"{mode} mode: boundary of the {kind}; claimed V_o,max = {result.claimed_obstacle_speed:.5g} m/s; "
        f"largest rate found {result.max_rate:.4g} ({'a counterexample' if result.max_rate >= 0 else 'decreasing everywhere'})"
    )
    if result.counterexamples:
        table = Table("eta [rad]", "d [m]", "psi_o - psi_r [rad]", "V_r [m/s]", "V_o [m/s]", "omega_tr", "rate", title="counterexamples")
        for c in result.counterexamples[:10]:
            table.add_row(*(f"{v:.5g}" for v in (c.eta, c.distance, c.relative_heading, c.uav_speed, c.obstacle_speed, c.tracking_rate, c.rate)))
        _print_table(table)

    def speed(value):
        return "none: not invariant even for a static obstacle" if value is None else f"{value:.4g} m/s"

    console.print(f"numerically largest invariant V_o, V_r in [{inputs.vr_min:g}, {inputs.vr_max:g}]: {speed(result.numerical_obstacle_speed_max)}")
    console.print(f"numerically largest invariant V_o at the nominal V_r = {inputs.vr:g}: {speed(result.numerical_obstacle_speed_max_nominal_vr)}")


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
    force: bool = typer.Option(False, "--force", help="Write into a non-empty --out."),
    horizon_cap: Optional[float] = typer.Option(None, help="Cap both scenarios' horizon [s], 33 s at least (smoke runs).", hidden=True),
    as_json: bool = typer.Option(False, "--json", help="Print summary.json."),
) -> None:
    """Reproduce the paper: both scenarios, Figs. 3-10, summary.json and the claims table."""
    from .extras import require
    from .report.reproduce import CASES
    from .report.reproduce import reproduce as run_all

    require("matplotlib", "figures")
    _output_folder(out, force)
    start = time.perf_counter()
    with _progress("reproduce", CASES, as_json) as advance:
        result = _written(lambda: run_all(out, horizon_cap=horizon_cap, progress=advance), out)
    if as_json:
        _print_json(result.summary())
        return
    table = Table("scenario", "V_o [m/s]", "min d with [m]", "min d without [m]", title="Minimum distances")
    for case in result.summary()["cases"]:
        speed = "attacker" if case["obstacle_speed"] is None else f"{case['obstacle_speed']:g}"
        table.add_row(case["scenario"], speed, f"{case['min_distance']:.1f}", f"{case['min_distance_without_avoidance']:.1f}")
    _print_table(table)
    claims = Table("#", "source", "claim", "measured", "verdict", title="Claims table", show_lines=True)
    for i, c in enumerate(result.claims, 1):
        style = "red" if c.verdict.startswith("fails") else None
        claims.add_row(str(i), c.source, c.statement, c.measured, c.verdict, style=style)
    _print_table(claims)
    console.print(f"wrote {len(result.files)} files to {out} in {time.perf_counter() - start:.1f} s")


@app.command()
def campaign(
    spec: str = typer.Argument(..., help="Built-in campaign id or path to a campaign TOML file."),
    n: int = typer.Option(10_000, "--n", min=1, max=10**9, help="Paired encounters (each flown with and without avoidance)."),
    seed: int = typer.Option(0, "--seed", min=0, max=2**63 - 1, help="Seed of the campaign's SeedSequence."),
    workers: Optional[int] = typer.Option(None, "--workers", min=1, max=1024, help="Threads (local) or Dask worker processes (--dask local)."),
    dask: Optional[str] = typer.Option(None, "--dask", help="'local' for a Dask LocalCluster, or a scheduler address (tcp://host:8786)."),
    out: Optional[Path] = typer.Option(None, help="Output folder (default ./losca-out/campaign-<id>-<seed>)."),
    resume: bool = typer.Option(False, "--resume", help="Continue the campaign in --out, keeping its valid shards."),
    force: bool = typer.Option(False, "--force", help="Start afresh in an --out that holds a campaign or other files."),
    max_risk_ratio: Optional[float] = typer.Option(None, "--max-risk-ratio", min=0.0, help="Risk ratio that --fail-on-violation tests."),
    fail_on_violation: bool = typer.Option(False, "--fail-on-violation", help="Exit 1 when the risk ratio exceeds --max-risk-ratio."),
    figures: bool = _FIGURES,
    as_json: bool = typer.Option(False, "--json", help="Print summary.json."),
) -> None:
    """Risk ratio of a law over many paired encounters, in resumable Parquet shards."""
    from .evaluation.campaign import plan_campaign, report_markdown, run_campaign
    from .evaluation.encounters import load_campaign_spec
    from .extras import require

    if fail_on_violation and max_risk_ratio is None:
        raise LoscaError("--fail-on-violation needs --max-risk-ratio (the risk ratio a campaign may not exceed)")
    plan = plan_campaign(load_campaign_spec(spec), n, seed)
    require("pyarrow", "campaign shards")
    if figures:
        require("matplotlib", "campaign figures", "or pass --no-figures")
    folder = out or Path("losca-out") / f"campaign-{plan.spec.id}-{seed}"
    start = time.perf_counter()
    with _progress(plan.spec.id, plan.n, as_json) as advance:
        try:
            result = run_campaign(plan, folder, workers=workers, dask=dask, resume=resume, force=force, progress=lambda done, total: advance(done))
        except OSError as exc:
            kept = "; the shards written are kept: make room and pass --resume" if (folder / "campaign.json").is_file() else ""
            raise LoscaError(_cannot_write(folder, exc) + kept) from None
        except KeyboardInterrupt:
            raise _Interrupted("the shards written are kept: pass --resume to go on" if (folder / "campaign.json").is_file() else "") from None
    from .report.campaign_report import write_report

    files = _written(lambda: write_report(result, figures), folder)
    wall = time.perf_counter() - start
    if as_json:
        _print_json(result.summary)
    else:
        typer.echo(report_markdown(result.summary))
        console.print(
            f"{result.computed_shards} shards computed, {result.reused_shards} reused, {result.recomputed_shards} recomputed"
            f" (invalid); {wall:.1f} s. Wrote {', '.join(str(f) for f in files)}"
        )
    risk = result.summary["risk_ratio"]
    if fail_on_violation and (risk is None or risk > max_risk_ratio):
        raise typer.Exit(1)


@app.command()
def tracks(
    model: str = typer.Argument(..., help="Bundled MIT LL model (fwse, fwme, rotorcraft, uncor) or a model file's path."),
    n: int = typer.Option(1000, "--n", min=1, max=10**7, help="Tracks."),
    seed: int = typer.Option(0, "--seed", min=0, max=2**63 - 1, help="Seed of the tracks' SeedSequence."),
    duration: int = typer.Option(60, "--duration", min=1, max=3600, help="Track length [s] (samples every second)."),
    conditioning: Conditioning = typer.Option(Conditioning.markov, "--conditioning", help="markov (current bins) or upstream (initial bins, MIT LL since v1.4)."),
    out: Optional[Path] = typer.Option(None, help="Output folder (default ./losca-out/tracks-<model>-<seed>)."),
    force: bool = typer.Option(False, "--force", help="Write into a non-empty --out."),
    as_json: bool = typer.Option(False, "--json", help="Print what was written as JSON."),
) -> None:
    """Sample tracks from an MIT LL encounter model into tracks.parquet (one row per track per second, SI)."""
    from .extras import require
    from .mitll import load_model
    from .mitll.sampling import write_tracks

    require("pyarrow", "track tables")
    parsed = load_model(model)
    folder = _output_folder(out or Path("losca-out") / f"tracks-{Path(model).stem}-{seed}", force)
    with _progress("tracks", n, as_json) as advance:
        meta = _written(lambda: write_tracks(parsed, n, seed, duration, folder, conditioning.value, progress=advance), folder)
    if as_json:
        _print_json(meta)
    else:
        console.print(f"{n} tracks of {duration} s from {parsed.name} ({conditioning.value}); wrote {folder / 'tracks.parquet'}, {folder / 'tracks.json'}")


@app.command()
def wellclear(
    scenario: str = typer.Argument(..., help="DAIDALUS scenario: a .daa/.xyz file, or a bundled example (H1, H1_SUM)."),
    config: str = typer.Option("DO_365B_no_SUM", "--config", help="DAIDALUS configuration: DO_365B_no_SUM, DO_365B_SUM or a .conf path."),
    csv: bool = typer.Option(False, "--csv", help="Print DAIDALUS's alerting CSV (the default output)."),
    as_json: bool = typer.Option(False, "--json", help="Print the same rows as JSON objects."),
    ignore_sum: bool = typer.Option(False, "--ignore-sum", help="Evaluate _SUM detectors without their uncertainty volumes."),
) -> None:
    """DO-365 well clear and alert levels of a DAIDALUS scenario, as DAIDALUS's alerting CSV."""
    from .wellclear import alerting_rows, format_csv, load_configuration, load_scenario, row_dict

    if csv and as_json:
        raise LoscaError("--csv and --json exclude each other: choose one output")
    steps, overrides = load_scenario(scenario)
    if overrides:
        raise LoscaError(f"{scenario}: configuration overrides inside a scenario ({', '.join(sorted(overrides))}) are not read; put them in --config")
    rows = alerting_rows(steps, load_configuration(config), ignore_sum=ignore_sum)
    if as_json:
        _print_json([row_dict(r) for r in rows])
    else:
        typer.echo(format_csv(rows), nl=False)


@app.command()
def bench(as_json: bool = typer.Option(False, "--json", help="Print one JSON object.")) -> None:
    """Engine throughput on straight-line-v1: batch (1 core, all cores), a user law, single run, solve_ivp, a campaign; then the speed goals, met or not."""
    from .bench import run_bench

    with _progress("bench", 1, as_json) as advance:
        figures = run_bench()
        advance(1)
    if as_json:
        _print_json(figures)
        return
    _print_mapping(f"losca bench ({figures['spec']}, {figures['threads']} threads)", figures, ("spec", "threads", "goals"))
    table = Table("goal", "measured", "wanted", "met", title="Speed goals on this machine")
    for goal in figures["goals"]:
        wanted = " and ".join(f"{sign} {bound:g}" for sign, bound in ((">=", goal["low"]), ("<=", goal["high"])) if bound is not None)
        table.add_row(goal["goal"], f"{goal['measured']:.4g}", wanted, {True: "yes", False: "no", None: "n/a"}[goal["met"]])
    _print_table(table)


@app.command()
def envelope(
    eta0: float = typer.Option(D.ETA0, "--eta0", min=-3.1416, max=3.1416, help="eta(t0) [rad] used by the certificates' condition (8)."),
    headings: int = typer.Option(72, "--headings", min=4, max=3600, help="Relative headings per (R, V_o) cell in the simulation."),
    radius: float = typer.Option(D.DETECTION_RADIUS, "--radius", min=1.0, max=1e5, help="Detection radius for the speed-limit summary [m]."),
    law: Optional[str] = typer.Option(None, "--law", help="Law of the empirical region (default: paper): name or name:key=value:..."),
    sensor: Optional[Profile] = typer.Option(None, "--sensor", help="Sensor of the empirical region (default: ideal)."),
    out: Path = typer.Option(Path("losca-out/envelope"), help="Output folder."),
    force: bool = typer.Option(False, "--force", help="Write into a non-empty --out."),
    figures: bool = _FIGURES,
    as_json: bool = typer.Option(False, "--json", help="Print the envelope as JSON."),
) -> None:
    """Safety envelope over detection radius x obstacle speed: paper, strict, numerical, empirical."""
    from .extras import require
    from .jsonio import write_json
    from .theory.certificate import MODES, CertificateInputs, certify
    from .theory.envelope import REGIONS, compute_envelope, empirical_speed_limit
    from .theory.falsify import falsify

    if figures:
        require("matplotlib", "the envelope figure", "or pass --no-figures")
    chosen, sensor_spec = _law_and_sensor(law, sensor)
    _output_folder(out, force)
    with _progress("envelope", 100, as_json) as advance:
        env = compute_envelope(eta0=eta0, headings=headings, law=chosen, sensor=sensor_spec, progress=lambda f: advance(int(80 * f)))
        at_radius = CertificateInputs(eta0=eta0, detection_radius=radius)
        limits = {}
        for m in MODES:
            cert = certify(at_radius, m)
            applies = all(c.holds for name, c in cert.conditions.items() if name != "(11)")
            limits[m] = cert.obstacle_speed_max if applies else None
        falsified = falsify(at_radius, "strict")
        limits["numerical"] = falsified.numerical_obstacle_speed_max if limits["strict"] is not None else None
        limits["numerical_nominal_vr"] = falsified.numerical_obstacle_speed_max_nominal_vr
        limits["empirical"] = empirical_speed_limit(radius, headings=headings, law=chosen, sensor=sensor_spec)
        advance(100)
    data = {**env.to_dict(), "radius": radius, "law": chosen.label if chosen else "paper", "obstacle_speed_limit_at_radius": limits}

    def write():
        out.mkdir(parents=True, exist_ok=True)
        written = [write_json(out / "envelope.json", data)]
        if figures:
            from .report.plots import envelope_figure

            written.append(envelope_figure(env, out / "envelope.png"))
        return written

    files = _written(write, out)
    if as_json:
        _print_json(data)
        return
    table = Table("V_o [m/s]", *[f"{r}: smallest R [m]" for r in REGIONS], title="Safety envelope")
    smallest = {r: env.smallest_radius(r) for r in REGIONS}
    for j, v in enumerate(env.speeds):
        table.add_row(f"{v:g}", *[("-" if smallest[r][j] is None else f"{smallest[r][j]:.0f}") for r in REGIONS])
    _print_table(table)
    for name, value in limits.items():
        console.print(f"largest guaranteed/safe V_o at R = {radius:g} m, {name}: " + ("none" if value is None else f"{value:.4g} m/s"))
    console.print(f"wrote {', '.join(str(f) for f in files)}")


@app.command()
def laws(as_json: bool = typer.Option(False, "--json", help="Print the registry as JSON.")) -> None:
    """List the avoidance laws and their parameters (LOS-only and full-info baselines)."""
    from .flight.laws import get_law, law_names

    registry = {name: get_law(name) for name in law_names()}
    if as_json:
        _print_json({name: info.to_dict() for name, info in registry.items()})
        return
    table = Table("law", "kind", "description", "parameters (default)", title="Avoidance laws", show_lines=True)
    for info in registry.values():
        params = ", ".join(f"{k}={v.default}" + (f" {v.unit}" if v.unit else "") for k, v in info.params.items())
        table.add_row(info.name, "full-info" if info.full_info else "LOS-only", info.description, params or "-")
    _print_table(table)


@app.command()
def compare(
    spec: str = typer.Argument(..., help="Built-in campaign id or path to a campaign TOML file."),
    laws_text: str = typer.Option("paper,biased", "--laws", help="Comma-separated laws (name or name:key=value:...), or 'all'."),
    sensor: Optional[Profile] = typer.Option(None, "--sensor", help="Sensor profile (default: the spec's)."),
    n: int = typer.Option(10_000, "--n", min=1, max=10**8, help="Paired encounters."),
    seed: int = typer.Option(0, "--seed", min=0, max=2**63 - 1, help="Seed of the draws (same as losca campaign)."),
    out: Optional[Path] = typer.Option(None, help="Output folder (default ./losca-out/compare-<id>-<sensor>)."),
    force: bool = typer.Option(False, "--force", help="Write into a non-empty --out."),
    figures: bool = _FIGURES,
    as_json: bool = typer.Option(False, "--json", help="Print law -> summary as JSON."),
) -> None:
    """Fly every law on the same draws: risk ratio with CI, induced NMACs, time in avoidance, deviation."""
    from .evaluation.compare import compare_laws, compare_markdown
    from .evaluation.encounters import load_campaign_spec
    from .extras import require
    from .flight.laws import parse_laws
    from .flight.sensors import sensor_profile
    from .jsonio import write_json, write_text
    from .provenance import platform_record

    if figures:
        require("matplotlib", "the Pareto figure", "or pass --no-figures")
    campaign_spec = load_campaign_spec(spec)
    chosen = parse_laws(laws_text)
    sensor_spec = sensor_profile(sensor.value) if sensor is not None else campaign_spec.avoidance.sensor_spec
    folder = _output_folder(out or Path("losca-out") / f"compare-{campaign_spec.id}-{sensor_spec.name}", force)
    with _progress(f"compare {campaign_spec.id}", n * len(chosen), as_json) as advance:
        results = compare_laws(campaign_spec, chosen, sensor_spec, n, seed, progress=advance)
    data = {r.law: r.summary for r in results}
    text = compare_markdown(campaign_spec, sensor_spec.name, n, seed, results)

    def write():
        folder.mkdir(parents=True, exist_ok=True)
        written = [write_json(folder / "compare.json", {"spec": campaign_spec.id, "sensor": sensor_spec.name, "n": n, "seed": seed, "losca": __version__, "laws": data, "flown_on": platform_record()})]
        written.append(write_text(folder / "compare.md", text + "\n"))
        if figures:
            from .report.plots import compare_pareto

            written.append(compare_pareto(results, f"{campaign_spec.id}, sensor {sensor_spec.name}", folder / "pareto.png"))
        return written

    files = _written(write, folder)
    if as_json:
        _print_json(data)
        return
    typer.echo(text)
    console.print(f"wrote {', '.join(str(f) for f in files)}")


@app.command()
def bound(
    spec: str = typer.Argument(..., help="Built-in campaign id or path to a campaign TOML file."),
    sensor: Optional[Profile] = typer.Option(None, "--sensor", help="Sensor profile that decides the switch-on (default: the spec's)."),
    n: int = typer.Option(10_000, "--n", min=1, max=10**8, help="Paired encounters."),
    seed: int = typer.Option(0, "--seed", min=0, max=2**63 - 1, help="Seed of the draws (same as losca campaign and compare)."),
    laws_text: Optional[str] = typer.Option(None, "--laws", help="Laws to fly on the same draws, printed beside the bound (as compare's --laws)."),
    as_json: bool = typer.Option(False, "--json", help="Print the bound, every manoeuvre and the laws as JSON."),
) -> None:
    """The hindsight bound: the risk ratio of the best open-loop turn per encounter, chosen after the fact (full-info)."""
    from .evaluation.compare import compare_laws
    from .evaluation.encounters import load_campaign_spec
    from .evaluation.hindsight import DURATIONS, SIDES, hindsight_bound
    from .flight.laws import parse_laws
    from .flight.sensors import sensor_profile

    campaign_spec = load_campaign_spec(spec)
    chosen = parse_laws(laws_text) if laws_text else []
    sensor_spec = sensor_profile(sensor.value) if sensor is not None else campaign_spec.avoidance.sensor_spec
    with _progress(f"bound {campaign_spec.id}", n * (len(SIDES) * len(DURATIONS) + len(chosen)), as_json) as advance:
        result = hindsight_bound(campaign_spec, sensor_spec, n, seed, progress=advance)
        done = n * len(SIDES) * len(DURATIONS)
        laws = {r.law: r.summary for r in compare_laws(campaign_spec, chosen, sensor_spec, n, seed, progress=lambda k: advance(done + k))} if chosen else {}
    if as_json:
        _print_json({**result.to_dict(), "laws": laws})
        return
    b = result.bound

    def ratio(s: dict) -> str:
        return f"{s['risk_ratio']:.4g} [{s['risk_ratio_ci'][0]:.4g}, {s['risk_ratio_ci'][1]:.4g}]"

    typer.echo(
        f"hindsight bound on {result.spec} (sensor {result.sensor}, n {n}, seed {seed}; full-info, chosen after the fact): "
        f"risk ratio {ratio(b)}, {b['nmac_with']:.4g} of {b['nmac_without']:.4g} unavoided NMACs left"
    )
    best = min(result.manoeuvres.items(), key=lambda item: item[1]["risk_ratio"])
    typer.echo(f"best single manoeuvre for every encounter: {best[0]}, risk ratio {best[1]['risk_ratio']:.4g}")
    for label, s in laws.items():
        times = f", {s['risk_ratio'] / b['risk_ratio']:.3g} x the bound" if b["risk_ratio"] > 0 else ""
        typer.echo(f"{label} on the same draws: risk ratio {ratio(s)}{times}")


@app.command()
def tune(
    law: str = typer.Argument(..., help="The law to tune (see `losca laws`)."),
    design: list[str] = typer.Option(..., "--design", help="A design spec to tune on (repeat for several); held-out specs are refused."),
    param: list[str] = typer.Option(..., "--param", help="NAME=LOW:HIGH, a box side in the parameter's unit (repeat for several)."),
    held_out: Optional[list[str]] = typer.Option(None, "--held-out", help="A held-out spec to report on, not one of the --design specs (default: near-miss-v1, crossing-v1)."),
    n: int = typer.Option(5000, "--n", min=1, max=10**7, help="Paired encounters per spec."),
    points: int = typer.Option(16, "--points", min=1, max=256, help="Candidate points drawn in the box (plus the law's defaults)."),
    seed: int = typer.Option(0, "--seed", min=0, max=2**63 - 1, help="Seed of the draws and of the candidate points."),
    sensor: Optional[Profile] = typer.Option(None, "--sensor", help="Override every spec's sensor."),
    max_path_ratio: float = typer.Option(1.3, "--max-path-ratio", min=1.0, max=100.0, help="Chosen point: mean extra path at most this x the paper law's."),
    as_json: bool = typer.Option(False, "--json", help="Print every point, the choice and the held-out results as JSON."),
) -> None:
    """Search a law's parameters on design specs (Pareto: risk ratio against extra path); report the choice on held-out specs."""
    from .evaluation.tuning import parse_box
    from .evaluation.tuning import tune as run_tune
    from .flight.sensors import sensor_profile

    box = parse_box(law, param)
    sensor_spec = sensor_profile(sensor.value) if sensor is not None else None
    held = list(held_out) if held_out else ["near-miss-v1", "crossing-v1"]
    with _progress(f"tune {law}", 100, as_json) as advance:
        result = run_tune(law, box, list(design), held, n, points, seed, sensor_spec, max_path_ratio, progress=lambda f: advance(int(100 * f)))
    if as_json:
        _print_json(result.to_dict())
        return
    typer.echo(_tune_markdown(result))


def _tune_markdown(result) -> str:
    def f(v):
        return "n/a" if v is None or v != v else f"{v:.4g}"

    specs = list(result.reference["specs"])
    lines = [
        "## Design specs (" + ", ".join(specs) + ")",
        "",
        "| point | " + " | ".join(f"RR {s}" for s in specs) + " | RR (geometric mean) | mean extra path [m] | Pareto |",
        "|---|" + "---|" * len(specs) + "---|---|---|",
    ]
    for p in [result.reference, *sorted(result.points, key=lambda q: q["risk_ratio"])]:
        mark = "chosen" if p["law"] == result.chosen["law"] else ("yes" if p.get("pareto") else "")
        cells = " | ".join(f(p["specs"][s]["risk_ratio"]) for s in specs)
        lines.append(f"| `{p['law']}` | {cells} | {f(p['risk_ratio'])} | {f(p['extra_path_length_mean'])} | {mark} |")
    lines += ["", "## Held-out specs (never tuned on)", "", "| spec | law | risk ratio [95% CI] | induced NMACs | mean extra path [m] |", "|---|---|---|---|---|"]
    for spec, laws in result.held_out.items():
        for label, s in laws.items():
            ci = s["risk_ratio_ci"]
            lines.append(f"| `{spec}` | `{label}` | {f(s['risk_ratio'])} [{f(ci[0])}, {f(ci[1])}] | {f(s['induced_nmac'])} | {f(s['extra_path_length_mean'])} |")
    if not result.chosen["within_path_limit"]:
        lines += ["", "No Pareto point kept the extra path within the limit; the front's lowest risk ratio is shown."]
    return "\n".join(lines)


@app.command()
def sixdof(
    scenario: str = typer.Argument(..., help="Built-in scenario id or path to a TOML file."),
    aircraft: Aircraft = typer.Option(Aircraft.J3Cub, "--aircraft", help="JSBSim aircraft shipped in the wheel."),
    obstacle_speed: Optional[float] = typer.Option(None, min=0.0, max=1000.0, help="Override the obstacle speed [m/s]."),
    law: Optional[str] = typer.Option(None, "--law", help="Override the scenario's law (LOS-only laws): name or name:key=value:..."),
    sensor: Optional[Profile] = typer.Option(None, "--sensor", help="Override the scenario's sensor."),
    out: Optional[Path] = typer.Option(None, help="Output folder (default ./losca-out/sixdof-<id>)."),
    force: bool = typer.Option(False, "--force", help="Write into a non-empty --out."),
    figures: bool = _FIGURES,
    as_json: bool = typer.Option(False, "--json", help="Print the comparison as JSON."),
) -> None:
    """Fly a scenario in 6-DOF (JSBSim, inner-loop autopilot) and kinematically, side by side."""
    from .extras import require
    from .flight.lowering import lower_scenario
    from .flight.sim import simulate
    from .jsonio import write_json
    from .scenarios import load_scenario
    from .sixdof import fly_sixdof, in_run_figures, steady_turn_error

    require("jsbsim", "6-DOF runs")
    if figures:
        require("matplotlib", "the 6-DOF figure", "or pass --no-figures")
    spec = load_scenario(scenario)
    chosen, sensor_spec = _law_and_sensor(law, sensor)
    folder = _output_folder(out or Path("losca-out") / f"sixdof-{spec.id}", force)
    with _progress("sixdof", 1, as_json) as advance:
        six = fly_sixdof(lower_scenario(spec, obstacle_speed=obstacle_speed, law=chosen, sensor=sensor_spec), aircraft.value)
        advance(1)
    kin = simulate(spec, obstacle_speed=obstacle_speed, law=chosen, sensor=sensor_spec)
    speed = spec.uav.speed if spec.uav.task.kind == "straight" else spec.uav.task.speed
    summary = {
        "scenario": spec.id,
        "aircraft": aircraft.value,
        "law": kin.law,
        "sensor": kin.sensor,
        "obstacle_speed": kin.obstacle_speed,
        "min_distance_sixdof": six.min_distance,
        "time_of_min_distance_sixdof": six.time_of_min_distance,
        "min_distance_kinematic": kin.min_distance,
        "time_of_min_distance_kinematic": kin.time_of_min_distance,
        **in_run_figures(six),
        "max_bank_deg": float(abs(six.data["bank"]).max() * 57.29577951308232),
        "steady_turn_rate_error": steady_turn_error(aircraft.value, speed, 0.1),
    }

    def write():
        folder.mkdir(parents=True, exist_ok=True)
        written = [write_json(folder / "summary.json", summary)]
        if figures:
            from .report.plots import sixdof_overlay

            written.append(sixdof_overlay(kin, six, spec.safety_distance, folder / "sixdof.png"))
        return written

    files = _written(write, folder)
    if as_json:
        _print_json(summary)
        return
    _print_mapping(f"{spec.id}: 6-DOF ({aircraft.value}) against kinematic", summary)
    console.print(f"wrote {', '.join(str(f) for f in files)}")


@app.command("sixdof-loop")
def sixdof_loop(
    k: list[float] = typer.Option([1.1], "--k", min=1e-3, max=100.0, help="Gains of the eta loop to analyse [rad/s] (repeat the flag)."),
    aircraft: Aircraft = typer.Option(Aircraft.J3Cub, "--aircraft", help="JSBSim aircraft shipped in the wheel."),
    speed: float = typer.Option(23.0, "--speed", min=5.0, max=100.0, help="Trimmed airspeed [m/s]."),
    as_json: bool = typer.Option(False, "--json", help="Print the response and the margins as JSON."),
) -> None:
    """Loop analysis: the airframe's measured turn-rate response and the eta loop's margins for each k."""
    import numpy as np

    from .extras import require
    from .sixdof import LOOP_FREQUENCIES, eta_loop_margins, turn_rate_response

    require("jsbsim", "6-DOF runs")
    response = turn_rate_response(LOOP_FREQUENCIES, aircraft.value, speed)
    margins = [eta_loop_margins(gain, LOOP_FREQUENCIES, response) for gain in k]
    result = {
        "aircraft": aircraft.value,
        "speed": speed,
        "frequency": list(LOOP_FREQUENCIES),
        "gain": np.abs(response).tolist(),
        "phase_deg": np.degrees(np.unwrap(np.angle(response))).tolist(),
        "margins": margins,
    }
    if as_json:
        _print_json(result)
        return
    table = Table("w [rad/s]", "|H|", "phase [deg]", title=f"{aircraft.value} at {speed:g} m/s: commanded to achieved turn rate")
    for w, gain, phase in zip(result["frequency"], result["gain"], result["phase_deg"]):
        table.add_row(f"{w:.3g}", f"{gain:.3f}", f"{phase:.1f}")
    _print_table(table)
    table = Table("k [rad/s]", "crossover [rad/s]", "phase margin [deg]", "gain margin", "k for 45 deg", title="eta loop L = k H(s) / s")
    for m in margins:
        table.add_row(*(f"{m[key]:.3g}" for key in ("k", "crossover_frequency", "phase_margin_deg", "gain_margin", "k_max_for_45deg")))
    _print_table(table)


@app.command("sixdof-campaign")
def sixdof_campaign_command(
    spec: str = typer.Argument("straight-line-v1", help="Built-in campaign id or path to a campaign TOML file."),
    n: int = typer.Option(100, "--n", min=1, max=100_000, help="Encounters (the first N of the campaign's first shard)."),
    seed: int = typer.Option(0, "--seed", min=0, max=2**63 - 1, help="Seed of the draws (same as losca campaign)."),
    workers: int = typer.Option(2, "--workers", min=1, max=64, help="Worker processes (each builds its own JSBSim)."),
    aircraft: Aircraft = typer.Option(Aircraft.J3Cub, "--aircraft", help="JSBSim aircraft."),
    out: Optional[Path] = typer.Option(None, help="Output folder (default ./losca-out/sixdof-campaign-<id>-<seed>)."),
    force: bool = typer.Option(False, "--force", help="Write into a non-empty --out."),
    as_json: bool = typer.Option(False, "--json", help="Print the comparison as JSON."),
) -> None:
    """6-DOF against kinematic on the same campaign draws: NMAC rate and minimum-distance shift."""
    from .evaluation.encounters import load_campaign_spec
    from .extras import require
    from .jsonio import write_json
    from .sixdof import sixdof_campaign

    require("jsbsim", "6-DOF runs")
    campaign_spec = load_campaign_spec(spec)
    folder = _output_folder(out or Path("losca-out") / f"sixdof-campaign-{campaign_spec.id}-{seed}", force)
    with _progress("sixdof-campaign", n, as_json) as advance:
        result = sixdof_campaign(campaign_spec, n, seed, workers, aircraft.value, progress=advance)
    def write():
        folder.mkdir(parents=True, exist_ok=True)
        write_json(folder / "summary.json", result)

    _written(write, folder)
    if as_json:
        _print_json(result)
        return
    _print_mapping(
        f"{result['spec']}: 6-DOF ({aircraft.value}) against kinematic, {n} encounters", result, ("min_distance_sixdof", "min_distance_kinematic")
    )
    console.print(f"wrote {folder / 'summary.json'}")


@app.command()
def report(
    folder: Path = typer.Argument(..., help="Output folder of losca reproduce, campaign or compare."),
    out: Optional[Path] = typer.Option(None, help="HTML file (default FOLDER/report.html)."),
    force: bool = typer.Option(False, "--force", help="Overwrite an existing HTML file."),
    as_json: bool = typer.Option(False, "--json", help="Print what was written as JSON."),
) -> None:
    """One self-contained HTML page (interactive plots, tables, parameters, versions) that works offline."""
    from .report.html import write_report

    if not folder.is_dir():
        raise LoscaError(f"{folder} is not a folder; give the --out folder of losca reproduce, campaign or compare")
    target = out or folder / "report.html"
    if target.exists() and not force:
        raise LoscaError(f"--out {target} exists; pass --force to overwrite it, or choose another --out")
    _output_folder(target.parent, True)
    kind = _written(lambda: write_report(folder, target), target.parent)
    if as_json:
        _print_json({"report": str(target), "kind": kind})
        return
    console.print(f"wrote {target} ({kind} report)")


def _usage_message(exc, args: list[str]) -> str:
    """One line naming the option, the constraint and the value of a rejected command-line argument."""
    message = exc.format_message() if hasattr(exc, "format_message") else str(exc)
    message = " ".join(message.replace("Value error, ", "").replace("Input should be", "must be").split())
    param = getattr(exc, "param", None)
    if param is None or not getattr(param, "opts", None):
        return message
    opt = max(param.opts, key=len)
    if message.startswith(("Missing option", "Missing argument")):
        what = opt if param.param_type_name == "option" else opt.upper()
        where = f"`{exc.ctx.command_path} --help`" if getattr(exc, "ctx", None) is not None else "`losca --help`"
        return f"{what} is required (see {where})"
    constraint = message.split(": ", 1)[1] if message.startswith("Invalid value") and ": " in message else message
    value = None
    for i, arg in enumerate(args):
        if arg in param.opts and i + 1 < len(args):
            value = args[i + 1]
        elif arg.startswith(f"{opt}="):
            value = arg.split("=", 1)[1]
    low, high = getattr(param, "min", None), getattr(param, "max", None)
    if value is not None and constraint.startswith(f"{value!r} is not one of "):
        constraint = "must be one of " + constraint.removeprefix(f"{value!r} is not one of ").rstrip(".")
    if value is not None and _is_nan(value) and (low is not None or high is not None):
        constraint = f"must be a finite number {_range_text(low, high)}"
    return f"{opt} {constraint}" + (f" (got {value!r})" if value is not None else "")


def _is_nan(text: str) -> bool:
    try:
        return math.isnan(float(text))
    except ValueError:
        return False


def _range_text(low: float | None, high: float | None) -> str:
    if low is not None and high is not None:
        return f"in [{low:g}, {high:g}]"
    return f">= {low:g}" if low is not None else f"<= {high:g}"


INTERRUPTED = 130
"""The exit code after Ctrl-C (128 + SIGINT, as a shell gives)."""


class _Interrupted(Exception):
    """Ctrl-C, with what the command kept (its message)."""


def _thread_count_problem() -> str | None:
    """What is wrong with ``NUMBA_NUM_THREADS``, which numba reads as it is imported: below 1 its import
    raises, and a value that is not a whole number it replaces by every core, with a warning."""
    text = os.environ.get("NUMBA_NUM_THREADS")
    if text is None:
        return None
    try:
        threads = int(text)
    except ValueError:
        threads = 0
    if threads >= 1:
        return None
    return f"NUMBA_NUM_THREADS must be a whole number >= 1, the threads a batch may fly on (got {text!r}); unset it to fly on every core"


def main(argv: list[str] | None = None) -> int:
    """Console entry point: run the app; a refused input is one line on stderr and exit code 2.

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit code: 0, 1 (``--fail-on-violation``), 2 (refused input) or 130 (interrupted: Ctrl-C).
    """
    args = sys.argv[1:] if argv is None else list(argv)
    problem = _thread_count_problem()
    if problem is not None:
        typer.echo(f"error: {problem}", err=True)
        return 2
    try:
        code = app(args=args or ["--help"], prog_name="losca", standalone_mode=False)
    except typer.Exit as exc:
        return exc.exit_code
    except _Interrupted as exc:
        typer.echo(f"error: interrupted; {exc}" if str(exc) else "error: interrupted", err=True)
        return INTERRUPTED
    except typer.Abort:
        typer.echo("error: interrupted", err=True)
        return INTERRUPTED
    except typer.exceptions.TyperException as exc:
        typer.echo(f"error: {_usage_message(exc, args)}", err=True)
        return 2
    except LoscaError as exc:
        typer.echo(f"error: {exc}", err=True)
        return 2
    except OSError as exc:
        typer.echo(f"error: {exc.filename or 'output'}: {exc.strerror or type(exc).__name__}", err=True)
        return 2
    if code == INTERRUPTED:  # typer's answer to Ctrl-C in a command
        typer.echo("error: interrupted", err=True)
    return code if isinstance(code, int) else 0


def console_script() -> None:
    """The ``losca`` console script and ``python -m losca``: :func:`main`, then exit with its code.

    Before the exit it moves every object the garbage collector tracks into its permanent generation
    (:func:`gc.freeze`), so that the interpreter's teardown frees them by reference count without its
    collections traversing them: once numba had loaded a kernel, the teardown took 0.55-0.67 s of every
    command after its last line, and 0.05-0.07 s so (docs/performance.md, "The interpreter's exit").
    ``atexit`` handlers and the flush of the standard streams run as before. :func:`main` itself, which
    tests and notebooks call, leaves the collector alone.

    Before :func:`main` it has standard output write a character its encoding lacks as a backslash
    escape (as standard error does), so that an ASCII terminal or ``PYTHONIOENCODING=ascii`` gets
    ``\\u2264`` for a user's text where the command would have ended in a UnicodeEncodeError.
    """
    if isinstance(sys.stdout, io.TextIOWrapper):
        sys.stdout.reconfigure(errors="backslashreplace")
    code = main()
    gc.freeze()
    raise SystemExit(code)
