"""Seed derivation, in one place: every draw comes from ``SeedSequence(seed, spawn_key=key)``."""

from __future__ import annotations

import numpy as np

from .errors import check_integer

__all__ = ["BOOTSTRAP_KEY", "generator"]

BOOTSTRAP_KEY = 0xB007
"""First spawn-key entry of every bootstrap stream (shards use their index alone)."""


def generator(seed: int, *key: int) -> np.random.Generator:
    """The generator of stream ``key`` of ``seed``: shard j is ``generator(seed, j)``, a bootstrap
    ``generator(seed, BOOTSTRAP_KEY, ...)``.

    Parameters
    ----------
    seed : int
        The campaign's seed (>= 0).
    *key : int
        The stream's spawn key.

    Returns
    -------
    numpy.random.Generator
    """
    return np.random.default_rng(np.random.SeedSequence(check_integer("seed", seed, 0), spawn_key=key))
