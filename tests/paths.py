"""Where the tests' data files live."""

from pathlib import Path

DATA = Path(__file__).resolve().parent / "data"
