"""Numeric core: numba kernels on floats and tuples, no validation.

Everything above this package (``losca.flight``, the evaluation and theory layers, the CLI) validates its
input and then calls these functions. Nothing here imports plotting, CLI or configuration code.

numba caches a compiled function by its own source file only, so a kernel that inlines a function from
another file would survive an edit of that file. Unless ``NUMBA_CACHE_DIR`` is set, the cache therefore
lives in a folder named after a digest of every kernel source (``core/`` and ``laws/``): an edit anywhere
in them starts a fresh cache. A fresh cache starts as a copy of the kernels compiled while the wheel
was built (``_kernels/<digest>`` in the package, written by :mod:`losca.precompile`), where there are any.
"""

import hashlib
import os
import shutil
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1]
KERNEL_FOLDERS = ("core", "laws")
SHIPPED = "_kernels"


def source_digest() -> str:
    """A digest of every kernel source (``core/`` and ``laws/``): the name of their cache folder."""
    digest = hashlib.sha256()
    for folder in KERNEL_FOLDERS:
        for path in sorted((PACKAGE / folder).glob("*.py")):
            digest.update(path.name.encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def cache_folder() -> Path:
    """The versioned cache folder (under ``XDG_CACHE_HOME``, default ``~/.cache``)."""
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "losca" / "numba" / source_digest()


def subfolder(name: str) -> str:
    """Where numba keeps, inside a cache folder, the kernels of the package folder ``name``."""
    from numba.core.caching import _CacheLocator

    return _CacheLocator.get_suitable_cache_subpath(str(PACKAGE / name / "__init__.py"))


def _seed(folder: Path) -> None:
    """Create ``folder``, as a copy of the shipped kernels where there are any (atomically: a process
    that starts at the same time sees either no folder or a complete one)."""
    shipped = PACKAGE / SHIPPED / folder.name
    if not shipped.is_dir():
        folder.mkdir(parents=True, exist_ok=True)
        return
    folder.parent.mkdir(parents=True, exist_ok=True)
    staging = folder.with_name(f"{folder.name}.{os.getpid()}.tmp")
    for name in KERNEL_FOLDERS:
        if (shipped / name).is_dir():
            shutil.copytree(shipped / name, staging / subfolder(name), dirs_exist_ok=True)
    try:
        staging.rename(folder)
    except OSError:
        shutil.rmtree(staging, ignore_errors=True)  # another process was first


def _use_versioned_cache() -> None:
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    folder = cache_folder()
    try:
        if not folder.is_dir():
            _seed(folder)
    except OSError:
        return  # numba's default (next to the sources) then applies
    from numba.core import config

    config.CACHE_DIR = str(folder)


_use_versioned_cache()
