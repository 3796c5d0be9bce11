"""A lower bound on the distance to a track's solids anywhere, from a grid: the broad phase
that lets most envs skip the per-solid checks of a step (docs/racing.md "Events").

:class:`ClearanceGrid` holds, at the nodes of a regular grid around a track, the smallest
signed distance to its solids (gate bars, poles, boxes; the ground is checked apart). A
signed distance is 1-Lipschitz and so is a minimum of them, so at any point ``q``
``d(q) >= d(node) - |q - node|`` for any node; :meth:`ClearanceGrid.lower_bound` takes the
nearest node (clamped to the grid outside it). ``slack_m`` lowers the bound by how far the
solids of the envs' tracks may lie from those the grid was built on (a level-2 perturbation:
:func:`perturbation_slack`), so one grid serves every env.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np

from quadgym.geometry.batch import TrackBatch
from quadgym.geometry.distance import box_sdf, cylinder_sdf
from quadgym.geometry.track import Track

SPACING_M = 0.2  # the bound is loose by at most half a cell diagonal, 0.17 m
MARGIN_M = 3.0  # around the solids; farther out the bound falls with the distance to the grid
CHUNK = 4096  # nodes per evaluation (memory: CHUNK x solids)
EXACT_WITHIN_M = 2.5  # node distances are exact up to here (a query needs <= reach + cell)
ROUNDING_M = 1e-9  # the bound is lowered by this over the rounding of |q - node|


@dataclass(frozen=True, eq=False)
class ClearanceGrid:
    """Signed distance to the nearest solid at the nodes of a grid (module docstring)."""

    origin_m: np.ndarray  # (3,) NED position of node (0, 0, 0)
    spacing_m: float
    shape: tuple[int, int, int]
    distance_m: np.ndarray  # (nx ny nz,) node (i, j, k) at (i ny + j) nz + k
    slack_m: float = 0.0

    def lower_bound(self, points_m: np.ndarray) -> np.ndarray:
        """``(N,)`` lower bound on the smallest signed distance of points ``(N, 3)`` to the
        solids (of every track within ``slack_m`` of the grid's): the nearest node's value
        minus the distance to it (compiled: :func:`~quadgym.geometry.sweep.grid_bound`, what
        the contact loop reads)."""
        from quadgym.geometry import sweep  # compiled on first use (numba)

        points = np.ascontiguousarray(points_m, dtype=np.float64)
        return sweep.grid_bounds(points, *self.arrays)

    @property
    def arrays(self) -> tuple:
        """What the compiled loops read of the grid: origin, spacing, shape, distances, slack."""
        shape = np.asarray(self.shape, dtype=np.int64)
        return (self.origin_m, float(self.spacing_m), shape, self.distance_m, float(self.slack_m))

    def with_slack(self, slack_m: float) -> ClearanceGrid:
        """The grid for tracks whose solids lie within ``slack_m`` of this one's."""
        return replace(self, slack_m=slack_m)


def _solid_distance(batch: TrackBatch, nodes: np.ndarray) -> np.ndarray:
    """A lower bound ``(K,)`` on the smallest signed distance of points ``(K, 3)`` to env 0's
    solids: exact within ``EXACT_WITHIN_M`` of a solid's bounding sphere, beyond it the
    distance to that sphere (every bound a query needs is far below)."""
    centers, rots, halves, _ = batch.solid_boxes
    spheres = [(centers[0], np.linalg.norm(halves[0], axis=-1))]
    xy, rad, hgt = batch.pole_xy_m[0], batch.pole_radius_m[0], batch.pole_height_m[0]
    pole_c = np.column_stack([xy, -hgt / 2])
    spheres.append((pole_c, np.hypot(rad, hgt / 2)))
    c = np.concatenate([s[0] for s in spheres])
    r = np.concatenate([s[1] for s in spheres])
    d = np.linalg.norm(nodes[:, None] - c, axis=-1) - r  # (K, M + P) sphere bounds
    m = centers.shape[1]
    k, j = np.nonzero(d[:, :m] < EXACT_WITHIN_M)
    local = np.einsum("kji,kj->ki", rots[0, j], nodes[k] - centers[0, j])
    d[k, j] = box_sdf(local, halves[0, j])
    k, j = np.nonzero(d[:, m:] < EXACT_WITHIN_M)
    d[k, m + j] = cylinder_sdf(nodes[k], xy[j], rad[j], hgt[j])
    return d.min(axis=1, initial=np.inf)


@lru_cache(maxsize=16)
def clearance_grid(track: Track, spacing_m: float = SPACING_M) -> ClearanceGrid:
    """The grid of ``track`` (cached per track): nodes every ``spacing_m`` over the box
    holding its solids, ``MARGIN_M`` beyond it (and down to the ground)."""
    batch = TrackBatch.from_track(track)
    centers, _, halves, _ = batch.solid_boxes
    reach = np.linalg.norm(halves[0], axis=-1)[:, None]  # a box lies within this of its centre
    lows = [centers[0] - reach]
    highs = [centers[0] + reach]
    if batch.pole_xy_m.shape[1]:
        xy, r, h = batch.pole_xy_m[0], batch.pole_radius_m[0][:, None], batch.pole_height_m[0]
        lows.append(np.column_stack([xy - r, -h]))
        highs.append(np.column_stack([xy + r, np.zeros_like(h)]))
    low = np.min(np.concatenate(lows), axis=0) - MARGIN_M
    high = np.minimum(np.max(np.concatenate(highs), axis=0) + MARGIN_M, [np.inf, np.inf, 0.0])
    shape = tuple(int(math.ceil((hi - lo) / spacing_m)) + 1 for lo, hi in zip(low, high))
    axes = [low[a] + spacing_m * np.arange(shape[a]) for a in range(3)]
    nodes = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    values = np.concatenate(
        [_solid_distance(batch, nodes[i : i + CHUNK]) for i in range(0, len(nodes), CHUNK)]
    )
    return ClearanceGrid(low, spacing_m, shape, values)


def perturbation_slack(
    batch: TrackBatch, gate_position_m, gate_yaw_rad: float, obstacle_m
) -> float:
    """How far a level-2 perturbation (:func:`~quadgym.geometry.perturb`) can move a solid's
    point: a gate's centre by ``|gate_position_m|``, plus its yaw turning a frame point at
    most ``gate_bound_m`` from the centre by that times the angle; an obstacle by
    ``|obstacle_m|``."""
    bound = float(np.max(batch.gate_bound_m, initial=0.0))
    gate = float(np.linalg.norm(gate_position_m)) + abs(gate_yaw_rad) * bound
    return max(gate, float(np.linalg.norm(obstacle_m)))
