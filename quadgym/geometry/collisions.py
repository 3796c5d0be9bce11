"""Sphere contacts with the track's solids, swept along every substep segment, batched.

:func:`contacts` sweeps a sphere of the vehicle radius along each segment (positions as in
:mod:`.events`: ``(S + 1, N, 3)`` or previous/next ``(N, 3)``) against the gate frames
(4 bars per gate), poles, boxes and the ground, and returns per env the kind of the first
contact (on the first substep that touches; within it, the solid nearest to the segment),
the substep, and the minimum clearance (distance from the segment to the nearest solid
minus the radius; negative when the segment enters a solid; clipped above at
``max_clearance_m``, exact below it).

Exact and cheap (docs/racing.md "Events"): the compiled loop of
:func:`.sweep.segment_minima` looks at a solid only where it may come within reach (radius
plus ``max_clearance_m``) of a segment, by lower bounds on the distance, and at the
minimum along the segment only where it can matter.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from quadgym.geometry.batch import TrackBatch
from quadgym.geometry.events import as_substeps
from quadgym.geometry.grid import ClearanceGrid

KINDS = ("none", "gate_frame", "pole", "box", "ground")
NONE, GATE_FRAME, POLE, BOX, GROUND = range(len(KINDS))  # sweep uses the same codes
_NO_GRID = (np.zeros(3), 1.0, np.ones(3, dtype=np.int64), np.zeros(1), 0.0)


class Contacts(NamedTuple):
    """Result of :func:`contacts` (all ``(N,)``)."""

    kind: np.ndarray  # int code into KINDS, NONE (0) without contact
    clearance_m: np.ndarray  # min over the segments of distance - radius (<= 0 on contact)
    substep: np.ndarray  # segment of the first contact, -1 if none

    @property
    def collided(self) -> np.ndarray:
        """``(N,)`` bool."""
        return self.kind != NONE

    def kind_names(self) -> np.ndarray:
        """``(N,)`` str names from KINDS."""
        return np.asarray(KINDS)[self.kind]


def contacts(
    track: TrackBatch,
    positions,
    next_positions=None,
    radius_m: float = 0.0,
    max_clearance_m=0.5,
    exact_clearance: bool = True,
    grid: ClearanceGrid | None = None,
) -> Contacts:
    """Sphere-of-``radius_m`` contacts along the substep segments (module docstring).

    ``max_clearance_m`` is a float or one bound per env ``(N,)``: a caller that keeps a
    running minimum passes it, and solids farther than it from an env are not looked at
    (the clearance returned is clipped there; a negative bound counts as 0).
    ``exact_clearance=False`` keeps the contacts exact but takes the clearance at the
    segment ends (exact there, up to half a segment length too high between them): about
    half the cost, for training. ``grid`` (:func:`~quadgym.geometry.clearance_grid`, valid
    for every env's track) skips the envs it proves far from every solid.
    """
    from quadgym.geometry import sweep  # compiled on first use (numba)

    stack = as_substeps(positions, next_positions)
    n = stack.shape[1]
    reach = radius_m + np.maximum(np.broadcast_to(max_clearance_m, (n,)), 0.0)
    g = _NO_GRID if grid is None else grid.arrays
    best, best_kind = sweep.segment_minima(
        np.ascontiguousarray(stack),
        track.solids,
        np.ascontiguousarray(reach, dtype=np.float64),
        float(radius_m),
        bool(exact_clearance),
        grid is not None,
        *g,
    )
    clearance = best - radius_m
    touching = clearance <= 0.0
    hit_any = touching.any(axis=0)
    first_step = np.where(hit_any, touching.argmax(axis=0), -1)
    kinds = best_kind[np.maximum(first_step, 0), np.arange(n)]
    return Contacts(
        kind=np.where(hit_any, kinds, NONE),
        clearance_m=np.minimum(clearance.min(axis=0), max_clearance_m),
        substep=first_step,
    )
