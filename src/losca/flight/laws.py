"""The law registry: built-in laws, laws registered from Python, and ``losca.laws`` entry points.

A law is a numba function with one of two fixed signatures (see :mod:`losca.core.dispatch`) and a
declaration of its parameters and memory (:class:`Law`). An LOS-only law's signature has no range and
no obstacle velocity: that is what makes it LOS-only. Full-information baselines have their own,
labelled signature. Every law reaches every command (``run``, ``campaign``, ``compare``, ``envelope``,
``sixdof`` for LOS-only laws, the Python API) through :func:`make_law` / :func:`parse_law`.
"""

from __future__ import annotations

import hashlib
import inspect
import math
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property
from importlib.metadata import entry_points

import numpy as np

from ..core.dispatch import FIRST_ENGAGED, FULL_INFO, KERNEL_LAWS, LOS, MOST_THREATENING, SUM, KernelLaw
from ..errors import LoscaError, PluginError, ScenarioError, check_flag, is_number
from ..version import __version__

__all__ = ["FULL_INFO", "LOS", "Law", "LawChoice", "Param", "law_names", "get_law", "make_law", "parse_law", "parse_laws", "register_law"]

SIGNATURES = {
    LOS: ("t", "psi_r", "v_r", "bearing", "stamp", "valid", "active", "params", "memory"),
    FULL_INFO: ("t", "psi_r", "v_r", "turn_rate_max", "rel_x", "rel_y", "obstacle_vx", "obstacle_vy", "active", "params", "memory"),
}
"""The argument names of each kind of command, in order (units in docs/laws.md)."""

ENTRY_POINT_GROUP = "losca.laws"
BUILTIN_ORDER = ("none", "paper", "mirrored", "biased", "adaptive", "velocity_obstacle", "mvp")
"""Listing order of the built-in laws; a module of ``losca.laws`` not named here is listed after them."""


@dataclass(frozen=True)
class Param:
    """One law parameter: its default, bounds and unit, or its choices.

    Parameters
    ----------
    default : float or str
        Default value (a choice name for a choice parameter).
    low, high : float, optional
        Inclusive bounds of a numeric parameter, in ``unit``.
    unit : str
        Unit of a numeric parameter (SI: "rad", "1/s", "m", ...).
    doc : str
        One line for ``losca laws``.
    choices : tuple of str
        Names of a choice parameter; the command receives the index of the chosen one (0.0, 1.0, ...).
    """

    default: float | str
    low: float | None = None
    high: float | None = None
    unit: str = ""
    doc: str = ""
    choices: tuple[str, ...] = ()

    def value(self, name: str, law: str, raw) -> float | str:
        """Validate ``raw`` for parameter ``name`` of ``law``; return it as stored (float or choice)."""
        if self.choices:
            if raw not in self.choices:
                raise ScenarioError(f"law {law}.{name} must be one of {', '.join(self.choices)} (got {raw!r})")
            return raw
        try:
            number = float(raw)
        except (TypeError, ValueError):
            raise ScenarioError(f"law {law}.{name} must be a number in [{self.low:g}, {self.high:g}] {self.unit} (got {raw!r})") from None
        if not (math.isfinite(number) and self.low <= number <= self.high):
            raise ScenarioError(f"law {law}.{name} must lie in [{self.low:g}, {self.high:g}] {self.unit} (got {number!r})")
        return number

    def encoded(self, value) -> float:
        """The float the command receives for ``value``."""
        return float(self.choices.index(value)) if self.choices else float(value)


@dataclass(frozen=True)
class Law:
    """An avoidance law: its command and its declaration.

    Parameters
    ----------
    name : str
        Registry name (lowercase, digits and '-').
    command : numba dispatcher
        ``@numba.njit`` function with the signature of ``kind`` (:data:`SIGNATURES`), returning
        ``(omega_ca [rad/s], new memory)``. ``params`` arrives as a tuple of floats in the order of
        ``params`` below; ``memory`` as a tuple of floats in the order of ``memory`` below.
    kind : {"los", "full-info"}
        "los" for an LOS-only law; "full-info" for a baseline that reads the true relative state.
    description : str
        One line for ``losca laws``.
    params : dict of str to Param
        The parameters, in the order the command receives them.
    memory : dict of str to float
        The memory's fields and initial values, in order.
    continuous : bool or callable
        Whether the command, evaluated from its initial memory on the exact current bearing at every
        instant, is the law's continuous-time form (what the continuous reference integrates); a
        callable decides from the parameter values.
    intruders : {"first-engaged", "most-threatening", "sum"}
        Against several intruders every intruder has its own instance of the law (its own memory and
        switch), and this rule makes one command of theirs. "first-engaged" (the default, chosen on
        ``multi-intruder-design-v1``): the command of the instance switched on earliest among those
        commanding a turn (a nonzero command; ties go to the obstacle, then the lower-numbered
        intruder), so that an instance holding heading yields; "most-threatening": the command of the
        instance whose intruder's Kalman-filtered bearing rate is smallest in magnitude among those
        switched on; "sum": the sum of every instance's command (as BlueSky's MVP sums resolutions).
    """

    name: str
    command: Callable
    kind: str = LOS
    description: str = ""
    params: dict[str, Param] = field(default_factory=dict)
    memory: dict[str, float] = field(default_factory=dict)
    continuous: bool | Callable[[dict], bool] = False
    intruders: str = "first-engaged"

    @property
    def full_info(self) -> bool:
        """True for a full-information baseline."""
        return self.kind == FULL_INFO

    @cached_property
    def key(self) -> str:
        """``name@digest``: the kernels' compile-time key; the digest covers the command's source."""
        function = getattr(self.command, "py_func", self.command)
        module = inspect.getmodule(function)
        try:
            source = inspect.getsource(module) if module is not None else inspect.getsource(function)
        except (OSError, TypeError):
            source = repr(function.__code__.co_code) + repr(function.__code__.co_consts)
        text = "\n".join(
            [self.name, self.kind, function.__qualname__, source, repr(tuple(self.params)), repr(self.memory), self.intruders, __version__]
        )
        return f"{self.name}@{hashlib.sha256(text.encode()).hexdigest()[:16]}"

    def to_dict(self) -> dict:
        """JSON-ready declaration (as ``losca laws --json``)."""
        return {
            "name": self.name,
            "kind": self.kind,
            "full_info": self.full_info,
            "description": self.description,
            "params": {
                k: {"default": v.default if v.choices else float(v.default), "low": None if v.low is None else float(v.low),
                    "high": None if v.high is None else float(v.high), "unit": v.unit, "doc": v.doc, "choices": list(v.choices)}
                for k, v in self.params.items()
            },  # fmt: skip
            "memory": {k: float(v) for k, v in self.memory.items()},
            "intruders": self.intruders,
        }


INTRUDER_RULES = {"first-engaged": FIRST_ENGAGED, "most-threatening": MOST_THREATENING, "sum": SUM}
"""How a law's commands against several intruders combine (:attr:`Law.intruders`)."""

_REGISTRY: dict[str, Law] = {}
_LOADED = False
_PLUGIN_PROBLEMS: tuple[str, ...] = ()


_PARAM_NAME = re.compile(r"[a-z][a-z0-9_]*")
_CHOICE_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.+-]*")
"""What a parameter's name and a choice's name may be: what a law string (``law:key=value,...``) can carry."""


def _check(law: Law) -> None:
    if not isinstance(law, Law):
        raise ScenarioError(f"register_law takes a Law (losca.Law(name=..., command=..., ...)) (got {type(law).__name__})")
    if not isinstance(law.name, str) or not law.name or not all(c.islower() or c.isdigit() or c == "-" for c in law.name):
        raise ScenarioError(f"law name must use lowercase letters, digits and '-' (got {law.name!r})")
    if law.kind not in SIGNATURES:
        raise ScenarioError(f"law {law.name}: kind must be 'los' or 'full-info' (got {law.kind!r})")
    function = getattr(law.command, "py_func", None)
    if function is None:
        raise ScenarioError(f"law {law.name}: command must be a numba.njit function (got {law.command!r})")
    names = tuple(inspect.signature(function).parameters)
    if names != SIGNATURES[law.kind]:
        raise ScenarioError(
            f"law {law.name}: a {law.kind!r} command takes ({', '.join(SIGNATURES[law.kind])}) (got ({', '.join(names)}))"
        )
    if law.intruders not in INTRUDER_RULES:
        raise ScenarioError(f"law {law.name}: intruders must be one of {', '.join(INTRUDER_RULES)} (got {law.intruders!r})")
    if not isinstance(law.description, str):
        raise ScenarioError(f"law {law.name}: description must be a str (got {type(law.description).__name__} {law.description!r})")
    if not (isinstance(law.continuous, bool) or callable(law.continuous)):
        raise ScenarioError(f"law {law.name}: continuous must be a bool or a callable of the parameters (got {law.continuous!r})")
    if not isinstance(law.params, dict):
        raise ScenarioError(f"law {law.name}: params must be a dict of name to losca.Param (got {type(law.params).__name__})")
    for name, spec in law.params.items():
        _check_param(law.name, name, spec)
    if not isinstance(law.memory, dict):
        raise ScenarioError(f"law {law.name}: memory must be a dict of field name to initial value (got {type(law.memory).__name__})")
    for name, value in law.memory.items():
        if not isinstance(name, str) or not name:
            raise ScenarioError(f"law {law.name}: a memory field's name must be a non-empty str (got {name!r})")
        if not is_number(value):
            raise ScenarioError(f"law {law.name}: memory field {name} must start as a number (got {type(value).__name__} {value!r})")


def _check_param(law: str, name, spec) -> None:
    if not isinstance(name, str) or not _PARAM_NAME.fullmatch(name):
        raise ScenarioError(f"law {law}: a parameter's name must be lowercase letters, digits and '_', starting with a letter (got {name!r})")
    if not isinstance(spec, Param):
        raise ScenarioError(f"law {law}.{name}: must be a losca.Param (got {type(spec).__name__} {spec!r})")
    for part in ("unit", "doc"):
        if not isinstance(getattr(spec, part), str):
            raise ScenarioError(f"law {law}.{name}: {part} must be a str (got {getattr(spec, part)!r})")
    if spec.choices:
        if not isinstance(spec.choices, tuple) or not all(isinstance(c, str) and _CHOICE_NAME.fullmatch(c) for c in spec.choices):
            raise ScenarioError(
                f"law {law}.{name}: choices must be a tuple of names of letters, digits and '_.+-' (got {spec.choices!r})"
            )
        if len(set(spec.choices)) != len(spec.choices):
            raise ScenarioError(f"law {law}.{name}: choices must differ (got {spec.choices!r})")
        if spec.default not in spec.choices:
            raise ScenarioError(f"law {law}.{name}: default must be one of its choices {spec.choices} (got {spec.default!r})")
        return
    numbers = all(is_number(v) for v in (spec.low, spec.default, spec.high))
    if not (numbers and math.isfinite(spec.default) and spec.low <= spec.default <= spec.high):
        raise ScenarioError(
            f"law {law}.{name}: a numeric parameter needs low <= default <= high, numbers with a finite default "
            f"(got low={spec.low!r}, default={spec.default!r}, high={spec.high!r})"
        )


_SAMPLE_INPUTS = {
    LOS: (0.0, 0.0, 20.0, 0.5, 0.0, 1.0, 1.0),
    FULL_INFO: (0.0, 0.0, 20.0, 0.2, 800.0, 100.0, -15.0, 0.0, 1.0),
}
"""Plain inputs of each kind of command (before ``params`` and ``memory``), to call it once with the
argument types the kernels give it."""


def contract_problem(law: Law) -> str | None:
    """What is wrong with ``law``'s command against the law interface, found by calling it once with the
    kernels' argument types (floats; its default parameters and initial memory as tuples of floats), so
    that numba compiles it alone: a reason with the place in the command's source, or None where it
    compiles and returns ``(omega_ca, memory)`` with a memory of the declared length. What the command
    raises on those inputs is not a problem of the interface, and is left to a flight to show."""
    from numba.core.errors import TypingError

    params = tuple(spec.encoded(spec.default) for spec in law.params.values())
    memory = tuple(float(v) for v in law.memory.values())
    try:
        result = law.command(*_SAMPLE_INPUTS[law.kind], params, memory)
    except TypingError as exc:
        return f"numba cannot compile its command for the kernels' arguments: {_numba_reason(str(exc))}"
    except Exception:
        return None
    if not (isinstance(result, tuple) and len(result) == 2):
        return f"its command must return (omega_ca, memory) (got {result!r})"
    omega_ca, new = result
    if not is_number(omega_ca):
        return f"its command must return omega_ca as a number [rad/s] (got {type(omega_ca).__name__} {omega_ca!r})"
    if not isinstance(new, tuple) or len(new) != len(memory) or not all(isinstance(v, float) for v in new):
        declared = f"{len(memory)} float{'s' * (len(memory) > 1)} ({', '.join(law.memory)})" if memory else "an empty tuple (it declares no memory)"
        return f"its command must return a memory of {declared} (got {new!r})"
    return None


def _numba_reason(message: str) -> str:
    """The reason and the place in one line, from numba's typing error message."""
    lines = [line.strip() for line in message.splitlines() if line.strip()]
    reasons = [line for line in lines[1:] if not line.startswith(("During:", "File ", "^", ">>>", "There are", "- Of which"))]
    reason = reasons[0] if reasons else lines[0]
    if reason.endswith(":"):
        detail = next((line for line in lines[lines.index(reason) + 1 :] if line.startswith(">>>")), "")
        reason = f"{reason} {detail.removeprefix('>>>').strip()}"
    place = next((line for line in lines if line.startswith("File ")), "")
    return f"{reason} ({place.removeprefix('File ').rstrip(':').replace(chr(34), '')})" if place else reason


def register_law(law: Law, *, replace: bool = False) -> Law:
    """Make ``law`` available to every command and to the Python API.

    Parameters
    ----------
    law : Law
        The declaration, checked field by field (name, kind, the command's argument names, every
        parameter, the memory, the description); a wrong field raises :class:`ScenarioError` naming it.
    replace : bool
        Allow replacing a law of the same name (a built-in included).

    Returns
    -------
    Law
        ``law``, so that a module may write ``LAW = register_law(Law(...))``.
    """
    _load()
    _check(law)
    replace = check_flag("replace", replace, ScenarioError)
    if law.name in _REGISTRY and not replace and _REGISTRY[law.name] is not law:
        raise ScenarioError(f"a law named {law.name!r} is registered already; pass replace=True to replace it")
    _REGISTRY[law.name] = law
    KERNEL_LAWS[law.key] = KernelLaw(
        law.command, law.kind, len(law.params), tuple(float(v) for v in law.memory.values()), INTRUDER_RULES[law.intruders]
    )
    return law


def _load() -> None:
    """Register the built-in laws and those of every ``losca.laws`` entry point, once. A plugin that does
    not load or does not register raises every time, so that no command flies a registry without it."""
    global _LOADED, _PLUGIN_PROBLEMS
    from numba.core import config

    if config.DISABLE_JIT:
        raise LoscaError("numba's compiler is off (NUMBA_DISABLE_JIT is set): losca's laws fly only compiled; unset NUMBA_DISABLE_JIT")
    if not _LOADED:
        _LOADED = True
        import importlib
        import pkgutil

        from .. import laws as builtin

        found = [m.name for m in pkgutil.iter_modules(builtin.__path__) if not m.name.startswith("_")]
        for module in sorted(found, key=lambda m: (BUILTIN_ORDER.index(m) if m in BUILTIN_ORDER else len(BUILTIN_ORDER), m)):
            register_law(importlib.import_module(f"losca.laws.{module}").LAW)
        _PLUGIN_PROBLEMS = tuple(problem for point in entry_points(group=ENTRY_POINT_GROUP) if (problem := _plugin_problem(point)))
    if _PLUGIN_PROBLEMS:
        raise PluginError("; ".join(_PLUGIN_PROBLEMS))


def _plugin_problem(point) -> str | None:
    """Register the laws of the entry point ``point``; what went wrong, in one line, or None."""
    dist = getattr(point, "dist", None)
    where = f"law plugin {point.name} = {point.value}" + (f" (from {dist.name} {dist.version})" if dist is not None else "")
    fix = f"fix it or uninstall {dist.name}" if dist is not None else "fix it or remove the entry point"
    try:
        found = point.load()
    except Exception as exc:
        reason = " ".join(str(exc).split())
        return f"{where} does not load: {type(exc).__name__}: {reason}; {fix}"
    for law in found if isinstance(found, (list, tuple)) else (found,):
        if not isinstance(law, Law):
            return f"{where} must name a losca.Law or a list of them (got {type(law).__name__}); {fix}"
        if _REGISTRY.get(law.name, law) is not law:
            return f"{where}: a law named {law.name!r} is registered already (built in or by another plugin); rename it"
        try:
            register_law(law)
        except ScenarioError as exc:
            return f"{where}: {exc}; {fix}"
    return None


def law_names() -> list[str]:
    """Names of every registered law, built-ins first."""
    _load()
    return list(_REGISTRY)


def get_law(name: str) -> Law:
    """The registered law ``name``.

    Parameters
    ----------
    name : str
        Its registry name.

    Returns
    -------
    Law
    """
    _load()
    if not isinstance(name, str) or name not in _REGISTRY:
        raise ScenarioError(f"unknown law {name!r}: choose one of {', '.join(_REGISTRY)} (see `losca laws`)")
    return _REGISTRY[name]


@dataclass(frozen=True)
class LawChoice:
    """A registered law with validated parameter values (build it with :func:`make_law` or :func:`parse_law`).

    Parameters
    ----------
    law : Law
        The registered law.
    params : dict
        Every parameter's value by name: floats in the declared unit, choice names as strings.
    """

    law: Law
    params: dict

    def __repr__(self) -> str:
        return f"LawChoice(law={self.name!r}, params={self.params!r})"

    @property
    def name(self) -> str:
        return self.law.name

    @property
    def key(self) -> str:
        return self.law.key

    @property
    def label(self) -> str:
        """``name`` plus every parameter that differs from its default (``biased:beta=0.5``)."""
        changed = {k: v for k, v in self.params.items() if v != self.law.params[k].default}
        return self.name + "".join(f":{k}={v:g}" if isinstance(v, float) else f":{k}={v}" for k, v in changed.items())

    def row(self) -> np.ndarray:
        """The parameters as the command receives them, in declaration order."""
        return np.array([spec.encoded(self.params[name]) for name, spec in self.law.params.items()], dtype=np.float64)

    @property
    def continuous(self) -> bool:
        c = self.law.continuous
        return bool(c(self.params)) if callable(c) else bool(c)


def make_law(name: str, **params) -> LawChoice:
    """The law ``name`` with ``params`` (every other parameter at its default), validated.

    Parameters
    ----------
    name : str
        A registered law (``losca laws``).
    **params : float or str
        Parameter values in the declared units (numbers may be given as strings).

    Returns
    -------
    LawChoice

    Raises
    ------
    ScenarioError
        Unknown law or parameter, a value outside its bounds or choices.
    """
    law = get_law(name)
    values = {k: v.default if v.choices else float(v.default) for k, v in law.params.items()}
    for key, value in params.items():
        if key not in law.params:
            raise ScenarioError(f"law {name!r} has no parameter {key!r} (has: {', '.join(law.params) or 'none'})")
        values[key] = law.params[key].value(key, name, value)
    return LawChoice(law, values)


def parse_law(text: str) -> LawChoice:
    """A law from its text form, as the CLI's ``--law`` and ``--laws`` take it.

    Parameters
    ----------
    text : str
        ``name`` or ``name:key=value:key=value`` (e.g. ``biased:beta=0.4:policy=shortest``).

    Returns
    -------
    LawChoice
    """
    name, *pairs = str(text).strip().split(":")
    params = {}
    for pair in pairs:
        if "=" not in pair:
            raise ScenarioError(f"law parameter {pair!r} must read key=value (in {text!r})")
        key, value = (part.strip() for part in pair.split("=", 1))
        if key in params:
            raise ScenarioError(f"law parameter {key!r} is given twice (in {text!r})")
        params[key] = value
    return make_law(name.strip(), **params)


def as_law_choice(law, error: type[LoscaError] = ScenarioError) -> LawChoice:
    """``law`` if it is a :class:`LawChoice`, parsed (:func:`parse_law`) if it is its text; otherwise
    ``error`` naming the argument."""
    if isinstance(law, str):
        return parse_law(law)
    if not isinstance(law, LawChoice):
        raise error(f"law must be a name like 'biased:beta=0.5' or a LawChoice (make_law) (got {type(law).__name__} {law!r})")
    return law


def parse_laws(text: str) -> list[LawChoice]:
    """Several laws from their text form.

    Parameters
    ----------
    text : str
        Comma-separated laws (see :func:`parse_law`); ``all`` is every registered law with its
        defaults. A law given twice with the same values counts once.

    Returns
    -------
    list of LawChoice
    """
    if text.strip() == "all":
        return [make_law(name) for name in law_names()]
    if not text.strip():
        raise ScenarioError("--laws must name at least one law (see `losca laws`)")
    laws: dict[str, LawChoice] = {}
    for position, part in enumerate(text.split(","), 1):
        if not part.strip():
            raise ScenarioError(f"--laws {text!r}: law {position} is empty; separate law names by single commas (see `losca laws`)")
        choice = parse_law(part)
        laws.setdefault(choice.label, choice)
    return list(laws.values())
