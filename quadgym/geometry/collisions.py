"""Sphere contacts with the track's solids, swept along every substep segment, batched.

:func:`contacts` sweeps a sphere of the vehicle radius along each segment (positions as in
:mod:`.events`: ``(S + 1, N, 3)`` or previous/next ``(N, 3)``) against the gate frames
(4 bars per gate), poles, boxes and the ground, and returns per env the kind of the first
contact (on the first substep that touches; within it, the solid nearest to the segment),
the substep, and the minimum clearance (distance from the segment to the nearest solid
minus the radius; negative when the segment enters a solid; clipped above at
``max_clearance_m``, exact below it).

Exact and cheap (docs/racing.md "Events"): the broad phase (:mod:`.broadphase`) keeps the
(segment, solid) pairs that may come within reach (radius plus ``max_clearance_m``), from
lower bounds on the distance, and gives their signed distances at both ends. Those give an
upper bound ``min(d0, d1)`` and, the signed distance being 1-Lipschitz, a lower bound
``(d0 + d1 - L) / 2`` on the minimum over the segment of length L. Convexity along the
segment settles most pairs from the ends alone: a distance rising just after the start has
its minimum at the start, one falling just before the end at the end (to ``END_STEP * L``).
Of the rest (a closest approach inside the segment), only pairs whose lower bound beats the
segment's best upper bound can hold its minimum; those alone get it exactly by the
bracketing search of :func:`.distance.min_along_segments`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from quadgym.geometry.batch import TrackBatch
from quadgym.geometry.broadphase import (
    Pairs,
    Path,
    bar_pairs,
    box_pairs,
    env_balls,
    make_path,
    pole_pairs,
)
from quadgym.geometry.distance import min_along_segments
from quadgym.geometry.events import as_substeps
from quadgym.geometry.grid import ClearanceGrid

KINDS = ("none", "gate_frame", "pole", "box", "ground")
NONE, GATE_FRAME, POLE, BOX, GROUND = range(len(KINDS))  # broadphase uses the same codes
END_STEP = 1e-7  # fraction of a segment probed at its ends (the minimum there is exact to it)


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


def _pair_minima(fam: Pairs, length, best, radius_m, exact: bool) -> np.ndarray:
    """Per pair ``(K,)``: over its solids, the exact minimum where it may be its segment's
    minimum (``exact``) or may decide a contact with a sphere of ``radius_m`` (not
    ``exact``), else an upper bound not below the segment's minimum (module docstring)."""
    d0, d1 = fam.d0, fam.d1
    value = np.minimum(d0, d1)
    lower = 0.5 * (d0 + d1 - length[fam.seg])
    if exact:  # only pairs whose lower bound beats the segment's best may hold its minimum
        b, k = np.nonzero(lower < best[fam.seg])
    else:  # contact undecided by the bounds
        b, k = np.nonzero((lower <= radius_m) & (value > radius_m))
    if b.size == 0:
        return value.min(axis=0)
    # convex along the segment: rising just after the start = minimum at the start (to
    # END_STEP * L), falling just before the end = minimum at the end
    q0, q1, params = fam.points(b, k)
    step = END_STEP * (q1 - q0)
    rising = fam.sdf(q0 + step, *params) >= d0[b, k]
    falling = ~rising & (fam.sdf(q1 - step, *params) >= d1[b, k])
    value[b, k] = np.where(rising, d0[b, k], np.where(falling, d1[b, k], value[b, k]))
    inner = ~(rising | falling)  # the minimum inside the segment: bracketed
    if inner.any():
        samples = tuple(a[inner, None] for a in params)  # broadcast over the samples
        value[b[inner], k[inner]], _ = min_along_segments(
            lambda q: fam.sdf(q, *samples), q0[inner], q1[inner]
        )
    return value.min(axis=0)


def _segment_min(out, seg, values) -> None:
    """``out[seg] = min(out[seg], values)`` per segment; ``seg`` sorted (pairs come so)."""
    if seg.size == 0:
        return
    starts = np.flatnonzero(np.concatenate([[True], seg[1:] != seg[:-1]]))
    where = seg[starts]
    out[where] = np.minimum(out[where], np.minimum.reduceat(values, starts))


def _segment_minima(families, length, ground, radius_m: float, exact: bool):
    """Per segment: the smallest signed distance and the kind holding it (ground included)."""
    upper = ground.copy()
    for fam in families:
        _segment_min(upper, fam.seg, np.minimum(fam.d0, fam.d1).min(axis=0))
    values = [_pair_minima(fam, length, upper, radius_m, exact) for fam in families]
    best, best_kind = ground.copy(), np.full(ground.size, GROUND)
    for fam, value in zip(families, values):
        _segment_min(best, fam.seg, value)
    for fam, value in zip(families, values):
        best_kind[fam.seg[value <= best[fam.seg]]] = fam.kind
    return best, best_kind


def _near_envs(grid, center, bound, reach) -> np.ndarray | None:
    """The envs whose ball may come within reach of a solid by ``grid``'s bound (None: all)."""
    if grid is None:
        return None
    near = grid.lower_bound(center) - bound <= reach
    return None if near.all() else np.flatnonzero(near)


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
    stack = as_substeps(positions, next_positions)
    steps, n = stack.shape[0] - 1, stack.shape[1]
    reach = radius_m + np.maximum(max_clearance_m, 0.0)
    ground = -np.maximum(stack[:-1, :, 2], stack[1:, :, 2])  # (S, N) lowest altitude
    xyz = np.ascontiguousarray(np.moveaxis(stack, -1, 0))
    center, bound = env_balls(xyz)
    envs = _near_envs(grid, center, bound, reach)
    best, best_kind = ground.ravel(), np.full(steps * n, GROUND)
    if envs is None:
        path = make_path(stack, xyz, center, bound)
        best, best_kind = _check(track, path, reach, best, radius_m, exact_clearance)
    elif envs.size:
        sub = make_path(stack[:, envs], xyz[..., envs], center[envs], bound[envs], envs)
        far = reach if np.ndim(reach) == 0 else reach[envs]
        got = _check(track, sub, far, ground[:, envs].ravel(), radius_m, exact_clearance)
        best, best_kind = best.copy(), best_kind
        best.reshape(steps, n)[:, envs] = got[0].reshape(steps, -1)
        best_kind.reshape(steps, n)[:, envs] = got[1].reshape(steps, -1)
    clearance = (best - radius_m).reshape(steps, n)
    touching = clearance <= 0.0
    hit_any = touching.any(axis=0)
    first_step = np.where(hit_any, touching.argmax(axis=0), -1)
    kinds = best_kind.reshape(steps, n)[np.maximum(first_step, 0), np.arange(n)]
    return Contacts(
        kind=np.where(hit_any, kinds, NONE),
        clearance_m=np.minimum(clearance.min(axis=0), max_clearance_m),
        substep=first_step,
    )


def _check(track: TrackBatch, path: Path, reach, ground, radius_m: float, exact: bool):
    """Per segment of ``path``: the smallest signed distance and its kind (ground included)."""
    families = [f(track, path, reach) for f in (bar_pairs, box_pairs, pole_pairs)]
    families = [fam for fam in families if fam is not None]
    if not families:
        return ground.copy(), np.full(ground.size, GROUND)
    return _segment_minima(families, 2.0 * path.half_length, ground, radius_m, exact)
