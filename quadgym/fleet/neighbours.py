"""Each drone's k nearest neighbours in a stable, relabelling-invariant order (docs/fleets.md).

A shared policy over the drones of a fleet needs the others as a fixed-size input whose order
depends only on the geometry, never on which drone is called ``drone_3`` (the
nearest-neighbour encoding of QuadSwarm: Huang et al., "QuadSwarm", 2023, and Batra et al.,
"Decentralized Control of Quadrotor Swarms with End-to-end Deep RL", CoRL 2021). Neighbours
are sorted by distance; exact ties are broken by the relative position, then the relative
velocity, compared component by component (x, y, z), so the order is a function of the
configuration alone. Two neighbours tied on all of these are indistinguishable and give
identical rows. With fewer than k others (``K - 1 < k``) the remaining rows are padding,
flagged by ``valid``.
"""

from __future__ import annotations

from functools import lru_cache
from typing import NamedTuple

import numpy as np

from quadgym.fleet.pairs import pair_differences, pair_indices

FEATURE_DIM = 6  # relative position (3) then relative velocity (3)


class Neighbours(NamedTuple):
    """The k nearest neighbours of every drone of N envs of K drones.

    Attributes:
        features: ``(N, K, k, 6)``: row ``m`` of drone ``i`` is ``p_j - p_i`` then
            ``v_j - v_i`` of its m-th nearest neighbour j (frames as given); padding rows
            hold ``pad_value``.
        valid: ``(N, K, k)`` bool, False on padding rows.
        index: ``(N, K, k)`` int, the neighbour's label j (-1 on padding): for metrics and
            debugging, never for a policy's input (it is not relabelling-invariant).
        distance_m: ``(N, K, k)`` centre distances (``inf`` on padding).
    """

    features: np.ndarray
    valid: np.ndarray
    index: np.ndarray
    distance_m: np.ndarray


def _relative(values, others, n, i) -> np.ndarray:
    """``(len(n), K - 1, 3)``: ``values[n, j] - values[n, i]`` for every other j."""
    return values[n[:, None], others[i]] - values[n, i][:, None, :]


def _take_last(values, index) -> np.ndarray:
    """``take_along_axis(values, index, axis=-1)`` by flat indices (several times faster on
    these short rows)."""
    width = values.shape[-1]
    offset = np.arange(0, values.size, width).reshape(*index.shape[:-1], 1)
    return np.take(values.reshape(-1), index + offset)


def _sort_order(pos, vel, others, dist, take: int) -> np.ndarray:
    """Ranks ``(N, K, take)`` into ``others`` of each drone's ``take`` nearest, ordered by
    (distance, dx, dy, dz, dvx, dvy, dvz).

    A plain sort on distance decides almost every row; only rows with an exact distance tie
    among the ranks that matter (a symmetric layout), or a non-finite distance there (whose
    order the sort leaves open), are sorted again on all seven keys, so the result never
    depends on the labels.
    """
    order = np.argsort(dist, axis=-1)  # unstable is fine: ties are sorted again below
    ranked = _take_last(dist, order[..., : take + 1])
    # Non-finite distances (>= 0, so +inf or NaN) sort last: the last rank shows them all.
    tied = ~np.isfinite(ranked[..., -1])
    for m in range(ranked.shape[-1] - 1):  # column by column: faster than any(axis=-1)
        tied |= ranked[..., m + 1] == ranked[..., m]
    if tied.any():
        n, i = np.nonzero(tied)
        rel_pos, rel_vel = _relative(pos, others, n, i), _relative(vel, others, n, i)
        keys = [rel_vel[..., c] for c in (2, 1, 0)] + [rel_pos[..., c] for c in (2, 1, 0)]
        order[n, i] = np.lexsort([*keys, dist[n, i]], axis=-1)  # the last key is primary
    return order[..., :take]


@lru_cache(maxsize=32)
def _others(num: int) -> tuple[np.ndarray, np.ndarray]:
    """``(others, pair)``, both ``(K, K - 1)``: the labels j != i in increasing order, and
    the index of the unordered pair (i, j) in :func:`quadgym.fleet.pairs.pair_indices`."""
    others = np.array([[j for j in range(num) if j != i] for i in range(num)], dtype=np.int64)
    others = others.reshape(num, num - 1)
    ii, jj = pair_indices(num)
    index = np.full((num, num), -1, dtype=np.int64)
    index[ii, jj] = index[jj, ii] = np.arange(ii.size)
    pair = index[np.arange(num)[:, None], others]
    others.flags.writeable = pair.flags.writeable = False
    return others, pair


def _distances(pos) -> tuple[np.ndarray, np.ndarray]:
    """``(others, dist)``: ``others`` ``(K, K - 1)`` the labels j != i in increasing order,
    ``dist`` ``(N, K, K - 1)`` the distance from i to each, one value per unordered pair, so
    (i, j) and (j, i) agree bit for bit."""
    others, pair = _others(pos.shape[1])
    d = pair_differences(np.moveaxis(pos, -1, 0))  # (3, N, P)
    return others, np.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])[:, pair]


def nearest_distance_m(position_m) -> np.ndarray:
    """``(N, K)``: each drone's centre distance to its nearest other (``inf`` alone)."""
    pos = np.asarray(position_m, dtype=np.float64)
    if pos.shape[1] < 2:
        return np.full(pos.shape[:2], np.inf)
    return _distances(pos)[1].min(axis=-1)


def nearest_neighbours(
    position_m, velocity_m_s, k: int, pad_value: float = 0.0, max_range_m: float = np.inf
) -> Neighbours:
    """The ``k`` nearest neighbours of every drone, relative position and velocity.

    Args:
        position_m: ``(N, K, 3)`` positions, any common frame (the world frame, usually).
        velocity_m_s: ``(N, K, 3)`` velocities in the same frame.
        k: number of neighbour rows per drone, >= 1 (padded where ``K - 1 < k``).
        pad_value: value of every feature of a padding row.
        max_range_m: neighbours farther than this are padding too (sensing range).
    """
    pos = np.asarray(position_m, dtype=np.float64)
    vel = np.asarray(velocity_m_s, dtype=np.float64)
    if pos.ndim != 3 or pos.shape[-1] != 3 or vel.shape != pos.shape:
        raise ValueError(
            f"position_m and velocity_m_s must both have shape (N, K, 3), "
            f"got {pos.shape} and {vel.shape}"
        )
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 1:
        raise ValueError(f"k must be an integer >= 1, got {k!r}")
    n, num = pos.shape[:2]
    if num < 2:  # nobody to see: every row is padding
        return Neighbours(
            np.full((n, num, k, FEATURE_DIM), float(pad_value)),
            np.zeros((n, num, k), dtype=bool),
            np.full((n, num, k), -1, dtype=np.int64),
            np.full((n, num, k), np.inf),
        )
    others, dist = _distances(pos)
    take = min(k, num - 1)
    rank = _sort_order(pos, vel, others, dist, take)
    order = others[np.arange(num)[:, None], rank]  # neighbour labels
    flat = order + num * np.arange(n)[:, None, None]
    own = np.concatenate([pos, vel], axis=-1)  # (N, K, 6)
    rows = np.take(own.reshape(-1, FEATURE_DIM), flat, axis=0) - own[:, :, None, :]
    near = _take_last(dist, rank)
    if take == k:  # no padding rows
        features, distance, index = rows, near, order
    else:
        features = np.full((n, num, k, FEATURE_DIM), pad_value, dtype=np.float64)
        features[:, :, :take] = rows
        distance = np.full((n, num, k), np.inf)
        distance[:, :, :take] = near
        index = np.full((n, num, k), -1, dtype=np.int64)
        index[:, :, :take] = order
    # Beyond the sensing range is padding as well; a NaN distance stays visible (valid, NaN).
    valid = (index >= 0) & ~(distance > max_range_m)
    if not valid[:, :, :take].all():
        features[~valid] = pad_value
        index[~valid] = -1
        distance[~valid] = np.inf
    return Neighbours(features, valid, index, distance)
