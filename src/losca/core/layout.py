"""Layouts of the flat rows the kernels read: each declared once, by the module that owns it.

A layout is a named tuple of indices, ``UAV = layout("Uav", "task speed ...")``; kernels index their
tuples by attribute (``uav[UAV.speed]``, folded to a constant by numba), and the lowering fills a row
by name (:func:`pack`), so no slot is ever numbered by hand.
"""

from collections import namedtuple

import numpy as np


def layout(name, fields):
    """Indices 0, 1, ... of ``fields`` (a space-separated string) as an instance of a named tuple."""
    names = fields.split()
    return namedtuple(name, names)(*range(len(names)))


def pack(group, values):
    """A float64 row (or rows, when values are arrays) of ``group`` from a mapping name -> value.

    Every field must be given exactly once; a missing or unknown name is a programming error.
    """
    names = group._fields
    if set(values) != set(names):
        missing = sorted(set(names) - set(values))
        extra = sorted(set(values) - set(names))
        raise KeyError(f"{type(group).__name__}: missing {missing}, unknown {extra}")
    columns = np.broadcast_arrays(*[np.asarray(values[name], dtype=np.float64) for name in names])
    return np.ascontiguousarray(np.stack(columns, axis=-1))
