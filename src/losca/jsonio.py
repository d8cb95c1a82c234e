"""JSON helpers shared by the CLI and the writers, whole-file writes, and the check every output folder
passes."""

from __future__ import annotations

import json
import math
import os
import re
from contextlib import contextmanager
from pathlib import Path

from .errors import LoscaError


def check_output_folder(out: Path) -> None:
    """Refuse ``out`` before anything is written: it must not be a file nor lie under one, nor be or lie
    under a symbolic link that leads nowhere, and the folder (or its nearest existing parent) must be
    writable."""
    for parent in (out, *out.parents):
        if parent.exists() and not parent.is_dir():
            raise LoscaError(f"--out {out}: {parent} is a file, not a folder; choose another --out")
        if parent.is_symlink() and not parent.exists():
            raise LoscaError(f"--out {out}: {parent} is a symbolic link to {os.readlink(parent)}, which leads to no folder; choose another --out")
    existing = next(p for p in (out, *out.parents) if p.exists())
    if not os.access(existing, os.W_OK | os.X_OK):
        raise LoscaError(f"--out {out}: {existing} is not writable")


def json_ready(value):
    """Replace non-finite floats by None (strict JSON) in nested dicts and lists."""
    if isinstance(value, dict):
        return {k: json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def dumps(value) -> str:
    return json.dumps(json_ready(value), indent=2)


@contextmanager
def whole_file(path: Path):
    """Yield a temporary path beside ``path`` to write the file to; it becomes ``path`` when the block
    ends and is removed if the block raises, so that a write that fails part-way (a full disk) leaves no
    truncated file under the final name. The temporary name is hidden and keeps the suffix, from which
    writers such as matplotlib's ``savefig`` read the format; an error on it names ``path``. The first
    write into a folder in a process removes the temporaries that processes killed while writing there
    left behind."""
    path = Path(path)
    _remove_stale_temporaries(path.parent.absolute())
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp{path.suffix}")
    try:
        yield tmp
        os.replace(tmp, path)
    except OSError as exc:
        if exc.filename == str(tmp):
            exc.filename, exc.filename2 = str(path), None
        raise
    finally:
        tmp.unlink(missing_ok=True)


def process_alive(pid: int) -> bool:
    """Whether process ``pid`` runs on this machine (one of another user's counts as running)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


_TEMPORARY = re.compile(r"^\..+\.(\d{1,9})\.tmp(\.[^.]*)?$")
"""The name :func:`whole_file` gives a temporary: ``.stem.PID.tmp.suffix``."""

_SWEPT: set[Path] = set()


def _remove_stale_temporaries(folder: Path) -> None:
    """Once per folder and process, remove the temporaries :func:`whole_file` left there in a process that
    no longer runs (killed with SIGKILL while it wrote, it could not remove its own)."""
    if folder in _SWEPT:
        return
    try:
        names = os.listdir(folder)
    except OSError:
        return  # the write itself says what is wrong with the folder
    _SWEPT.add(folder)
    for name in names:
        found = _TEMPORARY.match(name)
        if found and int(found[1]) != os.getpid() and not process_alive(int(found[1])):
            (folder / name).unlink(missing_ok=True)


def write_text(path: Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` as a whole file (:func:`whole_file`); returns ``path``."""
    with whole_file(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return path


def write_json(path: Path, value) -> Path:
    """Write ``value`` as indented strict JSON (:func:`json_ready`) to ``path`` as a whole file; returns ``path``."""
    return write_text(path, dumps(value) + "\n")
