"""Numeric core: numba kernels on floats and tuples, no validation.

Everything above this package (``losca.flight``, the evaluation and theory layers, the CLI) validates its
input and then calls these functions. Nothing here imports plotting, CLI or configuration code.

numba caches a compiled function by its own source file only, so a kernel that inlines a function from
another file would survive an edit of that file. Unless ``NUMBA_CACHE_DIR`` is set, the cache therefore
lives in a folder named after a digest of every kernel source (``core/`` and ``laws/``): an edit anywhere
in them starts a fresh cache. A fresh cache starts as a copy of the kernels compiled while the wheel
was built (``_kernels/<digest>`` in the package, written by :mod:`losca.precompile`), where there are any.
Every save into numba's cache in a process that imports this package holds a file lock
(:func:`cache_lock`): numba's own saves race between processes.
"""

import functools
import hashlib
import os
import shutil
import tempfile
from contextlib import contextmanager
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
    """The versioned cache folder (under ``XDG_CACHE_HOME``, default ``~/.cache``; a relative
    ``XDG_CACHE_HOME`` is ignored, as the XDG base directory specification asks, where it would put a
    cache into every working folder)."""
    base = os.environ.get("XDG_CACHE_HOME", "")
    if not os.path.isabs(base):
        base = os.path.join(os.path.expanduser("~"), ".cache")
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


LOCK_NAME = "losca-cache.lock"


def lock_path() -> str:
    """The lock file of the numba cache in use: in its folder (in the temporary folder where numba caches
    next to the sources)."""
    from numba.core import config

    return os.path.join(config.CACHE_DIR or tempfile.gettempdir(), LOCK_NAME)


@contextmanager
def cache_lock():
    """Hold the numba cache's lock (``fcntl.flock`` on :func:`lock_path`), which every save into it takes.

    numba saves a compiled function by reading the function's cache index, adding the new signature under
    the first free data-file name and writing the index and the data back, with no lock. Two processes
    saving two signatures of one function at once (two laws' kernels: pytest-xdist's workers, two
    commands started together on a cold cache) can take the same name: one entry is lost, or one points
    at the other signature's code, and every later run of that law then fails on it
    (:class:`~losca.core.dispatch.KernelCacheError`) until the folder is deleted. numba's issue #10128
    reports a race of the same kind for gufuncs. Where ``fcntl`` is missing (Windows) or the lock file
    cannot be opened, nothing is locked.
    """
    path = lock_path()
    try:
        import fcntl

        os.makedirs(os.path.dirname(path), exist_ok=True)
        handle = open(path, "a")
    except (ImportError, OSError):
        handle = None
    if handle is None:
        yield
        return
    with handle:  # closing the file releases the lock
        fcntl.flock(handle, fcntl.LOCK_EX)
        yield


def _lock_cache_saves() -> None:
    """Make every save of numba's cache in this process hold :func:`cache_lock` (a save takes milliseconds;
    the compilation before it runs unlocked)."""
    from numba.core.caching import Cache

    save = Cache.save_overload
    if getattr(save, "locked_by_losca", False):
        return

    @functools.wraps(save)
    def save_overload(self, sig, data):
        with cache_lock():
            return save(self, sig, data)

    save_overload.locked_by_losca = True
    Cache.save_overload = save_overload


_use_versioned_cache()
_lock_cache_saves()
