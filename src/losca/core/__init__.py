"""Numeric core: numba kernels on floats and flat arrays, no validation.

Everything above this package (``losca.flight``, the evaluation and theory layers, the CLI) validates its input and then
calls these functions. Nothing here imports plotting, CLI or configuration code.
"""
