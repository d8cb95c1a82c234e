"""The Python that README.md and docs/ show is what runs: README's example prints what its comments say,
and docs/laws.md's worked example is, statement for statement, the law that tests/plugin_law.py flies
(tests/test_plugins.py flies it through run, campaign and compare)."""

import ast
import contextlib
import io
import re
from pathlib import Path

from tests import plugin_law

ROOT = Path(__file__).resolve().parents[1]


def _python_blocks(path: Path) -> list[str]:
    return re.findall(r"^```python\n(.*?)^```", path.read_text(encoding="utf-8"), re.S | re.M)


def test_the_readme_example_prints_what_its_comments_say():
    (block,) = _python_blocks(ROOT / "README.md")
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        exec(compile(block, "README.md", "exec"), {})
    lines = printed.getvalue().splitlines()
    calls = [line for line in block.splitlines() if line.startswith("print(")]
    assert len(lines) == len(calls) == 3
    distance, intervals = lines[0].split(" ", 1)
    assert f"{float(distance):.1f}" == "226.1" and intervals == "[(33.0, 300.0)]"  # README's table, V_o = 18 m/s
    for call, line in zip(calls[1:], lines[1:]):
        (commented,) = re.findall(r"#\s*([0-9.]+) m/s$", call)
        decimals = len(commented.split(".")[1])
        assert f"{float(line):.{decimals}f}" == commented, call


def _definitions(source: str) -> dict[str, str]:
    """Each top-level function (its docstring dropped) and assignment, as its syntax tree: what the code
    does, whatever its comments, its layout and its imports."""
    found = {}
    for node in ast.parse(source).body:
        if isinstance(node, ast.FunctionDef):
            if node.body and isinstance(node.body[0], ast.Expr) and isinstance(node.body[0].value, ast.Constant):
                node.body = node.body[1:]
            found[node.name] = ast.dump(node)
        elif isinstance(node, ast.Assign):
            found[ast.unparse(node.targets[0])] = ast.dump(node)
    return found


def test_the_worked_example_is_the_law_the_plugin_tests_fly():
    (block,) = _python_blocks(ROOT / "docs" / "laws.md")
    documented = _definitions(block)
    assert set(documented) == {"abeam_command", "ABEAM"}
    flown = _definitions(Path(plugin_law.__file__).read_text(encoding="utf-8"))
    for name, tree in documented.items():
        assert flown[name] == tree, name
