"""How the kernels reach a law: inlined in a kernel specialised to it, or through its own compiled step.

The batch kernel takes the law as its first argument in one of two forms, and numba compiles one
kernel per form:

- the law's key (``"name@digest"``), forced to a literal: a kernel specialised to that law, its
  command inlined into the step (no run-time dispatch), compiled (and cached on disk) once per law;
- the address of the law's *step* (:func:`law_address`), a small C callable that numba compiles (and
  caches) per law: one kernel shared by every law calls it at every control step with the inputs of
  both call forms and the law's parameter and memory rows.

The shared kernel spares every law but the first a compilation of its own (seconds, against a fraction
of a second for a step); the specialised one is faster per step (the call through a pointer keeps no
value in a register across it). The digest covers the law's source, so an edited law gets a new key
and a fresh compilation instead of a stale cached one. :data:`KERNEL_LAWS` maps each key to what the
kernels need; the registry in :mod:`losca.flight.laws` fills it; ``losca.flight.engine.fly`` chooses
the form.

The two call forms are the two kinds of law, and the signature is what makes a law LOS-only:

- ``los``: ``command(t, psi_r, v_r, bearing, stamp, valid, active, params, memory)``
- ``full-info``: ``command(t, psi_r, v_r, turn_rate_max, rel_x, rel_y, obstacle_vx, obstacle_vy,
  active, params, memory)`` (the TRUE relative position and obstacle velocity)

Both return ``(omega_ca [rad/s], new memory)``; ``params`` and ``memory`` are tuples of floats.
"""

import math
import pickle
from dataclasses import dataclass

from llvmlite import ir
from numba import carray, cfunc, typeof, types
from numba.core import config
from numba.core.errors import TypingError
from numba.extending import intrinsic, overload
from numba.np.unsafe.ndarray import to_fixed_tuple

LOS = "los"
FULL_INFO = "full-info"


@dataclass(frozen=True)
class KernelLaw:
    """What the kernels need of a law: its command, call form, parameter count and initial memory, and its
    intruders rule (which the kernels read at run time)."""

    command: object
    kind: str
    n_params: int
    memory: tuple
    rule: int


KERNEL_LAWS: dict[str, KernelLaw] = {}

MOST_THREATENING, SUM, FIRST_ENGAGED = 0, 1, 2
"""The intruders rules' codes (:attr:`KernelLaw.rule`; named in ``losca.flight.laws.INTRUDER_RULES``)."""

_F = types.float64
_ROW = types.CPointer(types.float64)
STEP_SIGNATURE = _F(_F, _F, _F, _F, _F, _F, _F, _F, _F, _F, _F, _F, _F, _F, _ROW, _ROW)
"""A law's step: (t, x_r, y_r, psi_r, x_o, y_o, psi_o, v_r, v_o, bearing, stamp, valid, active,
omega_max, parameter row, memory row) -> omega_ca [rad/s]. The memory row ends with the step's status:
0, or 1 once the law's command has raised (a C callable cannot raise; the kernel then raises
:class:`LawStepError`)."""


def _resolve(key) -> KernelLaw | None:
    if not isinstance(key, types.StringLiteral):
        return None
    return KERNEL_LAWS[key.literal_value]


def law_command(law, t, x_r, y_r, psi_r, x_o, y_o, psi_o, v_r, v_o, bearing, stamp, valid, active, omega_max, params, memory):
    """(omega_ca [rad/s], new memory) from the law ``law``: its command inlined in its own call form where
    ``law`` is a literal key (``params`` and ``memory`` tuples), or its step called at the address ``law``
    (:func:`law_address`; ``params`` and ``memory`` its rows, the memory row updated and returned)."""


def law_parameters(law, row):
    """The law's parameter row as its command takes it: a fixed-length tuple (a key) or the row (an address)."""


def law_memory(law, initial):
    """The law's initial memory: its tuple (a key) or a copy of the row ``initial`` (an address)."""


def law_memory_from_row(law, row):
    """A memory stored as a row of floats, as :func:`law_command` takes it: a tuple (a key) or the row itself."""


def law_memory_to_row(law, row, memory):
    """Store a memory that :func:`law_command` returned into ``row`` (a key; an address's memory is the row already)."""


def _literal(law) -> bool:
    return isinstance(law, types.StringLiteral)


@overload(law_command, inline="always")
def _law_command(law, t, x_r, y_r, psi_r, x_o, y_o, psi_o, v_r, v_o, bearing, stamp, valid, active, omega_max, params, memory):
    if isinstance(law, types.Integer):

        def through_step(law, t, x_r, y_r, psi_r, x_o, y_o, psi_o, v_r, v_o, bearing, stamp, valid, active, omega_max, params, memory):
            omega_ca = _call_step(law, t, x_r, y_r, psi_r, x_o, y_o, psi_o, v_r, v_o, bearing, stamp, valid, active, omega_max, params, memory)
            if memory[memory.shape[0] - 1] != 0.0:
                raise LawStepError("the law's command raised an exception in its step")
            return omega_ca, memory

        return through_step
    found = _resolve(law)
    if found is None:
        return None
    command = found.command
    if found.kind == LOS:

        def los(law, t, x_r, y_r, psi_r, x_o, y_o, psi_o, v_r, v_o, bearing, stamp, valid, active, omega_max, params, memory):
            return command(t, psi_r, v_r, bearing, stamp, valid, active, params, memory)

        return los

    def full_info(law, t, x_r, y_r, psi_r, x_o, y_o, psi_o, v_r, v_o, bearing, stamp, valid, active, omega_max, params, memory):
        return command(
            t, psi_r, v_r, omega_max, x_o - x_r, y_o - y_r, v_o * math.cos(psi_o), v_o * math.sin(psi_o), active, params, memory
        )

    return full_info


def _as_tuple(n: int):
    if n == 0:
        return lambda law, row: ()
    return lambda law, row: to_fixed_tuple(row, n)


@overload(law_parameters, inline="always")
def _law_parameters(law, row):
    if isinstance(law, types.Integer):
        return lambda law, row: row
    found = _resolve(law)
    return None if found is None else _as_tuple(found.n_params)


@overload(law_memory, inline="always")
def _law_memory(law, initial):
    if isinstance(law, types.Integer):
        return lambda law, initial: initial.copy()
    found = _resolve(law)
    if found is None:
        return None
    memory = found.memory
    if not memory:
        return lambda law, initial: ()
    return lambda law, initial: memory


@overload(law_memory_from_row, inline="always")
def _law_memory_from_row(law, row):
    if isinstance(law, types.Integer):
        return lambda law, row: row
    found = _resolve(law)
    return None if found is None else _as_tuple(len(found.memory))


@overload(law_memory_to_row, inline="always")
def _law_memory_to_row(law, row, memory):
    if isinstance(law, types.Integer):
        return lambda law, row, memory: None
    if not _literal(law):
        return None
    declared = len(_resolve(law).memory)
    if not isinstance(memory, types.BaseTuple) or len(memory) != declared:
        raise TypingError(f"the law's command returns a memory of type {memory}; it declares {declared} float(s)")
    if declared == 0:
        return lambda law, row, memory: None

    def store(law, row, memory):
        for k in range(len(memory)):
            row[k] = memory[k]

    return store


def _compile_step(key: str):
    law = KERNEL_LAWS[key]
    n, m = law.n_params, len(law.memory)

    @cfunc(STEP_SIGNATURE, cache=True)
    def step(t, x_r, y_r, psi_r, x_o, y_o, psi_o, v_r, v_o, bearing, stamp, valid, active, omega_max, params, memory):
        row = carray(memory, (m + 1,))
        try:
            omega_ca, new = law_command(
                key, t, x_r, y_r, psi_r, x_o, y_o, psi_o, v_r, v_o, bearing, stamp, valid, active, omega_max,
                law_parameters(key, carray(params, (n,))), law_memory_from_row(key, row),
            )  # fmt: skip
        except Exception:
            row[m] = 1.0
            return 0.0
        law_memory_to_row(key, row, new)
        return omega_ca

    return step


_STEPS: dict = {}


def law_address(key: str) -> int:
    """The address of the law ``key``'s compiled step (:data:`STEP_SIGNATURE`), compiled or loaded from
    numba's cache at the first call in a process; the step stays alive for the process."""
    if key not in _STEPS:
        _STEPS[key] = _compile_step(key)
    return _STEPS[key].address


@intrinsic
def _call_step(typingctx, address, t, x_r, y_r, psi_r, x_o, y_o, psi_o, v_r, v_o, bearing, stamp, valid, active, omega_max, params, memory):
    """omega_ca [rad/s] from the law step at ``address``, on the 1-D float64 rows ``params`` and ``memory``
    (unit stride; the step updates ``memory``)."""
    floats = (t, x_r, y_r, psi_r, x_o, y_o, psi_o, v_r, v_o, bearing, stamp, valid, active, omega_max)
    if not all(isinstance(a, types.Array) for a in (params, memory)):
        return None
    signature = _F(address, *(_F,) * len(floats), params, memory)

    def codegen(context, builder, sig, args):
        double = ir.DoubleType()
        function = ir.FunctionType(double, [double] * len(floats) + [double.as_pointer()] * 2)
        pointer = builder.inttoptr(args[0], function.as_pointer())
        rows = [context.make_array(ty)(context, builder, value).data for ty, value in zip(sig.args[-2:], args[-2:])]
        return builder.call(pointer, [*args[1:-2], *rows])

    return signature, codegen


def compiled_entry(dispatcher, *args, literal_first: bool = False):
    """The compiled entry point of ``dispatcher`` for ``args``' types (with ``literal_first``, the first
    argument, a law's key, as a literal: a kernel specialised to that law), compiled (or loaded from the
    cache) if need be, without running it.

    Python loops that call a kernel every step (the 6-DOF loop) and the threads that fly a batch's
    slices call this entry point instead of the dispatcher: numba's dispatch costs microseconds a call
    from Python (19 ms where an argument is forced to a literal), the entry point 1 us.
    """
    wanted = _argument_types(args, literal_first)
    for signature, compiled in dispatcher.overloads.items():
        if tuple(signature) == wanted:
            return compiled.entry_point
    dispatcher.compile(wanted)
    compiled = dispatcher.overloads.get(wanted)
    if compiled is None:
        raise KernelCacheError(
            f"the numba cache {config.CACHE_DIR or '(next to the sources)'} gives another kernel for {dispatcher.py_func.__name__} "
            "(most likely saved there by two processes at once); delete that folder: it is rebuilt at the next run"
        )
    return compiled.entry_point


def _argument_types(args: tuple, literal_first: bool) -> tuple:
    return tuple(types.literal(a) if literal_first and i == 0 else typeof(a) for i, a in enumerate(args))


def entry_at_hand(dispatcher, *args, literal_first: bool = False) -> bool:
    """Whether :func:`compiled_entry` would find ``dispatcher``'s entry point for ``args`` compiled in this
    process or in numba's on-disk cache (its index, read without loading the code), so that it need not
    compile. Where numba's cache is off, or its index (numba's own, unversioned interface) cannot be read
    this way, only this process's overloads count: the answer is then no, never a wrong kernel."""
    wanted = _argument_types(args, literal_first)
    if any(tuple(signature) == wanted for signature in dispatcher.overloads):
        return True
    cache = dispatcher._cache
    try:
        if not cache._enabled:
            return False
        return cache._index_key(wanted, dispatcher.targetctx.codegen()) in cache._cache_file._load_index()
    except (AttributeError, TypeError, OSError, EOFError, pickle.UnpicklingError):
        return False


class LawStepError(RuntimeError):
    """A law's command raised inside its compiled step (:data:`STEP_SIGNATURE`), which cannot pass the
    exception on: ``losca.flight.engine.fly`` flies the batch again through the kernel specialised to
    the law, which raises the law's own exception."""


class CommandNaNError(RuntimeError):
    """A law commanded a turn rate of NaN while switched on, or +inf and -inf against two intruders under the
    intruders rule ``sum`` (the kernels raise it with the rest of the sentence; ``losca.flight.engine.fly``
    answers it with a :class:`~losca.errors.LoscaError` naming the law)."""


class KernelCacheError(RuntimeError):
    """numba's cache answered a kernel with another function's code (see :func:`losca.core.cache_lock`)."""
