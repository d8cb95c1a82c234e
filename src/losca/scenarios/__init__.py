"""Scenarios: the schema, the built-in TOML files (versioned ids) and the loader."""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path

from ..errors import ScenarioError, check_path
from .schema import Scenario, scenario_from_dict

__all__ = ["Scenario", "builtin_ids", "load_scenario", "scenario_from_dict"]


def _builtin_files(folder: str = "builtin") -> dict[str, resources.abc.Traversable]:
    root = resources.files(__package__) / folder
    return {f.name.removesuffix(".toml"): f for f in root.iterdir() if f.name.endswith(".toml")}


def builtin_ids() -> list[str]:
    """Ids of the built-in scenarios, sorted."""
    return sorted(_builtin_files())


def load_scenario(name: str | Path) -> Scenario:
    """Load a built-in scenario by id, or any TOML file by path.

    Parameters
    ----------
    name : str or Path
        A built-in id (``losca scenarios``) or a path to a scenario TOML file.

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        Unknown id, unreadable file, bad TOML or a schema violation (one line naming the field).
    """
    return load_document(name, "builtin", scenario_from_dict, "scenario")


def load_document(name, folder: str, parse, noun: str):
    """Read a built-in TOML document (by id, from ``folder``) or a user file, and parse it."""
    path = Path(check_path(noun, name, ScenarioError))
    builtins = _builtin_files(folder)
    if path.is_file():
        text, source = _read(path, noun), str(path)
    elif str(name) in builtins:
        text, source = builtins[str(name)].read_text(encoding="utf-8"), str(name)
    else:
        raise ScenarioError(
            f"unknown {noun} {str(name)!r}: give a built-in id ({', '.join(sorted(builtins))}) or a path to a .toml file"
        )
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{source}: invalid TOML ({exc})") from None
    document = parse(data, source)
    if str(name) in builtins and document.id != str(name):
        raise ScenarioError(f"{source}: built-in file declares id {document.id!r}")
    return document


def _read(path: Path, noun: str) -> str:
    """The file's text, UTF-8 with or without a byte-order mark (as some editors write it)."""
    try:
        return path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{path}: cannot read {noun} file ({exc})") from None
