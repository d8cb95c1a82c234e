"""Figures equivalent to Figs. 3-10 of the paper. Matplotlib (Agg) only; nothing here computes physics."""

from __future__ import annotations

import functools
import gc
from pathlib import Path

import numpy as np

from ..extras import require
from ..flight.sim import SimulationResult
from ..jsonio import whole_file

require("matplotlib", "figures").use("Agg")
plt = require("matplotlib.pyplot", "figures")

UAV_COLOUR, OBSTACLE_COLOUR, TARGET_COLOUR, SWITCH_COLOUR = "tab:blue", "tab:red", "0.35", "tab:green"


def _at(result: SimulationResult, t: float) -> int:
    return int(np.argmin(np.abs(result.data["t"] - t)))


def _panel_title(result: SimulationResult) -> str:
    speed = result.obstacle_speed or 0.0
    return "static obstacle" if speed == 0.0 else f"$V_o$ = {speed:g} m/s"


def _shade(ax, result: SimulationResult) -> None:
    for k, (start, end) in enumerate(result.avoidance_intervals):
        ax.axvspan(start, end, color=SWITCH_COLOUR, alpha=0.12, lw=0, label="avoidance on" if k == 0 else None)


def _grid(n: int, title: str):
    fig, axes = plt.subplots(2, (n + 1) // 2, figsize=(11, 8.5), squeeze=False)
    fig.suptitle(title)
    return fig, axes.ravel()


MARGINS = {"left": 0.95, "right": 0.3, "bottom": 0.62, "top": 0.4, "suptitle": 0.3}
"""Figure margins [in]: room for tick labels and an axis label on the left and below, a title above (and a
figure title above that). Fixed margins instead of ``tight_layout``, which lays out every tick label once more
before the figure is drawn: 27-37 % of the time ``reproduce`` spent on its eight figures."""


def _collector_paused(draw):
    """``draw`` with Python's cyclic garbage collector paused (and restored as it was). A figure allocates
    a few hundred thousand small objects, and every full collection on the way walks each live object,
    numba's and the simulations' included: ``reproduce``'s eight figures took 1.55-1.66 s paused against
    2.07-2.86 s, four alternating rounds in one process (docs/performance.md, "Figures with the
    collector paused"). A closed figure's cycles go at the next collection."""

    @functools.wraps(draw)
    def paused(*args, **kwargs):
        enabled = gc.isenabled()
        gc.disable()
        try:
            return draw(*args, **kwargs)
        finally:
            if enabled:
                gc.enable()

    return paused


def _save(fig, path: Path, *, right: float = MARGINS["right"], wspace: float = 0.25, hspace: float = 0.3) -> Path:
    """Lay out ``fig`` with :data:`MARGINS` (``right`` [in] wider for a twin axis; ``wspace`` and ``hspace``
    as fractions of an axes' size between panels), save it at 110 dpi and close it."""
    width, height = fig.get_size_inches()
    top = MARGINS["top"] + (MARGINS["suptitle"] if fig.get_suptitle() else 0.0)
    fig.subplots_adjust(
        left=MARGINS["left"] / width, right=1.0 - right / width, bottom=MARGINS["bottom"] / height, top=1.0 - top / height,
        wspace=wspace, hspace=hspace,
    )  # fmt: skip
    try:
        with whole_file(path) as tmp:
            fig.savefig(tmp, dpi=110)
    finally:
        plt.close(fig)
    return path


@_collector_paused
def scenario1_paths(pairs, marks, path: Path) -> Path:
    """Fig. 3: paths; filled circles at the ``marks`` times (labelled on both vehicles); white circle: the
    unavoided UAV at the last mark."""
    fig, axes = _grid(len(pairs), "Scenario 1: UAV (blue) and obstacle (red) paths")
    for ax, (avoided, unavoided) in zip(axes, pairs):
        d = avoided.data
        ax.plot(d["x_r"], d["y_r"], color=UAV_COLOUR, lw=1.5, label="UAV")
        ax.plot(d["x_o"], d["y_o"], color=OBSTACLE_COLOUR, lw=1.5, label="obstacle")
        ax.plot(unavoided.data["x_r"], unavoided.data["y_r"], color=UAV_COLOUR, lw=0.8, ls="--", label="UAV, no avoidance")
        for t in marks:
            i = _at(avoided, t)
            ax.plot(d["x_r"][i], d["y_r"][i], "o", color=UAV_COLOUR, ms=6)
            ax.plot(d["x_o"][i], d["y_o"][i], "o", color=OBSTACLE_COLOUR, ms=6)
            ax.annotate(f"{t:g} s", (d["x_r"][i], d["y_r"][i]), fontsize=7, xytext=(4, -10), textcoords="offset points")
            ax.annotate(f"{t:g} s", (d["x_o"][i], d["y_o"][i]), fontsize=7, color=OBSTACLE_COLOUR, xytext=(4, 4), textcoords="offset points")
        j = _at(unavoided, marks[-1])
        ax.plot(unavoided.data["x_r"][j], unavoided.data["y_r"][j], "o", mfc="white", mec="k", ms=7, label=f"UAV without avoidance at {marks[-1]:g} s")
        ax.plot([], [], "o", color="0.5", ms=6, label="positions at " + ", ".join(f"{t:g}" for t in marks) + " s")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(_panel_title(avoided))
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
    axes[0].legend(fontsize=7)
    return _save(fig, path)


@_collector_paused
def scenario1_rates(results, path: Path) -> Path:
    """Fig. 4: omega_r (blue) and omega_ca (red)."""
    fig, axes = _grid(len(results), "Scenario 1: angular rate $\\omega_r$ and avoidance input $\\omega_{ca}$")
    for ax, r in zip(axes, results):
        ax.plot(r.data["t"], r.data["omega_r"], color=UAV_COLOUR, label="$\\omega_r$")
        ax.plot(r.data["t"], r.data["omega_ca"], color=OBSTACLE_COLOUR, lw=0.9, label="$\\omega_{ca}$")
        ax.set_title(_panel_title(r))
        ax.set_xlabel("t [s]")
        ax.set_ylabel("[rad/s]")
    axes[0].legend(fontsize=8)
    return _save(fig, path)


@_collector_paused
def scenario1_eta(results, path: Path) -> Path:
    """Fig. 5: eta (dashed, left axis) and the avoidance switch (its own axis, right)."""
    fig, axes = _grid(len(results), "Scenario 1: $\\eta$ (dashed, left axis) and avoidance switch (red, right axis)")
    for ax, r in zip(axes, results):
        ax.plot(r.data["t"], r.data["eta"], color=UAV_COLOUR, ls="--", label="$\\eta$")
        ax.set_ylabel("$\\eta$ [rad]")
        switch = ax.twinx()
        switch.step(r.data["t"], r.data["switch"], color=OBSTACLE_COLOUR, where="post", label="switch")
        switch.set_ylim(-0.1, 1.1)
        switch.set_yticks([0, 1], ["off", "on"])
        switch.set_ylabel("avoidance switch")
        ax.set_title(_panel_title(r))
        ax.set_xlabel("t [s]")
    return _save(fig, path, right=0.75, wspace=0.4)


@_collector_paused
def scenario1_distance(pairs, safety_distance: float, path: Path) -> Path:
    """Fig. 6: d(t) with avoidance (solid), without (dashed), d_sf (red), avoidance intervals shaded."""
    fig, axes = _grid(len(pairs), "Scenario 1: distance UAV-obstacle")
    for ax, (avoided, unavoided) in zip(axes, pairs):
        _shade(ax, avoided)
        ax.plot(avoided.data["t"], avoided.data["d"], color=UAV_COLOUR, label="with avoidance")
        ax.plot(unavoided.data["t"], unavoided.data["d"], color=UAV_COLOUR, ls="--", lw=0.9, label="without")
        ax.axhline(safety_distance, color=OBSTACLE_COLOUR, lw=1, label="$d_{sf}$")
        ax.set_yscale("log")
        ax.set_title(f"{_panel_title(avoided)}: min {avoided.min_distance:.1f} m")
        ax.set_xlabel("t [s]")
        ax.set_ylabel("d [m]")
    axes[0].legend(fontsize=8)
    return _save(fig, path)


@_collector_paused
def scenario2_paths(result: SimulationResult, marks, path: Path) -> Path:
    """Fig. 7: UAV (solid), virtual target (dashed), attacker (red)."""
    d = result.data
    fig, ax = plt.subplots(figsize=(7, 7))
    ax.plot(d["x_r"], d["y_r"], color=UAV_COLOUR, label="UAV")
    ax.plot(d["x_vt"], d["y_vt"], color=TARGET_COLOUR, ls="--", label="virtual target")
    ax.plot(d["x_o"], d["y_o"], color=OBSTACLE_COLOUR, label="attacker")
    for t in marks:
        i = _at(result, t)
        ax.plot(d["x_r"][i], d["y_r"][i], "o", color=UAV_COLOUR)
        ax.plot(d["x_vt"][i], d["y_vt"][i], "o", mfc="white", mec="k")
        ax.plot(d["x_o"][i], d["y_o"][i], "o", color=OBSTACLE_COLOUR)
        for key_x, key_y, colour in (("x_r", "y_r", UAV_COLOUR), ("x_o", "y_o", OBSTACLE_COLOUR), ("x_vt", "y_vt", TARGET_COLOUR)):
            ax.annotate(f"{t:g} s", (d[key_x][i], d[key_y][i]), fontsize=7, color=colour, xytext=(4, -10), textcoords="offset points")
    ax.plot([], [], "o", color="0.5", label="positions at " + ", ".join(f"{t:g}" for t in marks) + " s")
    ax.plot([], [], "o", mfc="white", mec="k", label="virtual target at those times")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("Scenario 2: paths")
    ax.legend(fontsize=8)
    return _save(fig, path)


@_collector_paused
def scenario2_rates(result: SimulationResult, target_rate: float, path: Path) -> Path:
    """Fig. 8: UAV angular rate against the virtual target's."""
    d = result.data
    fig, ax = plt.subplots(figsize=(8, 4))
    _shade(ax, result)
    ax.plot(d["t"], d["omega_r"], color=UAV_COLOUR, label="$\\omega_r$")
    ax.plot(d["t"], d["omega_ca"], color=OBSTACLE_COLOUR, lw=0.8, label="$\\omega_{ca}$")
    ax.axhline(target_rate, color=TARGET_COLOUR, ls="--", label="$\\omega_{vt}$")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("[rad/s]")
    ax.set_title("Scenario 2: angular rates")
    ax.legend(fontsize=8)
    return _save(fig, path)


@_collector_paused
def scenario2_speeds(result: SimulationResult, target_speed: float, path: Path) -> Path:
    """Fig. 9: UAV speed against the virtual target's."""
    d = result.data
    fig, ax = plt.subplots(figsize=(8, 4))
    _shade(ax, result)
    ax.plot(d["t"], d["v_r"], color=UAV_COLOUR, label="$V_r$")
    ax.axhline(target_speed, color=TARGET_COLOUR, ls="--", label="$V_{vt}$")
    ax.plot(d["t"], d["v_o"], color=OBSTACLE_COLOUR, lw=0.8, label="$V_o$ (attacker)")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("[m/s]")
    ax.set_title("Scenario 2: speeds")
    ax.legend(fontsize=8)
    return _save(fig, path)


@_collector_paused
def scenario2_distances(result: SimulationResult, unavoided: SimulationResult, path: Path) -> Path:
    """Fig. 10: UAV-attacker (solid) and target-attacker (dashed) distances, avoidance shaded."""
    d = result.data
    fig, ax = plt.subplots(figsize=(8, 4))
    _shade(ax, result)
    ax.plot(d["t"], d["d"], color=UAV_COLOUR, label="UAV-attacker")
    ax.plot(d["t"], np.hypot(d["x_vt"] - d["x_o"], d["y_vt"] - d["y_o"]), color=TARGET_COLOUR, ls="--", label="target-attacker")
    ax.plot(unavoided.data["t"], unavoided.data["d"], color=UAV_COLOUR, lw=0.7, ls=":", label="UAV-attacker, no avoidance")
    ax.axhline(result.safety_distance, color=OBSTACLE_COLOUR, lw=1, label="$d_{sf}$")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("d [m]")
    ax.set_title(f"Scenario 2: distances (min UAV-attacker {result.min_distance:.1f} m)")
    ax.legend(fontsize=8)
    return _save(fig, path)


@_collector_paused
def campaign_risk_by_speed(summary: dict, path: Path) -> Path:
    """Risk ratio (with its bootstrap interval) in each obstacle-speed bin."""
    rows = summary["by_obstacle_speed"]
    mid = np.array([(r["low"] + r["high"]) / 2 for r in rows])
    rr = np.array([r["risk_ratio"] if r["risk_ratio"] is not None else np.nan for r in rows], dtype=float)
    lo = np.array([r["risk_ratio_ci"][0] if r["risk_ratio_ci"][0] is not None else np.nan for r in rows], dtype=float)
    hi = np.array([r["risk_ratio_ci"][1] if r["risk_ratio_ci"][1] is not None else np.nan for r in rows], dtype=float)
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.errorbar(mid, rr, yerr=[np.abs(rr - lo), np.abs(hi - rr)], fmt="o-", color=UAV_COLOUR, capsize=3)
    ax.set_xlabel("obstacle speed [m/s]")
    ax.set_ylabel("risk ratio")
    ax.set_title(f"{summary['spec']}: risk ratio by obstacle speed (95% bootstrap CI)")
    ax.grid(alpha=0.3)
    return _save(fig, path)


def _nmac_line(summary: dict) -> tuple[float, str]:
    if "nmac_volume" in summary:
        return summary["nmac_volume"]["horizontal"], "NMAC horizontal size (and < 100 ft vertically)"
    return summary["nmac_distance"], "NMAC distance"


@_collector_paused
def campaign_min_distance_cdf(summary: dict, path: Path) -> Path:
    """Weighted CDF of the minimum (horizontal) distance, with and without avoidance, against the NMAC distance."""
    hist = summary["min_distance_histogram"]
    upper = np.append(np.array(hist["edges"][1:]), hist["edges"][-1] * 10)
    fig, ax = plt.subplots(figsize=(7, 4))
    for arm, style in (("with", "-"), ("without", "--")):
        counts = np.array(hist[arm])
        ax.step(upper, np.cumsum(counts) / counts.sum(), style, where="post", color=UAV_COLOUR, label=f"{arm} avoidance")
    nmac, label = _nmac_line(summary)
    ax.axvline(nmac, color=OBSTACLE_COLOUR, lw=1, label=label)
    ax.set_xscale("log")
    ax.set_xlim(0.1, 1e4)
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel("minimum distance [m]")
    ax.set_ylabel("fraction of encounters")
    ax.set_title(f"{summary['spec']}: minimum-distance CDF")
    if summary.get("p_nmac_without") == 1.0:
        ax.text(
            0.02, 0.9, "without avoidance every encounter is an NMAC\n(collision courses): its CDF is 1 from the smallest distance",
            transform=ax.transAxes, fontsize=7, va="top",
        )  # fmt: skip
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return _save(fig, path)


@_collector_paused
def envelope_figure(envelope, path: Path) -> Path:
    """The four regions over detection radius x obstacle speed, with the empirical worst minimum distance."""
    from matplotlib.colors import ListedColormap

    fig, axes = plt.subplots(2, 2, figsize=(11, 8.5), sharex=True, sharey=True)
    titles = {
        "paper": "Lemma 1, paper reading",
        "strict": "Lemma 1, strict (level set, worst V_r)",
        "numerical": "numerical Lyapunov (strict set, falsified V_o bound)",
        "empirical": "simulation: worst heading keeps d >= d_sf",
    }
    cmap = ListedColormap(["#f2d0d0", "#cfe8cf"])
    for ax, (name, title) in zip(axes.ravel(), titles.items()):
        ax.pcolormesh(envelope.radii, envelope.speeds, envelope.regions[name].T.astype(float), cmap=cmap, vmin=0, vmax=1, shading="nearest")
        ax.set_title(title, fontsize=10)
        ax.set_xscale("log")
        ax.set_yscale("symlog", linthresh=1.0)
    levels = [envelope.safety_distance, 200.0, 1000.0]
    cs = axes[1, 1].contour(envelope.radii, envelope.speeds, envelope.worst_min_distance.T, levels=levels, colors="k", linewidths=0.8)
    axes[1, 1].clabel(cs, fmt="%g m", fontsize=7)
    for ax in axes[1]:
        ax.set_xlabel("detection radius R [m]")
    for ax in axes[:, 0]:
        ax.set_ylabel("obstacle speed V_o [m/s]")
    fig.suptitle(f"Safety envelope (green: guaranteed / safe), eta(t0) = {envelope.eta0:g} rad for the certificates")
    return _save(fig, path, wspace=0.06, hspace=0.14)


@_collector_paused
def compare_pareto(results, title: str, path: Path) -> Path:
    """Risk ratio against mean maximum deviation, one point per law (full-info hollow)."""
    fig, ax = plt.subplots(figsize=(7, 5))
    for r in results:
        s = r.summary
        rr = s["risk_ratio"]
        if rr is None or not np.isfinite(rr):
            continue
        lo, hi = s["risk_ratio_ci"]
        y = max(rr, 1e-5)
        ax.errorbar(
            s["max_deviation_mean"], y, yerr=[[max(y - max(lo, 1e-5), 0)], [max(hi - y, 0)]], fmt="o",
            mfc="white" if r.full_info else UAV_COLOUR, mec=UAV_COLOUR, color=UAV_COLOUR, capsize=3,
        )  # fmt: skip
        ax.annotate(r.law + (" (full-info)" if r.full_info else ""), (s["max_deviation_mean"], y), fontsize=7, xytext=(4, 3), textcoords="offset points")
    ax.set_yscale("log")
    ax.set_xlabel("mean maximum cross-track deviation [m]")
    ax.set_ylabel("risk ratio (zero drawn at 1e-5)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    return _save(fig, path)


@_collector_paused
def sixdof_overlay(kinematic, sixdof, safety_distance: float, path: Path) -> Path:
    """6-DOF against kinematic: paths, distance, bank angle, achieved against commanded turn rate."""
    fig, axes = plt.subplots(2, 2, figsize=(11, 8.5))
    k, s = kinematic.data, sixdof.data
    ax = axes[0, 0]
    ax.plot(k["x_r"], k["y_r"], color=UAV_COLOUR, ls="--", label="UAV, kinematic")
    ax.plot(s["x_r"], s["y_r"], color=UAV_COLOUR, label="UAV, 6-DOF")
    ax.plot(s["x_o"], s["y_o"], color=OBSTACLE_COLOUR, label="obstacle")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(fontsize=7)
    ax.set_title("paths")
    ax = axes[0, 1]
    ax.plot(k["t"], k["d"], color=UAV_COLOUR, ls="--", label=f"kinematic (min {kinematic.min_distance:.1f} m)")
    ax.plot(s["t"], s["d"], color=UAV_COLOUR, label=f"6-DOF (min {sixdof.min_distance:.1f} m)")
    ax.axhline(safety_distance, color=OBSTACLE_COLOUR, lw=1, label="$d_{sf}$")
    ax.set_yscale("log")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("d [m]")
    ax.legend(fontsize=7)
    ax.set_title("distance")
    ax = axes[1, 0]
    ax.plot(s["t"], np.degrees(s["bank"]), color=UAV_COLOUR)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("bank angle [deg] (right wing down +)")
    ax.set_title("6-DOF bank angle")
    ax = axes[1, 1]
    ax.plot(s["t"], s["omega_cmd"], color=OBSTACLE_COLOUR, lw=0.9, label="commanded")
    ax.plot(s["t"], s["omega"], color=UAV_COLOUR, label="achieved (6-DOF)")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("turn rate [rad/s]")
    ax.legend(fontsize=7)
    ax.set_title("turn rate")
    return _save(fig, path)
