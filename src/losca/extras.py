"""Optional dependencies: each heavy one belongs to an extra, and a missing one is a one-line error."""

from __future__ import annotations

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
    try:
        return import_module(module)
    except ImportError:
        extra = EXTRAS[module]
        alternative = f" ({instead})" if instead else ""
        raise LoscaError(f"{purpose}: the '{extra}' extra is not installed: pip install 'losca[{extra}]'{alternative}") from None
