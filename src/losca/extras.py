"""Optional dependencies: each heavy one belongs to an extra, and a missing one is a one-line error."""

from __future__ import annotations

import os
from importlib import import_module

from .errors import LoscaError

EXTRAS = {
    "pyarrow": "parquet",
    "pyarrow.parquet": "parquet",
    "matplotlib": "plots",
    "matplotlib.pyplot": "plots",
    "plotly": "report",
    "plotly.graph_objects": "report",
    "plotly.io": "report",
    "dask.distributed": "distributed",
    "jsbsim": "sixdof",
}


def require(module: str, purpose: str, instead: str = ""):
    """Import ``module`` or raise a :class:`LoscaError` naming the extra that installs it.

    Parameters
    ----------
    module : str
        A module of :data:`EXTRAS`.
    purpose : str
        What needs it, for the message ("campaign shards").
    instead : str, optional
        A way to do without it, appended to the message ("or pass --no-figures").

    Returns
    -------
    module
    """
    alternative = f" ({instead})" if instead else ""
    try:
        return import_module(module)
    except ImportError:
        extra = EXTRAS[module]
        raise LoscaError(f"{purpose}: the '{extra}' extra is not installed: pip install 'losca[{extra}]'{alternative}") from None
    except ValueError:
        backend = os.environ.get("MPLBACKEND")
        if not module.startswith("matplotlib") or backend is None:
            raise
        raise LoscaError(f"{purpose}: matplotlib refuses MPLBACKEND={backend!r}; unset it (losca draws with Agg){alternative}") from None
