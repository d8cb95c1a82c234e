"""Single runs: a scenario lowered to a one-row batch, flown, returned as a result object."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core.engine import OBSTACLE, RECORD_COLUMNS, SUMMARY
from ..errors import ParameterError, check_path
from ..extras import require
from ..jsonio import whole_file, write_json
from ..reprs import compact_repr
from .engine import Batch, fly
from .laws import LawChoice
from .lowering import as_scenario, lower_scenario
from .sensors import SensorSpec

__all__ = ["SimulationResult", "avoidance_intervals", "fly_single", "simulate"]


def avoidance_intervals(t: np.ndarray, switch: np.ndarray) -> list[tuple[float, float]]:
    """Maximal [start, end] time intervals with the switch on.

    Parameters
    ----------
    t : ndarray
        Sample times [s].
    switch : ndarray
        The switch at those times (nonzero: on).

    Returns
    -------
    list of (float, float)
        [s].
    """
    on = switch != 0.0
    edges = np.flatnonzero(np.diff(np.concatenate(([False], on, [False])).astype(np.int8)))
    starts, ends = edges[::2], edges[1::2]
    return [(float(t[a]), float(t[min(b, len(t) - 1)])) for a, b in zip(starts, ends)]


SERIES_FORMATS = ("csv", "parquet")
"""The formats :meth:`SimulationResult.write` writes a time series in."""


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """A flown scenario: the time series at the control rate and its summary.

    Parameters
    ----------
    scenario_id : str
        The scenario's id.
    obstacle_speed : float or None
        The straight or turn-schedule obstacle's speed [m/s] (None for the others).
    avoidance : bool
        Whether avoidance was flown.
    law, sensor : str
        The law's label (``biased:beta=0.5``) and the sensor's name.
    safety_distance : float
        d_sf [m].
    data : dict of str to ndarray
        Each column of :data:`losca.core.engine.RECORD_COLUMNS` at the control rate (SI).
    min_distance : float
        Minimum distance over every hold's relative chord [m].
    time_of_min_distance : float
        Its time [s].
    avoidance_intervals : list of (float, float)
        Maximal intervals with the switch on [s].
    min_distance_each : list of float
        Minimum distance to the obstacle and to each further intruder [m] (``min_distance`` is the smallest).
    """

    __repr__ = compact_repr

    scenario_id: str
    obstacle_speed: float | None
    avoidance: bool
    law: str
    sensor: str
    safety_distance: float
    data: dict[str, np.ndarray]
    min_distance: float
    time_of_min_distance: float
    avoidance_intervals: list[tuple[float, float]] = field(default_factory=list)
    min_distance_each: list[float] = field(default_factory=list)

    def summary(self) -> dict:
        """JSON-ready summary (SI units)."""
        return {
            "scenario": self.scenario_id,
            "obstacle_speed": self.obstacle_speed,
            "avoidance": self.avoidance,
            "law": self.law,
            "sensor": self.sensor,
            "min_distance": self.min_distance,
            "time_of_min_distance": self.time_of_min_distance,
            "safety_distance": self.safety_distance,
            "safety_distance_kept": self.min_distance >= self.safety_distance,
            "avoidance_intervals": [list(iv) for iv in self.avoidance_intervals],
            **({"min_distance_each": self.min_distance_each} if len(self.min_distance_each) > 1 else {}),
        }

    def write(self, out_dir: str | os.PathLike, fmt: str = "csv") -> list[Path]:
        """Write the time series and :meth:`summary` into ``out_dir``.

        Parameters
        ----------
        out_dir : str or path-like
            The folder, made where it does not exist.
        fmt : {"csv", "parquet"}
            The time series' format: ``timeseries.csv`` (every value to 17 significant digits) or
            ``timeseries.parquet`` (the ``parquet`` extra).

        Returns
        -------
        list of Path
            The time series, then ``summary.json``.
        """
        out_dir = Path(check_path("out_dir", out_dir))
        if fmt not in SERIES_FORMATS:
            raise ParameterError(f"fmt must be one of {', '.join(SERIES_FORMATS)} (got {fmt!r})")
        out_dir.mkdir(parents=True, exist_ok=True)
        if fmt == "parquet":
            pa = require("pyarrow", "Parquet time series")
            pq = require("pyarrow.parquet", "Parquet time series")

            series = out_dir / "timeseries.parquet"
            with whole_file(series) as tmp:
                pq.write_table(pa.table(self.data), tmp)
        else:
            series = out_dir / "timeseries.csv"
            table = np.column_stack([self.data[c] for c in RECORD_COLUMNS])
            with whole_file(series) as tmp:
                np.savetxt(tmp, table, delimiter=",", header=",".join(RECORD_COLUMNS), comments="", fmt="%.17g")
        return [series, write_json(out_dir / "summary.json", self.summary())]


def simulate(
    scenario, *, obstacle_speed: float | None = None, avoidance: bool = True,
    law: LawChoice | str | None = None, sensor: SensorSpec | str | None = None,
) -> SimulationResult:
    """Fly ``scenario`` under zero-order hold at its control rate with exact arcs between samples.

    Parameters
    ----------
    scenario : losca.scenarios.Scenario, str or Path
        The scenario (``load_scenario``), or a built-in id or a TOML path.
    obstacle_speed : float, optional
        Override of the obstacle's speed [m/s] (straight and turn-schedule obstacles).
    avoidance : bool
        False flies the nominal task only.
    law : LawChoice or str, optional
        Override of the scenario's law: a :class:`~losca.flight.laws.LawChoice` or ``"name:key=value"``.
    sensor : SensorSpec or str, optional
        Override of the scenario's sensor: a profile name or a :class:`~losca.flight.sensors.SensorSpec`.

    Returns
    -------
    SimulationResult
        The time series and its summary (SI units).
    """
    scenario = as_scenario(scenario)
    batch = lower_scenario(scenario, obstacle_speed=obstacle_speed, avoidance=avoidance, law=law, sensor=sensor)
    flown = fly(batch, threads=1, record=True)
    data, summary = flown.series(0), flown.summaries[0]
    sensor_name = sensor if isinstance(sensor, str) else (sensor.name if sensor is not None else scenario.avoidance.sensor_spec.name)
    return SimulationResult(
        scenario_id=scenario.id,
        obstacle_speed=float(batch.obstacle[0, OBSTACLE.speed]) if scenario.obstacle.kind in ("straight", "turn-schedule") else None,
        avoidance=avoidance,
        law=batch.law.label if avoidance else "none",
        sensor=sensor_name if avoidance else "none",
        safety_distance=scenario.safety_distance,
        data=data,
        min_distance=float(summary[SUMMARY.min_distance]),
        time_of_min_distance=float(summary[SUMMARY.time_of_min_distance]),
        avoidance_intervals=avoidance_intervals(data["t"], data["switch"]),
        min_distance_each=[float(d) for d in flown.distances[0]],
    )


def fly_single(batch: Batch, j: int = 0) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Encounter ``j`` of ``batch`` flown as a one-row batch with recording.

    Parameters
    ----------
    batch : Batch
        Lowered encounters.
    j : int
        The encounter to fly.

    Returns
    -------
    tuple
        (time series by column name up to the last step flown, summary row; layout SUMMARY).
    """
    flown = fly(batch.rows(slice(j, j + 1)), threads=1, record=True)
    return flown.series(0), flown.summaries[0]
