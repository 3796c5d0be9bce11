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

from quadgym.geometry.batch import GT, TrackBatch

PLANE_ROWS = GT["cz"] + 1  # the table rows a gate's plane needs: R and the centre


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


def to_gate_frame(t: np.ndarray, xyz) -> list[np.ndarray]:
    """``R^T (p - c)``: points ``xyz`` ``(3, ..., A)`` (world) in the gate frame of the
    :attr:`TrackBatch.gate_table` columns ``t`` ``(rows, A)``, as 3 components."""
    return [gate_axis(t, xyz, i) for i in range(3)]


def gate_axis(t: np.ndarray, xyz, i: int) -> np.ndarray:
    """Component ``i`` of :func:`to_gate_frame`: ``sum_j R[j, i] (p_j - c_j)``, in that order
    (as a row vector times R); ``i = 0`` is the signed distance to the gate plane."""
    c, r = GT["cx"], 3 * i  # column i of R: rows 3 i .. 3 i + 2
    return t[r] * (xyz[0] - t[c]) + t[r + 1] * (xyz[1] - t[c + 1]) + t[r + 2] * (xyz[2] - t[c + 2])


def _first_pass(table, column, xyz, begin, radius_m: float) -> np.ndarray:
    """Per env ``(A,)``: the first segment from ``begin`` on that passes the gate in
    ``column`` of :attr:`TrackBatch.gate_table`, or -1; ``xyz`` ``(3, S + 1, A)``. Only
    the envs that cross the gate's plane forward are placed in its opening."""
    out = np.full(column.shape, -1, dtype=np.int64)
    x = gate_axis(np.take(table[:PLANE_ROWS], column, axis=1), xyz, 0)  # (S + 1, A)
    x0, x1 = x[:-1], x[1:]
    forward = (x0 < 0.0) & (x1 >= 0.0) & (np.arange(x0.shape[0])[:, None] >= begin)
    crossing = np.flatnonzero(forward.any(axis=0))
    if crossing.size == 0:
        return out
    t = np.take(table, column[crossing], axis=1)
    forward, x0, x1 = forward[:, crossing], x0[:, crossing], x1[:, crossing]
    points = xyz[..., crossing]
    s = np.where(forward, -x0 / np.where(forward, x1 - x0, 1.0), 0.0)
    y, z = (gate_axis(t, points, i) for i in (1, 2))
    y, z = (c[:-1] + s * (c[1:] - c[:-1]) for c in (y, z))  # where it crosses the plane
    half_w, half_h = t[GT["half_width"]] - radius_m, t[GT["half_height"]] - radius_m
    passed = forward & (np.abs(y) <= half_w) & (np.abs(z) <= half_h)
    out[crossing] = np.where(passed.any(axis=0), passed.argmax(axis=0), -1)
    return out


def gate_passes(
    track: TrackBatch, next_gate, positions, next_positions=None, radius_m: float = 0.0
) -> GatePasses:
    """Which envs passed their next gate (module docstring).

    Only each env's next gate is tested, on all its segments at once; the few envs that
    pass it before their last segment test the gate after it on the segments left.

    Args:
        track: the envs' tracks.
        next_gate: ``(N,)`` int counter of gates passed so far (index ``% G``).
        positions: ``(S + 1, N, 3)`` substep positions, or ``(N, 3)`` previous positions
            with ``next_positions`` ``(N, 3)``.
        radius_m: vehicle radius; the opening shrinks by it on every side.
    """
    stack = as_substeps(positions, next_positions)
    n, g, steps = track.num_envs, track.num_gates, stack.shape[0] - 1
    xyz = np.ascontiguousarray(np.moveaxis(stack, -1, 0))  # (3, S + 1, N)
    counter = np.array(next_gate, dtype=np.int64, copy=True).reshape(n)
    count = np.zeros(n, dtype=np.int64)
    first = np.full(n, -1, dtype=np.int64)
    envs, begin = np.arange(n), np.zeros(n, dtype=np.int64)  # to test from segment begin on
    while envs.size:
        column = envs * g + counter[envs] % g
        points = xyz if envs.size == n else xyz[..., envs]
        k = _first_pass(track.gate_table, column, points, begin, radius_m)
        passed = k >= 0
        envs, k = envs[passed], k[passed]
        counter[envs] += 1
        count[envs] += 1
        first[envs] = np.where(first[envs] < 0, k, first[envs])
        begin = k + 1
        keep = begin < steps
        envs, begin = envs[keep], begin[keep]
    return GatePasses(count, counter, first)
