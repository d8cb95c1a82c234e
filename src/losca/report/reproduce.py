"""``losca reproduce``: both paper scenarios, the certificate, Figs. 3-10 and the claims table."""

from __future__ import annotations

import math
import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import defaults as D
from ..errors import check_number
from ..flight.sim import SimulationResult, simulate
from ..jsonio import write_json, write_text
from ..provenance import platform_record
from ..scenarios import load_scenario
from ..scenarios.schema import Scenario
from ..theory.certificate import Certificate, CertificateInputs, certify, quadratic_form
from . import plots

__all__ = ["Claim", "Reproduction", "reproduce", "PAPER_OBSTACLE_SPEEDS"]

PAPER_OBSTACLE_SPEEDS = (0.0, 10.0, 18.0, 23.0)  # Fig. 3a-d [m/s]
PAPER_CERTIFICATE = CertificateInputs(cd=0.3033, eta0=D.ETA0, detection_radius=D.DETECTION_RADIUS)  # Section 4.1
SCENARIO_1, SCENARIO_2 = "paper-scenario-1-v1", "paper-scenario-2-v1"
ETA_NEIGHBOURHOOD = 0.1  # [rad]: our reading of "a neighbourhood of zero"
ETA_WINDOW = 60.0  # [s]: the final window over which |eta| is measured


@dataclass(frozen=True)
class Claim:
    """One statement of the paper, what we measured, and the verdict (holds / fails / holds only if ...)."""

    source: str
    statement: str
    measured: str
    verdict: str


@dataclass(frozen=True)
class Reproduction:
    scenario1: list[tuple[SimulationResult, SimulationResult]]  # (with, without) per obstacle speed
    scenario2: tuple[SimulationResult, SimulationResult]
    certificate: Certificate
    claims: list[Claim]
    files: list[Path]

    def summary(self) -> dict:
        cases = [
            {
                "scenario": w.scenario_id,
                "obstacle_speed": w.obstacle_speed,
                "min_distance": w.min_distance,
                "time_of_min_distance": w.time_of_min_distance,
                "min_distance_without_avoidance": wo.min_distance,
            }
            for w, wo in [*self.scenario1, self.scenario2]
        ]
        return {
            "cases": cases,
            "certificate": self.certificate.to_dict(),
            "claims": [vars(c) for c in self.claims],
            "flown_on": platform_record(),
        }


def _series(cases) -> dict:
    """Each case's distance with and without avoidance once a second [s, m], and d_sf."""
    out = []
    for with_, without in cases:
        t = with_.data["t"]
        step = max(1, int(round(1.0 / (t[1] - t[0])))) if len(t) > 1 else 1
        out.append({
            "scenario": with_.scenario_id, "obstacle_speed": with_.obstacle_speed, "safety_distance": with_.safety_distance,
            "t": t[::step].tolist(), "d": with_.data["d"][::step].tolist(), "d_without": without.data["d"][::step].tolist(),
        })  # fmt: skip
    return {"cases": out}


def _capped(scenario: Scenario, horizon_cap: float | None) -> Scenario:
    if horizon_cap is None or horizon_cap >= scenario.simulation.horizon:
        return scenario
    simulation = scenario.simulation.model_copy(update={"horizon": float(horizon_cap)})
    return scenario.model_copy(update={"simulation": simulation})


def _verdict(ok: bool) -> str:
    return "holds" if ok else "fails"


def _claims(s1, s2, cert: Certificate, scenario1: Scenario, scenario2: Scenario) -> list[Claim]:
    c = cert
    t1 = scenario1.avoidance.switch.t_on
    dsf = scenario1.safety_distance
    claims = [
        Claim("Sec. 4.1", "lambda_v = lambda_min(W)/(20 lambda_max(P)) = 0.0116", f"lambda_v = {c.lambda_v:.6f}", _verdict(round(c.lambda_v, 4) == 0.0116)),
        Claim("Sec. 4.1", "c_d = 0.3033 satisfies (16)", f"(16) allows c_d < {c.c_d_max:.6f}", _verdict(c.conditions["(16)"].holds)),
        Claim("Sec. 4.1", "k = 1.1 satisfies the gain bound of Lemma 1", f"k_min = {c.k_min:.4f}", _verdict(c.conditions["gain"].holds)),
        Claim(
            "Sec. 4.1",
            "Lemma 1 guarantees avoidance only for V_o up to 0.4430 m/s",
            f"(11) allows V_o,max < {c.obstacle_speed_max:.6f} m/s",
            _verdict(round(c.obstacle_speed_max, 4) == 0.4430),
        ),
        Claim(
            "Sec. 4.1",
            "eta(t1) = 0.2 rad and d(t1) = 1155 m satisfy (8)",
            f"||x(t1)|| = {c.x0_norm:.6f} <= c_d/d_d = {c.omega_radius:.6f}",
            _verdict(c.conditions["(8)"].holds),
        ),
        Claim(
            "Lemma 1, (10)",
            f"the guarantee is d(t) >= d_d/c_d = {c.guaranteed_distance:.1f} m >= d_sf",
            f"(10) margin {c.conditions['(10)'].margin:.5f} 1/m",
            _verdict(c.conditions["(10)"].holds),
        ),
    ]
    level = quadratic_form(c.P, c.x0)
    strict_level = float(c.eig_P[0]) * c.omega_radius * c.omega_radius
    claims.append(
        Claim(
            "App. A",
            "V_dot < 0 outside a ball makes the ball Omega_v invariant",
            f"invariance needs a sub-level set of V = x'Px inside the ball: x(t1)'Px(t1) = {level:.3e} vs lambda_min(P) r^2 = {strict_level:.3e}",
            "holds only if Omega_v is read as the level set {x'Px <= lambda_min(P) r^2}"
            + (" (x(t1) lies in it here)" if level <= strict_level else " (x(t1) lies outside it here)"),
        )
    )
    static, _ = s1[0]
    after = static.data["t"] >= t1
    static_min = float(static.data["d"][after].min()) if after.any() else math.nan
    claims.append(
        Claim(
            "Fig. 3a, Lemma 1",
            f"static obstacle: (8) and (11) hold, so d(t) >= d_d/c_d = {c.guaranteed_distance:.1f} m after t1",
            f"min d after t1 = {static_min:.1f} m",
            _verdict(static_min >= c.guaranteed_distance),
        )
    )
    eta_t1 = float(static.data["eta"][np.argmin(np.abs(static.data["t"] - t1))])
    d_t1 = float(static.data["d"][np.argmin(np.abs(static.data["t"] - t1))])
    claims.append(
        Claim(
            "Sec. 4.1 (reconstruction)",
            "the reconstruction meets eta(t1) = 0.2 rad, d(t1) = 1155 m",
            f"eta(t1) = {eta_t1:.4f} rad, d(t1) = {d_t1:.1f} m",
            _verdict(abs(eta_t1 - 0.2) < 1e-6 and abs(d_t1 - 1155.0) < 1e-6) if static.data["t"][-1] >= t1 else "not measured (horizon < t1)",
        )
    )
    for with_, without in s1:
        claims.append(
            Claim(
                "Fig. 3, Fig. 6",
                f"V_o = {with_.obstacle_speed:g} m/s: the distance stays above d_sf = {dsf:g} m",
                f"min d = {with_.min_distance:.1f} m at t = {with_.time_of_min_distance:.1f} s (without avoidance {without.min_distance:.1f} m)",
                _verdict(with_.min_distance >= dsf),
            )
        )
    effort = []
    for with_, _ in s1:
        on = with_.data["switch"] != 0
        effort.append(float(np.abs(with_.data["omega_ca"][on]).sum() * (with_.data["t"][1] - with_.data["t"][0])) if on.any() else 0.0)
    monotone = all(b >= a for a, b in zip(effort, effort[1:]))
    claims.append(
        Claim(
            "Sec. 4.1",
            "the UAV manoeuvres more aggressively for faster obstacles",
            "integral of |omega_ca| dt: " + ", ".join(f"{e:.2f} rad" for e in effort) + " for V_o = " + ", ".join(f"{w.obstacle_speed:g}" for w, _ in s1),
            _verdict(monotone),
        )
    )
    tails = []
    for with_, _ in s1:
        window = with_.data["t"] >= max(t1, with_.data["t"][-1] - ETA_WINDOW)
        tails.append(float(np.abs(with_.data["eta"][window]).max()))
    claims.append(
        Claim(
            "Fig. 5",
            "eta converges to a neighbourhood of zero while avoidance is on",
            f"max |eta| over the final {ETA_WINDOW:g} s: " + ", ".join(f"{v:.3f}" for v in tails) + " rad",
            _verdict(all(v <= ETA_NEIGHBOURHOOD for v in tails)) + f" (neighbourhood read as |eta| <= {ETA_NEIGHBOURHOOD} rad)",
        )
    )
    with2, without2 = s2
    claims.append(
        Claim(
            "Fig. 10",
            f"scenario 2: the attacker is kept beyond d_sf = {scenario2.safety_distance:g} m",
            f"min d = {with2.min_distance:.1f} m at t = {with2.time_of_min_distance:.1f} s (without avoidance {without2.min_distance:.1f} m)",
            _verdict(with2.min_distance >= scenario2.safety_distance),
        )
    )
    t1b = scenario2.avoidance.switch.t_on
    on2 = with2.data["t"] >= t1b
    v_max = float(with2.data["v_r"][on2].max()) if on2.any() else math.nan
    v_vt = scenario2.uav.task.speed
    claims.append(
        Claim(
            "Fig. 9",
            "scenario 2: while escaping, the UAV speeds up to catch up with the virtual target",
            f"max V_r after t1 = {v_max:.1f} m/s (V_vt = {v_vt:g} m/s)",
            _verdict(v_max > v_vt),
        )
    )
    return claims


def claims_markdown(claims: list[Claim], scenario1: Scenario, scenario2: Scenario) -> str:
    lines = [
        "# Claims of Cichella et al. (2017) against losca's measurements",
        "",
        "| # | source | paper's statement | measured | verdict |",
        "|---|---|---|---|---|",
    ]
    def cell(text: str) -> str:
        return text.replace("|", "\\|")

    lines += [
        f"| {i} | {cell(c.source)} | {cell(c.statement)} | {cell(c.measured)} | {cell(c.verdict)} |"
        for i, c in enumerate(claims, 1)
    ]
    lines += ["", "## Reconstruction", ""]
    for s in (scenario1, scenario2):
        lines += [f"**{s.id}** — {s.title}", "", " ".join(s.reconstruction.split()), ""]
    return "\n".join(lines)


_FIGURES: list = []
"""The figures being rendered, as (function, arguments): forked workers inherit them instead of unpickling them."""


def _draw(index: int) -> Path:
    function, args = _FIGURES[index]
    return function(*args)


def _render(figures: list) -> list[Path]:
    """Draw and save every figure, on as many forked processes as there are cores (at most one per figure);
    in this process where there is one core or the platform does not fork. Returns the paths in order."""
    workers = min(len(figures), len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1)
    if workers < 2 or "fork" not in multiprocessing.get_all_start_methods():
        return [function(*args) for function, args in figures]
    _FIGURES[:] = figures
    try:
        with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("fork")) as pool:
            return list(pool.map(_draw, range(len(figures))))
    finally:
        _FIGURES.clear()


CASES = len(PAPER_OBSTACLE_SPEEDS) + 1
"""Cases flown (each with and without avoidance): scenario 1 at every speed, scenario 2."""


def reproduce(out_dir: Path, *, horizon_cap: float | None = None, progress=None) -> Reproduction:
    """Run everything ``losca reproduce`` reports and write it to ``out_dir``.

    Parameters
    ----------
    out_dir : Path
        Output folder: Figs. 3-10, ``summary.json``, ``claims.md`` and ``series.json`` (every case's
        distance, with and without avoidance, once a second, for the HTML report).
    horizon_cap : float, optional
        Shorten both scenarios to at most this horizon [s] (smoke tests), no shorter than the later
        switch-on (33 s, scenario 1's t1); the claims then describe the shortened runs.
    progress : callable, optional
        Called with the number of cases flown so far (of :data:`CASES`).

    Returns
    -------
    Reproduction
    """
    scenario1, scenario2 = load_scenario(SCENARIO_1), load_scenario(SCENARIO_2)
    if horizon_cap is not None:
        switched_on = max(scenario1.avoidance.switch.t_on, scenario2.avoidance.switch.t_on)
        check_number("horizon_cap", horizon_cap, switched_on, 1e5, "s")
    scenario1, scenario2 = _capped(scenario1, horizon_cap), _capped(scenario2, horizon_cap)
    s1 = []
    for k, v in enumerate(PAPER_OBSTACLE_SPEEDS):
        s1.append((simulate(scenario1, obstacle_speed=v), simulate(scenario1, obstacle_speed=v, avoidance=False)))
        if progress:
            progress(k + 1)
    s2 = (simulate(scenario2), simulate(scenario2, avoidance=False))
    if progress:
        progress(CASES)
    cert = certify(PAPER_CERTIFICATE)
    claims = _claims(s1, s2, cert, scenario1, scenario2)

    out_dir.mkdir(parents=True, exist_ok=True)
    t1 = scenario1.avoidance.switch.t_on
    files = _render(
        [
            (plots.scenario1_paths, (s1, (0.0, t1, 50.0), out_dir / "fig03_paths.png")),
            (plots.scenario1_rates, ([w for w, _ in s1], out_dir / "fig04_rates.png")),
            (plots.scenario1_eta, ([w for w, _ in s1], out_dir / "fig05_eta.png")),
            (plots.scenario1_distance, (s1, scenario1.safety_distance, out_dir / "fig06_distance.png")),
            (plots.scenario2_paths, (s2[0], (0.0, scenario2.avoidance.switch.t_on, 30.0), out_dir / "fig07_paths.png")),
            (plots.scenario2_rates, (s2[0], scenario2.uav.task.turn_rate, out_dir / "fig08_rates.png")),
            (plots.scenario2_speeds, (s2[0], scenario2.uav.task.speed, out_dir / "fig09_speeds.png")),
            (plots.scenario2_distances, (s2[0], s2[1], out_dir / "fig10_distances.png")),
        ]
    )
    result = Reproduction(s1, s2, cert, claims, files)
    summary_path = write_json(out_dir / "summary.json", result.summary())
    files.append(write_json(out_dir / "series.json", _series([*s1, s2])))
    claims_path = write_text(out_dir / "claims.md", claims_markdown(claims, scenario1, scenario2) + "\n")
    files += [summary_path, claims_path]
    return result
