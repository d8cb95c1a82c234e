"""Writing sampled tracks: ``tracks.parquet`` (columns :data:`~losca.mitll.tracks.TRACK_COLUMNS`) and
``tracks.json`` (what was sampled). Tracks are drawn in chunks of :data:`CHUNK`, chunk j from
``generator(seed, j)``, so a track's bits do not depend on how many others are drawn after it."""

from __future__ import annotations

from pathlib import Path

from ..errors import check_integer
from ..extras import require
from ..jsonio import whole_file, write_json
from ..seeds import generator
from ..version import __version__
from .model import EncounterModel
from .tracks import sample_tracks

__all__ = ["CHUNK", "write_tracks"]

CHUNK = 10_000


def write_tracks(model: EncounterModel, n: int, seed: int, duration: int, out: Path, conditioning: str = "markov", progress=None) -> dict:
    """Sample ``n`` tracks (at least one) and write them into ``out``; returns the contents of ``tracks.json``."""
    n = check_integer("n", n, 1)
    pa = require("pyarrow", "track tables")
    pq = require("pyarrow.parquet", "track tables")
    out.mkdir(parents=True, exist_ok=True)
    writer = None
    with whole_file(out / "tracks.parquet") as tmp:
        try:
            for j, first in enumerate(range(0, n, CHUNK)):
                count = min(CHUNK, n - first)
                table = pa.table(sample_tracks(model, count, duration, generator(seed, j), conditioning=conditioning).columns(first))
                if writer is None:
                    writer = pq.ParquetWriter(tmp, table.schema)
                writer.write_table(table)
                if progress:
                    progress(first + count)
        finally:
            if writer is not None:
                writer.close()
    meta = {
        "losca": __version__, "model": model.name, "model_sha256": model.sha256, "n": n, "seed": seed, "duration": duration,
        "conditioning": conditioning, "chunk": CHUNK,
        "units": {"t": "s", "x": "m", "y": "m", "h": "m", "speed": "m/s", "heading": "rad", "vertical_rate": "m/s", "turn_rate": "rad/s"},
    }  # fmt: skip
    write_json(out / "tracks.json", meta)
    return meta
