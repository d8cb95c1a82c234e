"""Every `losca ...` line of README.md runs (with small n): bare, and with its optional parts."""

import re
from pathlib import Path

import pytest

from losca.cli import main

README = Path(__file__).resolve().parents[1] / "README.md"
SMALL = {"--n": 200, "--headings": 8}
SMALLER = {"sixdof-campaign": {"--n": 2}}


def _lines() -> list[str]:
    text = README.read_text(encoding="utf-8")
    blocks = re.findall(r"```bash\n(.*?)```", text, flags=re.S)
    return [line.split("#")[0].strip() for block in blocks for line in block.splitlines() if line.startswith("losca ")]


def _variants(line: str) -> tuple[list[str], list[str]]:
    """(the line without its [optional] parts, the line with every optional part that has no placeholder)."""
    bare = re.sub(r"\[[^\]]*\]", "", line)

    def keep(match):
        inner = match.group(1)
        if re.search(r"\b[A-Z]{2,}\b", inner):
            return ""
        return " ".join(part.split("|")[0] for part in inner.split())

    full = re.sub(r"\[([^\]]*)\]", keep, line)
    return bare.split()[1:], full.split()[1:]


def _scaled(args: list[str]) -> list[str]:
    limits = {**SMALL, **SMALLER.get(args[0], {})}
    out = list(args)
    for i, arg in enumerate(out[:-1]):
        if arg in limits:
            out[i + 1] = str(min(int(float(out[i + 1])), limits[arg]))
    return out


def test_readme_lists_every_command():
    import typer.main

    from losca.cli import app

    listed = {line.split()[1] for line in _lines() if not line.split()[1].startswith("-")}
    assert listed == set(typer.main.get_command(app).commands)


def _run_all(folder: Path, monkeypatch, which: int, skip=("bench",)):
    monkeypatch.chdir(folder)
    for line in _lines():
        args = _scaled(_variants(line)[which])
        if args[0] in skip:
            continue
        assert main(args) == 0, " ".join(args)


def test_readme_lines_run_bare(tmp_path, monkeypatch):
    _run_all(tmp_path, monkeypatch, 0)


def test_readme_lines_run_with_their_options(tmp_path, monkeypatch):
    _run_all(tmp_path, monkeypatch, 1)


@pytest.mark.slow
def test_readme_bench_line(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for line in _lines():
        if line.split()[1] == "bench":
            for variant in _variants(line):
                assert main(variant) == 0
