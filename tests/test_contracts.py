"""Contracts of the layout: who may import whom, and every public parameter documented."""

import ast
import importlib
import inspect
import re
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "losca"

LAYERS = {
    "core": 0,
    "errors": 1, "defaults": 1, "version": 1, "provenance": 1, "seeds": 1, "jsonio": 1, "spec": 1, "reprs": 1, "geometry": 1, "extras": 1, "mitll": 1, "wellclear": 1,
    "flight": 2, "laws": 2, "scenarios": 2,
    "evaluation": 3,
    "theory": 4,
    "report": 5,
    "bench": 6, "sixdof": 6, "precompile": 6,
    "cli": 7,
    "__main__": 8, "__init__": 8,
}  # fmt: skip
"""Rooms by layer: a module may import its own layer and the layers below, never one above."""

PLOTTING = ("matplotlib", "plotly", "bokeh")


def _modules():
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE).with_suffix("").parts
        yield ".".join(("losca", *parts)).removesuffix(".__init__"), parts, path


def _imports(path: Path, module: str, is_package: bool) -> set[str]:
    """Every module ``path`` imports, at any depth (function-level imports included), absolute."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    base = module.split(".") if is_package else module.split(".")[:-1]
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                root = ".".join(base[: len(base) - node.level + 1])
                target = f"{root}.{node.module}" if node.module else root
            else:
                target = node.module
            for alias in node.names:
                full = f"{target}.{alias.name}"
                found.add(full if _is_module(full) else target)
    return found


def _is_module(name: str) -> bool:
    parts = name.split(".")
    if parts[0] != "losca":
        return False
    path = PACKAGE.joinpath(*parts[1:])
    return path.with_suffix(".py").is_file() or (path / "__init__.py").is_file()


def _room(name: str) -> str | None:
    parts = name.split(".")
    if parts[0] != "losca":
        return None
    return parts[1] if len(parts) > 1 else "__init__"


GRAPH = {module: (parts, _imports(path, module, path.name == "__init__.py")) for module, parts, path in _modules()}


def test_every_room_has_a_layer():
    assert {parts[0] if len(parts) > 1 else parts[0] for parts, _ in GRAPH.values()} <= set(LAYERS)


def test_no_import_runs_upward():
    upward = []
    for module, (parts, imports) in GRAPH.items():
        room = parts[0]
        for name in imports:
            target = _room(name)
            if target in LAYERS and LAYERS[target] > LAYERS[room]:
                upward.append(f"{module} -> {name}")
    assert not upward


def test_core_imports_nothing_above_it():
    for module, (parts, imports) in GRAPH.items():
        if parts[0] == "core":
            assert all(_room(name) in (None, "core") for name in imports), module


def test_batch_engine_does_not_import_the_encounter_model():
    _, imports = GRAPH["losca.flight.engine"]
    assert not any(name.startswith(("losca.evaluation", "losca.scenarios")) for name in imports)


def test_simulation_and_analysis_do_not_import_plotting_or_the_cli():
    for module, (parts, imports) in GRAPH.items():
        if LAYERS[parts[0]] < LAYERS["report"]:
            bad = {n for n in imports if n.split(".")[0] in PLOTTING or _room(n) in ("report", "cli")}
            assert not bad, f"{module} imports {bad}"


BLAS_PRODUCTS = ("dot", "vdot", "inner", "matmul", "tensordot", "einsum")


def test_no_product_goes_through_blas():
    """numpy hands ``@``, ``dot`` and their kin to BLAS (or to einsum's CPU-dispatched loops), whose kernel
    and so whose last bits depend on the CPU; every sum and product in the package is written out in an
    order of its own (docs/develop.md, "Determinism")."""
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.BinOp) and isinstance(node.op, ast.MatMult):
                found.append(f"{path.relative_to(PACKAGE)}:{node.lineno} @")
            elif isinstance(node, ast.Attribute) and node.attr in BLAS_PRODUCTS:
                found.append(f"{path.relative_to(PACKAGE)}:{node.lineno} {node.attr}")
    assert not found


NUMPY_TRANSCENDENTALS = (
    "sin", "cos", "tan", "arcsin", "arccos", "arctan", "arctan2", "sinh", "cosh", "tanh", "exp", "exp2", "expm1",
    "log", "log2", "log10", "log1p", "power", "float_power", "cbrt", "angle",
)  # fmt: skip
OUTSIDE_RESULTS = {
    "report/plots.py": "figures: what they draw, not what is reported",
    "report/html.py": "the HTML report: what it draws",
    "sixdof.py": "the airframe's frequency response, fitted with LAPACK's least squares (its last bits are the platform's anyway)",
    "cli.py": "sixdof-loop's response formatted for printing",
    "bench.py": "the timed batches' set-up",
}


def test_results_take_their_angles_from_the_c_library():
    """numpy's SIMD loops for these functions give other last bits on CPUs with AVX-512 (numpy/numpy#23523);
    every result path calls them through :mod:`losca.core.libm` or ``math``."""
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if path.relative_to(PACKAGE).as_posix() in OUTSIDE_RESULTS:
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Attribute) and node.attr in NUMPY_TRANSCENDENTALS and isinstance(node.value, ast.Name) and node.value.id == "np":
                found.append(f"{path.relative_to(PACKAGE)}:{node.lineno} np.{node.attr}")
    assert not found


PUBLIC_MODULES = (
    "losca",
    "losca.flight.engine",
    "losca.flight.laws",
    "losca.flight.lowering",
    "losca.flight.sensors",
    "losca.flight.sim",
    "losca.flight.reference",
    "losca.seeds",
    "losca.provenance",
    "losca.evaluation.campaign",
    "losca.evaluation.compare",
    "losca.evaluation.encounters",
    "losca.evaluation.hindsight",
    "losca.precompile",
)


def _public():
    seen = set()
    for name in PUBLIC_MODULES:
        module = importlib.import_module(name)
        for attr in module.__all__:
            obj = getattr(module, attr)
            if (inspect.isfunction(obj) or inspect.isclass(obj)) and obj not in seen and obj.__module__.startswith("losca"):
                seen.add(obj)
                yield f"{obj.__module__}.{obj.__qualname__}", obj


def _documented(doc: str) -> set[str]:
    names = set()
    for section in re.split(r"\n\s*\n(?=\s*(?:Parameters|Attributes|Returns|Raises)\n\s*-+)", doc):
        if re.match(r"\s*(Parameters|Attributes)\n\s*-+", section):
            for line in section.splitlines()[2:]:
                match = re.match(r"\s{0,4}([*\w][\w, *]*?)\s*:", line)
                if match:
                    names.update(n.strip().lstrip("*") for n in match.group(1).split(","))
    return names


def _parameters(obj) -> list[str]:
    fields = getattr(obj, "model_fields", None)
    if inspect.isclass(obj) and fields is not None:
        return list(fields)
    target = obj.__init__ if inspect.isclass(obj) else obj
    try:
        signature = inspect.signature(target)
    except (TypeError, ValueError):
        return []
    return [p for p in signature.parameters if p not in ("self", "cls")]


@pytest.mark.parametrize(("name", "obj"), list(_public()), ids=lambda v: v if isinstance(v, str) else "")
def test_every_public_parameter_is_documented(name, obj):
    doc = inspect.getdoc(obj) or ""
    assert doc, f"{name} has no docstring"
    wanted = _parameters(obj)
    if wanted and not (inspect.isclass(obj) and issubclass(obj, Exception)):
        missing = [p for p in wanted if p not in _documented(doc)]
        assert not missing, f"{name}: undocumented parameters {missing}"


def test_the_file_format_reference_is_current():
    from losca.report.formats import reference_markdown

    page = (PACKAGE.parents[1] / "docs" / "files.md").read_text(encoding="utf-8")
    assert page == reference_markdown(), "docs/files.md is stale: python -m losca.report.formats > docs/files.md"
