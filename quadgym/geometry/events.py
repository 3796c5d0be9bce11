"""Exact gate passes, batched over envs and physics substeps.

Positions come either as one segment per env, ``previous (N, 3)`` and ``next (N, 3)``, or as
the stack of every substep's position ``(S + 1, N, 3)`` (start of the control step first),
so a crossing between two control steps is caught on the substep it happens.

* :func:`gate_passes`: env i passes its next gate ``next_gate[i] % G`` when a segment goes
  from ``x < 0`` to ``x >= 0`` in that gate's frame (forward through the plane) and the
  crossing point lies in the opening shrunk by the vehicle radius. Backwards, around, or
  through a later gate is no pass; after a pass the next gate counts up, so one call can
  pass consecutive gates on consecutive substeps.

Contacts with the solids are :func:`quadgym.geometry.collisions.contacts`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from quadgym.geometry.batch import TrackBatch


def as_substeps(previous, next_=None) -> np.ndarray:
    """``(S + 1, N, 3)`` positions from a stack, or from ``previous`` and ``next_`` ``(N, 3)``."""
    if next_ is None:
        stack = np.asarray(previous, dtype=np.float64)
    else:
        stack = np.stack([np.asarray(previous, np.float64), np.asarray(next_, np.float64)])
    if stack.ndim != 3 or stack.shape[0] < 2 or stack.shape[2] != 3:
        raise ValueError(f"positions must be (S + 1 >= 2, N, 3), got {stack.shape}")
    if not np.isfinite(stack).all():
        raise ValueError("positions contain NaN or inf")
    return stack


class GatePasses(NamedTuple):
    """Result of :func:`gate_passes` (all ``(N,)``)."""

    count: np.ndarray  # gates passed in this call
    next_gate: np.ndarray  # updated gate counter (gate index = next_gate % G)
    substep: np.ndarray  # segment index of the first pass, -1 if none


def gate_passes(
    track: TrackBatch, next_gate, positions, next_positions=None, radius_m: float = 0.0
) -> GatePasses:
    """Which envs passed their next gate (module docstring).

    Each env's segments are tested in order against its next gate, which counts up on a
    pass (:func:`.sweep.first_passes`, compiled).

    Args:
        track: the envs' tracks.
        next_gate: ``(N,)`` int counter of gates passed so far (index ``% G``).
        positions: ``(S + 1, N, 3)`` substep positions, or ``(N, 3)`` previous positions
            with ``next_positions`` ``(N, 3)``.
        radius_m: vehicle radius; the opening shrinks by it on every side.
    """
    from quadgym.geometry import sweep  # compiled on first use (numba)

    stack = as_substeps(positions, next_positions)
    n = track.num_envs
    counter = np.array(next_gate, dtype=np.int64, copy=True).reshape(n)
    count, counter, first = sweep.first_passes(
        np.ascontiguousarray(stack), track.gate_table, track.num_gates, counter, float(radius_m)
    )
    return GatePasses(count, counter, first)
