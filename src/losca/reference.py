"""Continuous-time reference: the same laws evaluated continuously, integrated by scipy's ``solve_ivp``.

It exists to verify the zero-order-hold engine. The switch changes state only at integration
boundaries: the time switch at t_on / t_off, the detection switch at terminal events on the range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from .core import layout as L
from .core.engine import U_OMEGA_O, U_OMEGA_R, U_VO, U_VR, commands, obstacle_params, scheduled_rate, uav_params
from .core.geometry import los_angle
from .core.laws import law_params, los_command
from .core.switching import switch_params
from .core.geometry import distance
from .core.switching import update_switch
from .errors import ParameterError
from .sim import Problem

__all__ = ["ReferenceSolution", "simulate_reference"]


@dataclass(frozen=True, eq=False)
class ReferenceSolution:
    """Piecewise dense output of the continuous-time solution."""

    segments: list  # (t_start, t_end, switch_on, OdeSolution)
    n_evaluations: int

    def state(self, t: np.ndarray) -> np.ndarray:
        """State vectors at times ``t`` [s], shape (len(t), NX)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        out = np.empty((t.size, L.NX))
        for i, ti in enumerate(t):
            for start, end, _, sol in self.segments:
                if start <= ti <= end:
                    out[i] = sol(ti)
                    break
            else:
                raise ParameterError(f"t = {ti:g} s lies outside the reference solution")
        return out


def _rhs_factory(problem: Problem, switch_on: float):
    p, st, sw = problem.p, problem.schedule_t, problem.schedule_w
    uav, law, obstacle = uav_params(p), law_params(p), obstacle_params(p)
    virtual_target = int(p[L.P_TASK]) == L.TASK_VIRTUAL_TARGET
    code = int(p[L.P_LAW])
    if code not in (L.LAW_NONE, L.LAW_PAPER, L.LAW_BIASED) or p[L.P_SIDE_POLICY] != L.SIDE_FIXED:
        raise ParameterError("the continuous reference supports the paper and biased laws with a fixed side only")

    def rhs(t, x):
        omega_ca = 0.0
        if switch_on != 0.0 and code != L.LAW_NONE:
            bearing = los_angle(x[L.X_XR], x[L.X_YR], x[L.X_XO], x[L.X_YO])
            omega_ca, _ = los_command(t, x[L.X_PSIR], 1.0, (p[L.P_SIDE], 1.0, t, bearing, 0.0, 2.0), law)
        u = commands(t, tuple(x), omega_ca, uav, obstacle, scheduled_rate(t, st, sw))
        dx = np.zeros(L.NX)
        dx[L.X_XR] = u[U_VR] * math.cos(x[L.X_PSIR])
        dx[L.X_YR] = u[U_VR] * math.sin(x[L.X_PSIR])
        dx[L.X_PSIR] = u[U_OMEGA_R]
        dx[L.X_XO] = u[U_VO] * math.cos(x[L.X_PSIO])
        dx[L.X_YO] = u[U_VO] * math.sin(x[L.X_PSIO])
        dx[L.X_PSIO] = u[U_OMEGA_O]
        if virtual_target:
            dx[L.X_XVT] = p[L.P_VT_SPEED] * math.cos(x[L.X_PSIVT])
            dx[L.X_YVT] = p[L.P_VT_SPEED] * math.sin(x[L.X_PSIVT])
            dx[L.X_PSIVT] = p[L.P_VT_RATE]
        return dx

    return rhs


def simulate_reference(problem: Problem, *, rtol: float = 1e-11, atol: float = 1e-9, method: str = "DOP853") -> ReferenceSolution:
    """Integrate ``problem`` in continuous time (law evaluated continuously, no hold)."""
    p = problem.p
    horizon = problem.n_steps * problem.dt
    breaks = {horizon}
    mode = int(p[L.P_SWITCH])
    if mode == L.SWITCH_TIME:
        breaks.update(v for v in (p[L.P_T_ON], p[L.P_T_OFF]) if 0.0 < v < horizon)
    breaks.update(float(v) for v in problem.schedule_t if 0.0 < v < horizon)
    t, x = 0.0, problem.x0.copy()
    switch = switch_params(p)
    seen = 1.0 if distance(x[L.X_XR], x[L.X_YR], x[L.X_XO], x[L.X_YO]) <= p[L.P_R_ACQ] else 0.0
    on = update_switch(0.0, seen, 0.0, switch)
    segments, n_eval = [], 0
    while t < horizon:
        t_end = min(b for b in breaks if b > t)
        events = []
        if mode == L.SWITCH_DETECTION:
            if on == 0.0:
                threshold, direction = p[L.P_R_ACQ], -1.0
            elif p[L.P_LATCHED] == 0.0:
                threshold, direction = p[L.P_R_REL], 1.0
            else:
                threshold = None
            if threshold is not None:

                def crossing(_t, y, threshold=threshold):
                    return distance(y[L.X_XR], y[L.X_YR], y[L.X_XO], y[L.X_YO]) - threshold

                crossing.terminal, crossing.direction = True, direction
                events.append(crossing)
        sol = solve_ivp(
            _rhs_factory(problem, on), (t, t_end), x, method=method, rtol=rtol, atol=atol, dense_output=True, events=events or None
        )
        if not sol.success:
            raise ParameterError(f"reference integration failed at t = {sol.t[-1]:g} s: {sol.message}; try a looser rtol")
        n_eval += sol.nfev
        segments.append((t, float(sol.t[-1]), on, sol.sol))
        t, x = float(sol.t[-1]), sol.y[:, -1].copy()
        if sol.status == 1:
            on = 1.0 - on
        elif mode == L.SWITCH_TIME:
            on = update_switch(t, 0.0, on, switch)
    return ReferenceSolution(segments, n_eval)
