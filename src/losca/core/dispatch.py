"""How the kernels reach a law: by a key, resolved at compile time.

The kernels take the law's key (``"name@digest"``) as a string argument and force it to a literal,
so numba compiles (and caches on disk) one specialised kernel per law, with the law's command inlined
into the step: no run-time dispatch. :data:`KERNEL_LAWS` maps each key to what the kernel needs; the
registry in :mod:`losca.flight.laws` fills it. The digest covers the law's source, so an edited law
gets a new key and a fresh compilation instead of a stale cached kernel.

The two call forms are the two kinds of law, and the signature is what makes a law LOS-only:

- ``los``: ``command(t, psi_r, v_r, bearing, stamp, valid, active, params, memory)``
- ``full-info``: ``command(t, psi_r, v_r, turn_rate_max, rel_x, rel_y, obstacle_vx, obstacle_vy,
  active, params, memory)`` (the TRUE relative position and obstacle velocity)

Both return ``(omega_ca [rad/s], new memory)``.
"""

import math
from dataclasses import dataclass

from numba import typeof, types
from numba.core import config
from numba.extending import overload
from numba.np.unsafe.ndarray import to_fixed_tuple

LOS = "los"
FULL_INFO = "full-info"


@dataclass(frozen=True)
class KernelLaw:
    """What the kernel needs of a law: its command, call form, parameter count and initial memory."""

    command: object
    kind: str
    n_params: int
    memory: tuple
    rule: int


KERNEL_LAWS: dict[str, KernelLaw] = {}

MOST_THREATENING, SUM, FIRST_ENGAGED = 0, 1, 2
"""The intruders rules' codes (:attr:`KernelLaw.rule`; named in ``losca.flight.laws.INTRUDER_RULES``)."""


def _resolve(key) -> KernelLaw | None:
    if not isinstance(key, types.StringLiteral):
        return None
    return KERNEL_LAWS[key.literal_value]


def law_command(key, t, x_r, y_r, psi_r, x_o, y_o, psi_o, v_r, v_o, bearing, stamp, valid, active, omega_max, params, memory):
    """The law's command in its own call form (resolved at compile time from the literal ``key``)."""


def law_parameters(key, row):
    """The law's parameter row as the fixed-length tuple its command takes."""


def law_memory(key):
    """The law's initial memory tuple."""


def law_memory_from_row(key, row):
    """A memory stored as a row of floats, back as the tuple the law's command takes."""


def law_rule(key):
    """The code of the law's intruders rule (:data:`MOST_THREATENING`, :data:`SUM`, ...), a compile-time constant."""


@overload(law_command, inline="always")
def _law_command(key, t, x_r, y_r, psi_r, x_o, y_o, psi_o, v_r, v_o, bearing, stamp, valid, active, omega_max, params, memory):
    law = _resolve(key)
    if law is None:
        return None
    command = law.command
    if law.kind == LOS:

        def los(key, t, x_r, y_r, psi_r, x_o, y_o, psi_o, v_r, v_o, bearing, stamp, valid, active, omega_max, params, memory):
            return command(t, psi_r, v_r, bearing, stamp, valid, active, params, memory)

        return los

    def full_info(key, t, x_r, y_r, psi_r, x_o, y_o, psi_o, v_r, v_o, bearing, stamp, valid, active, omega_max, params, memory):
        return command(
            t, psi_r, v_r, omega_max, x_o - x_r, y_o - y_r, v_o * math.cos(psi_o), v_o * math.sin(psi_o), active, params, memory
        )

    return full_info


@overload(law_parameters, inline="always")
def _law_parameters(key, row):
    law = _resolve(key)
    if law is None:
        return None
    n = law.n_params
    if n == 0:
        return lambda key, row: ()
    return lambda key, row: to_fixed_tuple(row, n)


@overload(law_memory)
def _law_memory(key):
    law = _resolve(key)
    if law is None:
        return None
    memory = law.memory
    if not memory:
        return lambda key: ()
    return lambda key: memory


@overload(law_memory_from_row, inline="always")
def _law_memory_from_row(key, row):
    law = _resolve(key)
    if law is None:
        return None
    n = len(law.memory)
    if n == 0:
        return lambda key, row: ()
    return lambda key, row: to_fixed_tuple(row, n)


@overload(law_rule, inline="always")
def _law_rule(key):
    law = _resolve(key)
    if law is None:
        return None
    rule = law.rule
    return lambda key: rule


def specialisation(dispatcher, key: str, *args):
    """The compiled entry point of ``dispatcher`` for the literal law key ``key``, for ``args``' types
    (the full argument list, ``key`` first), compiled (or loaded from the cache) if need be, without
    running it.

    Python loops that call a kernel every step (the 6-DOF loop) and the threads that fly a batch's
    slices call this entry point instead of the dispatcher: numba's literal dispatch costs about 19 ms
    a call from Python, the entry point 1 us.
    """
    wanted = (types.literal(key), *(typeof(a) for a in args[1:]))
    for signature, compiled in dispatcher.overloads.items():
        if tuple(signature) == wanted:
            return compiled.entry_point
    dispatcher.compile(wanted)
    compiled = dispatcher.overloads.get(wanted)
    if compiled is None:
        raise KernelCacheError(
            f"the numba cache {config.CACHE_DIR or '(next to the sources)'} gives another kernel for law {key.split('@')[0]!r} "
            "(most likely saved there by two processes at once); delete that folder: it is rebuilt at the next run"
        )
    return compiled.entry_point


class KernelCacheError(RuntimeError):
    """numba's cache answered a law's kernel with another function's code (see :func:`losca.core.cache_lock`)."""
