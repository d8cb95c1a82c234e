"""Continuous-time reference: the same laws evaluated continuously, integrated by scipy's ``solve_ivp``.

It exists to verify the zero-order-hold engine. The switch changes state only at integration
boundaries: the time switch at t_on / t_off, the detection switch at terminal events on the range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from ..core.engine import RUN, STATE, U_OMEGA_O, U_OMEGA_R, U_VO, U_VR, UAV, commands, scheduled_rate
from ..core.geometry import distance, los_angle
from ..core.sensors import SENSOR
from ..core.switching import DETECTION, SWITCH, TIME, update_switch
from ..errors import ParameterError
from ..reprs import compact_repr
from .engine import Batch

__all__ = ["ReferenceSolution", "simulate_reference"]


@dataclass(frozen=True, eq=False)
class ReferenceSolution:
    """Piecewise dense output of the continuous-time solution.

    Parameters
    ----------
    segments : list of tuple
        (t_start [s], t_end [s], switch state, scipy ``OdeSolution``) between switch changes.
    n_evaluations : int
        Right-hand-side evaluations.
    """

    __repr__ = compact_repr

    segments: list  # (t_start, t_end, switch_on, OdeSolution)
    n_evaluations: int

    def state(self, t: np.ndarray) -> np.ndarray:
        """State vectors at times ``t`` [s], shape (len(t), NX)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        out = np.empty((t.size, len(STATE)))
        for i, ti in enumerate(t):
            for start, end, _, sol in self.segments:
                if start <= ti <= end:
                    out[i] = sol(ti)
                    break
            else:
                raise ParameterError(f"t = {ti:g} s lies outside the reference solution")
        return out


def _rhs_factory(batch: Batch, switch_on: float):
    law = batch.law
    if not law.continuous:
        raise ParameterError(
            f"the continuous reference needs a law whose command is memoryless on the exact bearing (got {law.label!r});"
            " try paper, or biased with policy=fixed"
        )
    uav, obstacle, params = tuple(batch.uav[0]), tuple(batch.obstacle[0]), tuple(batch.params[0])
    memory = tuple(float(v) for v in law.law.memory.values())
    st, sw = batch.schedule_t[0], batch.schedule_w[0]
    virtual_target = uav[UAV.task] == 1.0
    command = law.law.command
    s = STATE

    def rhs(t, x):
        omega_ca = 0.0
        if switch_on != 0.0:
            bearing = los_angle(x[s.x_r], x[s.y_r], x[s.x_o], x[s.y_o])
            omega_ca, _ = command(t, x[s.psi_r], uav[UAV.speed], bearing, t, 1.0, 1.0, params, memory)
        u = commands(t, tuple(x), omega_ca, uav, obstacle, scheduled_rate(t, st, sw))
        dx = np.zeros(len(STATE))
        dx[s.x_r] = u[U_VR] * math.cos(x[s.psi_r])
        dx[s.y_r] = u[U_VR] * math.sin(x[s.psi_r])
        dx[s.psi_r] = u[U_OMEGA_R]
        dx[s.x_o] = u[U_VO] * math.cos(x[s.psi_o])
        dx[s.y_o] = u[U_VO] * math.sin(x[s.psi_o])
        dx[s.psi_o] = u[U_OMEGA_O]
        if virtual_target:
            dx[s.x_vt] = uav[UAV.vt_speed] * math.cos(x[s.psi_vt])
            dx[s.y_vt] = uav[UAV.vt_speed] * math.sin(x[s.psi_vt])
            dx[s.psi_vt] = uav[UAV.vt_turn_rate]
        return dx

    return rhs


def simulate_reference(
    batch: Batch, *, rtol: float = 1e-11, atol: float = 1e-9, method: str = "DOP853", max_step: float = 1.0
) -> ReferenceSolution:
    """Integrate the first encounter of ``batch`` in continuous time (law evaluated continuously, no hold).

    Parameters
    ----------
    batch : Batch
        Lowered encounters (:func:`losca.flight.lowering.lower_scenario` or a campaign's); row 0 is flown.
    rtol, atol : float
        Tolerances of ``solve_ivp``.
    method : str
        ``solve_ivp`` method.
    max_step : float
        Longest integration step [s]. Straight flight makes the error estimate vanish, so without a bound
        the steps grow until a pass in and out of the acquire range fits inside one step, and the
        detection event (a sign change between steps) is missed (seen with scipy 1.17).

    Returns
    -------
    ReferenceSolution
        Piecewise dense output [m, rad].
    """
    batch = batch.rows(slice(0, 1))
    if batch.intruders is not None and not np.isnan(batch.intruders[0, :, 0]).all():
        raise ParameterError("the continuous reference flies the obstacle alone (the batch has further intruders)")
    sw_row = tuple(batch.switch[0])
    horizon = batch.n_steps * float(batch.run[0, RUN.dt])
    breaks = {horizon}
    mode = sw_row[SWITCH.mode]
    if mode == TIME:
        breaks.update(v for v in (sw_row[SWITCH.t_on], sw_row[SWITCH.t_off]) if 0.0 < v < horizon)
    breaks.update(float(v) for v in batch.schedule_t[0] if 0.0 < v < horizon)
    t, x = 0.0, batch.x0[0].copy()
    s = STATE
    acquire, release = batch.sensor[0, SENSOR.acquire_range], batch.sensor[0, SENSOR.release_range]
    seen = 1.0 if distance(x[s.x_r], x[s.y_r], x[s.x_o], x[s.y_o]) <= acquire else 0.0
    on = update_switch(0.0, seen, 0.0, sw_row)
    segments, n_eval = [], 0
    while t < horizon:
        t_end = min(b for b in breaks if b > t)
        events = []
        if mode == DETECTION:
            if on == 0.0:
                threshold, direction = acquire, -1.0
            elif sw_row[SWITCH.latched] == 0.0:
                threshold, direction = release, 1.0
            else:
                threshold = None
            if threshold is not None:

                def crossing(_t, y, threshold=threshold):
                    return distance(y[s.x_r], y[s.y_r], y[s.x_o], y[s.y_o]) - threshold

                crossing.terminal, crossing.direction = True, direction
                events.append(crossing)
        sol = solve_ivp(
            _rhs_factory(batch, on), (t, t_end), x, method=method, rtol=rtol, atol=atol, max_step=max_step, dense_output=True,
            events=events or None,
        )
        if not sol.success:
            raise ParameterError(f"reference integration failed at t = {sol.t[-1]:g} s: {sol.message}; try a looser rtol")
        n_eval += sol.nfev
        segments.append((t, float(sol.t[-1]), on, sol.sol))
        t, x = float(sol.t[-1]), sol.y[:, -1].copy()
        if sol.status == 1:
            on = 1.0 - on
        elif mode == TIME:
            on = update_switch(t, 0.0, on, sw_row)
    return ReferenceSolution(segments, n_eval)
