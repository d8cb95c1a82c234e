"""Reader of the MIT Lincoln Laboratory Bayesian-network encounter-model files.

A model file is ASCII: ``# <section>`` header lines, each followed by its data. Ten sections, in this
order: ``labels_initial``, ``G_initial`` (parent matrix: row = parent, column = child), ``r_initial``
(bins per variable), ``N_initial`` (count tables), the same four for the transition network,
``boundaries`` (bin edges per initial variable, ``*``: categorical) and ``resample_rates`` (within-bin
re-draw probability per second). The count table of variable i with parents p_1 < ... < p_m is the
column-major flattening of an r_i x q_i matrix (q_i = prod r_p), the parent configuration being mixed
radix with the first parent varying fastest. Transition variables ``X(t+1)`` are the only ones with
count tables in the transition network; ``X(t)`` is the initial variable ``X`` one second earlier.

Units of the files (converted by :mod:`losca.mitll.tracks`): altitude layer [ft AGL], airspeed [kt],
acceleration [kt/s], vertical rate [ft/min], turn rate [deg/s].
"""

from __future__ import annotations

import codecs
import hashlib
import re
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from ..errors import LoscaError, check_path

__all__ = ["BUILTIN_MODELS", "EncounterModel", "ModelFileError", "Network", "builtin_model_names", "load_model", "parse_model"]

SECTIONS = (
    "labels_initial", "G_initial", "r_initial", "N_initial",
    "labels_transition", "G_transition", "r_transition", "N_transition",
    "boundaries", "resample_rates",
)  # fmt: skip

BUILTIN_MODELS = {
    "fwse": "uncor_1200only_fwse_v1p2.txt",
    "fwme": "uncor_1200only_fwme_v1p2.txt",
    "rotorcraft": "uncor_1200only_rotorcraft_v1p2.txt",
    "uncor": "uncor_1200code_v2p1.txt",
}
"""Bundled models: the 1200-code-only fixed-wing single-engine, multi-engine and rotorcraft models v1.2
and the conventional uncorrelated 1200-code model v2.1 (``mitll/data``, BSD-2-Clause, MIT)."""


class ModelFileError(LoscaError, ValueError):
    """An encounter-model file is malformed."""


@dataclass(frozen=True, eq=False)
class Network:
    """One Bayesian network: variables, parents, bins and count tables.

    Attributes
    ----------
    labels : tuple of str
        Variable labels.
    parents : tuple of tuple of int
        Parents of each variable (0-based, ascending).
    bins : tuple of int
        Bins r_i of each variable.
    counts : tuple of (ndarray or None)
        Count table of each variable as an (r_i, q_i) array (None: no table, a transition network's
        time-t copies).
    """

    labels: tuple[str, ...]
    parents: tuple[tuple[int, ...], ...]
    bins: tuple[int, ...]
    counts: tuple[np.ndarray | None, ...]

    def order(self) -> tuple[int, ...]:
        """A stable topological order of the variables (parents first)."""
        done: list[int] = []
        left = list(range(len(self.labels)))
        while left:
            ready = [i for i in left if all(p in done for p in self.parents[i])]
            done.extend(ready)
            left = [i for i in left if i not in ready]
        return tuple(done)

    def configuration(self, i: int, values: np.ndarray) -> np.ndarray:
        """Parent configuration index of variable ``i`` for each row of ``values`` (0-based bins, one
        column per variable): mixed radix, first parent fastest."""
        j = np.zeros(values.shape[0], dtype=np.int64)
        for p in reversed(self.parents[i]):
            j = j * self.bins[p] + values[:, p]
        return j


@dataclass(frozen=True, eq=False)
class EncounterModel:
    """A parsed encounter model.

    Attributes
    ----------
    name : str
        The bundled name or the file name.
    sha256 : str
        Digest of the file's bytes.
    initial, transition : Network
        The initial and the transition network.
    boundaries : tuple of (ndarray or None)
        Bin edges of each initial variable (None: categorical, the value is the bin number, 1-based).
    resample_rates : ndarray
        Within-bin re-draw probability per second of each initial variable.
    dynamic : tuple of (int, int, int)
        For each dynamic variable: its index in the initial network, and the indices of its ``(t)``
        and ``(t+1)`` copies in the transition network.
    """

    name: str
    sha256: str
    initial: Network
    transition: Network
    boundaries: tuple[np.ndarray | None, ...]
    resample_rates: np.ndarray
    dynamic: tuple[tuple[int, int, int], ...]

    def index(self, label: str) -> int:
        """Index of the initial variable ``label`` (as written in the file, e.g. ``"\\dot h"``)."""
        try:
            return self.initial.labels.index(label)
        except ValueError:
            raise ModelFileError(f"{self.name}: no initial variable {label!r} (variables: {', '.join(self.initial.labels)})") from None


def builtin_model_names() -> list[str]:
    """Names of the bundled models."""
    return sorted(BUILTIN_MODELS)


def load_model(name: str | Path) -> EncounterModel:
    """A bundled model by name (:data:`BUILTIN_MODELS`) or any model file by path.

    Parameters
    ----------
    name : str or Path
        ``fwse``, ``fwme``, ``rotorcraft``, ``uncor``, or a path.

    Returns
    -------
    EncounterModel
    """
    if check_path("model", name, ModelFileError) in BUILTIN_MODELS:
        text = resources.files("losca.mitll").joinpath("data", BUILTIN_MODELS[name]).read_bytes()
        return parse_model(text, name)
    path = Path(name)
    if not path.is_file():
        raise ModelFileError(f"model {str(name)!r} is neither a bundled model ({', '.join(builtin_model_names())}) nor a file")
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise ModelFileError(f"model file {path}: cannot read it ({exc.strerror or type(exc).__name__})") from None
    return parse_model(data, path.name)


def _sections(text: str, name: str) -> dict[str, list[str]]:
    sections: dict[str, list[str]] = {}
    current = None
    for line in text.splitlines():
        if line.startswith("#"):
            current = line[1:].strip()
            if current not in SECTIONS:
                raise ModelFileError(f"{name}: unknown section {current!r} (expected one of {', '.join(SECTIONS)})")
            if current in sections:
                raise ModelFileError(f"{name}: section {current!r} appears twice")
            sections[current] = []
        elif line.strip():
            if current is None:
                raise ModelFileError(f"{name}: data before the first '# section' header")
            sections[current].append(line.strip())
    missing = [s for s in SECTIONS if s not in sections]
    if missing:
        raise ModelFileError(f"{name}: missing section(s) {', '.join(missing)}")
    return sections


def _numbers(lines: list[str], name: str, section: str) -> np.ndarray:
    try:
        return np.array([float(v) for line in lines for v in line.replace(",", " ").split()], dtype=float)
    except ValueError as exc:
        raise ModelFileError(f"{name}: section {section}: {exc}") from None


def _labels(lines: list[str]) -> tuple[str, ...]:
    return tuple(re.findall(r'"([^"]*)"', " ".join(lines)))


def _network(sections: dict, suffix: str, name: str) -> tuple[tuple[str, ...], tuple[tuple[int, ...], ...], tuple[int, ...], np.ndarray]:
    labels = _labels(sections[f"labels_{suffix}"])
    n = len(labels)
    if n == 0:
        raise ModelFileError(f"{name}: labels_{suffix} holds no quoted labels")
    rows = [line.split() for line in sections[f"G_{suffix}"]]
    if len(rows) != n or any(len(r) != n for r in rows) or any(v not in ("0", "1") for r in rows for v in r):
        raise ModelFileError(f"{name}: G_{suffix} must be a {n} x {n} matrix of 0 and 1")
    parents = tuple(tuple(p for p in range(n) if rows[p][c] == "1") for c in range(n))
    r = _numbers(sections[f"r_{suffix}"], name, f"r_{suffix}")
    if r.shape != (n,) or not np.all(np.isfinite(r)) or np.any(r < 1) or np.any(r != np.round(r)):
        raise ModelFileError(f"{name}: r_{suffix} must hold {n} positive integers (got {r.size} values)")
    counts = _numbers(sections[f"N_{suffix}"], name, f"N_{suffix}")
    if np.any(counts < 0) or not np.all(np.isfinite(counts)):
        raise ModelFileError(f"{name}: N_{suffix} holds a negative or non-finite count")
    return labels, parents, tuple(int(v) for v in r), counts


def _blocks(counts: np.ndarray, variables, parents, bins, name: str, section: str) -> dict[int, np.ndarray]:
    blocks, offset = {}, 0
    for i in variables:
        q = int(np.prod([bins[p] for p in parents[i]], dtype=np.int64))
        size = bins[i] * q
        if offset + size > counts.size:
            raise ModelFileError(f"{name}: {section} ends inside the table of variable {i + 1} (needs {offset + size} numbers, has {counts.size})")
        blocks[i] = counts[offset : offset + size].reshape(q, bins[i]).T.copy()
        offset += size
    if offset != counts.size:
        raise ModelFileError(f"{name}: {section} holds {counts.size} numbers, its tables need {offset}")
    return blocks


def _acyclic(parents, name: str, suffix: str) -> None:
    seen: set[int] = set()
    left = set(range(len(parents)))
    while left:
        ready = {i for i in left if set(parents[i]) <= seen}
        if not ready:
            raise ModelFileError(f"{name}: G_{suffix} has a cycle")
        seen |= ready
        left -= ready


def parse_model(data: bytes | str, name: str = "<model>") -> EncounterModel:
    """Parse a model file's content (see the module docstring for the format).

    Parameters
    ----------
    data : bytes or str
        The file's content: ASCII, after a UTF-8 byte-order mark if an editor added one.
    name : str
        Its name, for messages.

    Returns
    -------
    EncounterModel
    """
    raw = data.encode() if isinstance(data, str) else data
    try:
        text = raw.removeprefix(codecs.BOM_UTF8).decode("ascii")
    except UnicodeDecodeError:
        raise ModelFileError(f"{name}: not an ASCII model file") from None
    sections = _sections(text, name)
    labels, parents, bins, counts = _network(sections, "initial", name)
    t_labels, t_parents, t_bins, t_counts = _network(sections, "transition", name)
    _acyclic(parents, name, "initial")
    _acyclic(t_parents, name, "transition")
    n = len(labels)
    if t_bins[:n] != bins:
        raise ModelFileError(f"{name}: r_transition must start with r_initial ({list(bins)}; got {list(t_bins[:n])})")
    initial = Network(labels, parents, bins, tuple(_blocks(counts, range(n), parents, bins, name, "N_initial")[i] for i in range(n)))
    with_tables = [i for i in range(len(t_labels)) if t_parents[i]]
    t_blocks = _blocks(t_counts, with_tables, t_parents, t_bins, name, "N_transition")
    transition = Network(t_labels, t_parents, t_bins, tuple(t_blocks.get(i) for i in range(len(t_labels))))
    dynamic = []
    for k, label in enumerate(t_labels):
        match = re.fullmatch(r"(.*)\(t\)", label)
        if match:
            base = match.group(1).strip()
            try:
                nxt = t_labels.index(f"{match.group(1)}(t+1)")
                origin = labels.index(base)
            except ValueError:
                raise ModelFileError(f"{name}: transition variable {label!r} has no '(t+1)' partner or no initial variable {base!r}") from None
            if t_blocks.get(nxt) is None:
                raise ModelFileError(f"{name}: transition variable {t_labels[nxt]!r} has no parents")
            dynamic.append((origin, k, nxt))
    if not dynamic:
        raise ModelFileError(f"{name}: labels_transition names no 'X(t)' variable")
    boundaries = []
    lines = sections["boundaries"]
    if len(lines) != n:
        raise ModelFileError(f"{name}: boundaries must have one line per initial variable ({n}; got {len(lines)})")
    for i, line in enumerate(lines):
        if line.strip() == "*":
            boundaries.append(None)
            continue
        edges = _numbers([line], name, "boundaries")
        if edges.size != bins[i] + 1 or np.any(np.diff(edges) <= 0):
            raise ModelFileError(f"{name}: boundaries of {labels[i]!r} must be {bins[i] + 1} increasing edges (got {edges.size})")
        boundaries.append(edges)
    rates = _numbers(sections["resample_rates"], name, "resample_rates")
    if rates.shape != (n,) or np.any(rates < 0) or np.any(rates > 1):
        raise ModelFileError(f"{name}: resample_rates must be {n} probabilities in [0, 1]")
    return EncounterModel(name, hashlib.sha256(raw).hexdigest(), initial, transition, tuple(boundaries), rates, tuple(dynamic))
