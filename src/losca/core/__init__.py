"""Numeric core: numba kernels on floats and tuples, no validation.

Everything above this package (``losca.flight``, the evaluation and theory layers, the CLI) validates its
input and then calls these functions. Nothing here imports plotting, CLI or configuration code.

numba caches a compiled function by its own source file only, so a kernel that inlines a function from
another file would survive an edit of that file. Unless ``NUMBA_CACHE_DIR`` is set, the cache therefore
lives in a folder named after a digest of every kernel source (``core/`` and ``laws/``): an edit anywhere
in them starts a fresh cache.
"""

import hashlib
import os
from pathlib import Path


def _source_digest() -> str:
    root = Path(__file__).resolve().parents[1]
    digest = hashlib.sha256()
    for folder in ("core", "laws"):
        for path in sorted((root / folder).glob("*.py")):
            digest.update(path.name.encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def _use_versioned_cache() -> None:
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    folder = os.path.join(base, "losca", "numba", _source_digest())
    try:
        os.makedirs(folder, exist_ok=True)
    except OSError:
        return  # numba's default (next to the sources) then applies
    from numba.core import config

    config.CACHE_DIR = folder


_use_versioned_cache()
