"""Scenarios: the schema, the built-in TOML files (versioned ids) and the loader."""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path

from ..errors import ScenarioError
from .schema import Scenario, scenario_from_dict

__all__ = ["Scenario", "builtin_ids", "load_scenario", "scenario_from_dict"]


def _builtin_files() -> dict[str, resources.abc.Traversable]:
    folder = resources.files(__package__) / "builtin"
    return {f.name.removesuffix(".toml"): f for f in folder.iterdir() if f.name.endswith(".toml")}


def builtin_ids() -> list[str]:
    """Ids of the built-in scenarios, sorted."""
    return sorted(_builtin_files())


def load_scenario(name: str | Path) -> Scenario:
    """Load a built-in scenario by id, or any TOML file by path.

    Raises
    ------
    ScenarioError
        Unknown id, unreadable file, bad TOML or a schema violation (one line naming the field).
    """
    path = Path(name)
    builtins = _builtin_files()
    if path.is_file():
        text, source = _read(path), str(path)
    elif str(name) in builtins:
        text, source = builtins[str(name)].read_text(encoding="utf-8"), str(name)
    else:
        raise ScenarioError(
            f"unknown scenario {str(name)!r}: give a built-in id ({', '.join(sorted(builtins))}) or a path to a .toml file"
        )
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{source}: invalid TOML ({exc})") from None
    scenario = scenario_from_dict(data, source)
    if str(name) in builtins and scenario.id != str(name):
        raise ScenarioError(f"{source}: built-in file declares id {scenario.id!r}")
    return scenario


def _read(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{path}: cannot read scenario file ({exc})") from None
