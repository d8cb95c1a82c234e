"""What a run's last bits rest on, recorded beside its results (docs/develop.md, "Determinism").

The same seed gives the same bits on one platform; another C maths library, numpy, numba or a CPU on
which numpy dispatches other SIMD loops may move them. A campaign records this beside every shard it
flies (a Dask worker's own), and its summary lists what flew it.
"""

from __future__ import annotations

import functools
import platform

__all__ = ["platform_line", "platform_record"]


def _numpy_simd() -> str:
    """The SIMD targets numpy dispatches to on this CPU (what ``numpy.show_runtime`` calls "found")."""
    try:
        from numpy._core import _multiarray_umath as umath
    except ImportError:  # numpy < 2
        from numpy.core import _multiarray_umath as umath
    features = getattr(umath, "__cpu_features__", {})
    return " ".join(name for name in getattr(umath, "__cpu_dispatch__", ()) if features.get(name)) or "none"


def platform_record() -> dict[str, str]:
    """This process's platform as far as results depend on it (a new dict at every call).

    Returns
    -------
    dict of str to str
        ``losca``, ``python``, ``numpy``, ``scipy``, ``numba``, ``llvmlite`` (versions), ``machine``,
        ``system``, ``libc`` (the C library and its version, where Python can tell), ``numpy_simd``
        (numpy's dispatched SIMD targets found on this CPU) and ``numba_svml`` (whether numba vectorises
        with Intel's SVML).
    """
    return dict(_platform())


@functools.cache
def _platform() -> dict[str, str]:
    import llvmlite
    import numba
    import numpy
    import scipy

    from .version import __version__

    return {
        "losca": __version__,
        "python": platform.python_version(),
        "numpy": numpy.__version__,
        "scipy": scipy.__version__,
        "numba": numba.__version__,
        "llvmlite": llvmlite.__version__,
        "machine": platform.machine(),
        "system": platform.system(),
        "libc": " ".join(platform.libc_ver()).strip() or "unknown",
        "numpy_simd": _numpy_simd(),
        "numba_svml": str(bool(numba.config.USING_SVML)).lower(),
    }


def platform_line(record: dict) -> str:
    """A platform record in one line.

    Parameters
    ----------
    record : dict of str to str
        What :func:`platform_record` returns.

    Returns
    -------
    str
    """
    return (
        f"losca {record['losca']}, Python {record['python']}, numpy {record['numpy']} (SIMD: {record['numpy_simd']}), "
        f"scipy {record['scipy']}, numba {record['numba']} (llvmlite {record['llvmlite']}, SVML {record['numba_svml']}), "
        f"{record['system']} {record['machine']}, {record['libc']}"
    )
