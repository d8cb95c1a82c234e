"""Every `losca ...` line of README.md runs (with small n, and few headings and tuning points): bare, and with its optional parts."""

import re
from pathlib import Path

import pytest

from losca.cli import main

README = Path(__file__).resolve().parents[1] / "README.md"
SMALL = {"--n": 200, "--headings": 4, "--points": 4}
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


def _groups() -> dict[str, list[str]]:
    """README's lines (but ``bench``) in groups that run in order in one folder: the lines of one command
    on one subject (``campaign straight-line-v1`` and its ``--resume``), and a line that reads a folder
    with the line that writes it (``report losca-out/reproduce`` after ``reproduce --out losca-out/reproduce``)."""
    groups: dict[str, list[str]] = {}
    writers: dict[str, str] = {}
    for line in _lines():
        words = line.split()[1:]
        if words[0] == "bench":
            continue
        subject = words[:2] if len(words) > 1 and re.fullmatch(r"\w[\w.-]*", words[1]) else words[:1]
        key = next((writers[w] for w in words[1:] if w in writers), " ".join(subject))
        groups.setdefault(key, []).append(line)
        if "--out" in words:
            writers[words[words.index("--out") + 1]] = key
    return groups


@pytest.mark.parametrize("which", [0, 1], ids=["bare", "with-options"])
@pytest.mark.parametrize("group", list(_groups()))
def test_readme_lines_run(tmp_path, monkeypatch, group, which):
    monkeypatch.chdir(tmp_path)
    for line in _groups()[group]:
        args = _scaled(_variants(line)[which])
        assert main(args) == 0, " ".join(args)


def test_every_readme_line_is_run():
    grouped = [line for lines in _groups().values() for line in lines]
    assert sorted(grouped) == sorted(line for line in _lines() if line.split()[1] != "bench")
    assert len(grouped) >= 20


@pytest.mark.slow
def test_readme_bench_line(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for line in _lines():
        if line.split()[1] == "bench":
            for variant in _variants(line):
                assert main(variant) == 0
