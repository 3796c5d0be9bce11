"""Index tables of the unordered drone pairs of a fleet, built once per fleet size K."""

from __future__ import annotations

from functools import lru_cache

import numpy as np


@lru_cache(maxsize=32)
def pair_indices(k: int) -> tuple[np.ndarray, np.ndarray]:
    """``(i, j)`` of every pair ``i < j`` in row-major order, each ``(K (K - 1) / 2,)``."""
    ii, jj = np.triu_indices(k, 1)
    ii.flags.writeable = False
    jj.flags.writeable = False
    return ii, jj


@lru_cache(maxsize=32)
def pair_incidence(k: int) -> tuple[np.ndarray, np.ndarray]:
    """``(P, K)`` one-hot matrices of the pairs' first and second drones: ``values @ M``
    sums a per-pair ``(N, P)`` quantity onto each drone."""
    ii, jj = pair_indices(k)
    rows = np.arange(ii.size)
    first, second = np.zeros((ii.size, k)), np.zeros((ii.size, k))
    first[rows, ii] = 1.0
    second[rows, jj] = 1.0
    first.flags.writeable = False
    second.flags.writeable = False
    return first, second


@lru_cache(maxsize=32)
def _difference_matrix(k: int) -> np.ndarray:
    """``(K, P)``: +1 at each pair's second drone, -1 at its first."""
    first, second = pair_incidence(k)
    diff = (second - first).T.copy()
    diff.flags.writeable = False
    return diff


def pair_differences(values: np.ndarray) -> np.ndarray:
    """``(..., P)``: ``values[..., j] - values[..., i]`` for every pair ``(i, j)``, ``i < j``
    (row-major), of ``values`` ``(..., K)``.

    Computed as one matrix product with a +1/-1 incidence matrix: each column has two
    nonzero entries of magnitude 1, so every product and sum is exact but the subtraction,
    and the result equals the gathered difference bit for bit, several times faster than
    gathering along the last axis. A non-finite value would spread to every pair of its row
    through ``0 * inf``, so such rows are gathered instead: a NaN stays in its own pairs
    (a finite sum of all values rules them out in one reduction).
    """
    values = np.asarray(values, dtype=np.float64)
    with np.errstate(invalid="ignore"):  # 0 * inf in a non-finite row, regathered below
        d = values @ _difference_matrix(values.shape[-1])
    if np.isfinite(values.sum()):  # one cheap reduction; the per-row test only when needed
        return d
    bad = ~np.isfinite(values).all(axis=-1)
    ii, jj = pair_indices(values.shape[-1])
    rows = values[bad]
    d[bad] = rows[:, jj] - rows[:, ii]
    return d
