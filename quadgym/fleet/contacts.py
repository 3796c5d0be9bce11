"""Drone-drone contacts: spheres swept over one physics substep (docs/fleets.md "Collisions").

Each drone is a sphere of its vehicle radius (``radius_m``: arm length plus rotor radius is
the sphere that holds the rotors, :func:`vehicle_radius_m`). Over a substep every drone is
taken to move on the straight segment from its start to its end position, so the separation
of a pair is ``|d0 + t (d1 - d0)|`` for ``t`` in [0, 1] (``d`` = relative position). Its
minimum over the segment is the closest approach of two moving points (Ericson, *Real-Time
Collision Detection*, 2005, sec. 5.5.8, moving sphere against moving sphere), so two drones
that cross each other between two samples are still caught. A pair collides when that
minimum is below the sum of the two radii; of all colliding pairs of an env the first is the
one that touches earliest in the substep (ties: the smallest ``(i, j)``, row-major).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from quadgym.fleet.pairs import pair_differences, pair_indices


class Contacts(NamedTuple):
    """Contacts of one substep in N envs of K drones.

    Attributes:
        collided: ``(N,)`` bool, some pair touched during the substep.
        pair: ``(N, 2)`` int ``(i, j)`` with ``i < j``, the first pair to touch; ``(-1, -1)``
            where no pair did.
        time_fraction: ``(N,)`` fraction of the substep in [0, 1] at which ``pair`` first
            touched (0: overlapping at the start); NaN where no pair did.
        colliding: ``(N, K, K)`` bool, upper triangle (``i < j``) marks every touching pair.
        min_separation_m: ``(N,)`` smallest centre distance of any pair over the substep;
            ``inf`` with fewer than two drones.
    """

    collided: np.ndarray
    pair: np.ndarray
    time_fraction: np.ndarray
    colliding: np.ndarray
    min_separation_m: np.ndarray


def vehicle_radius_m(arm_length_m: float, rotor_radius_m: float) -> float:
    """Radius of the sphere around a "+" or "x" quadrotor that holds its rotors."""
    return arm_length_m + rotor_radius_m


def _pair_differences(path, k: int):
    """Per unordered pair ``p = (i, j)``, ``i < j`` (row-major): ``d0`` and ``delta``, each
    three ``(S, N, P)`` components, ``d0 = x_j - x_i`` at a substep's start and ``delta`` its
    change over the substep. ``path`` is ``(S + 1, N, K, 3)``; the pair differences are
    taken once per sample, so a sample shared by two substeps is differenced once."""
    ii, jj = pair_indices(k)
    d = pair_differences(np.moveaxis(path, -1, 0))  # (3, S + 1, N, P)
    d0 = d[:, :-1]
    return ii, jj, d0, d[:, 1:] - d0


def _dot(u, v):
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


def _closest_approach(d0, delta):
    """``(a, b, c, squared distance)`` of the segment ``d0 + t delta``, t in [0, 1], to 0,
    with ``a = |delta|^2``, ``b = d0 . delta``, ``c = |d0|^2``."""
    a, b, c = _dot(delta, delta), _dot(d0, delta), _dot(d0, d0)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(a > 0.0, np.clip(-b / a, 0.0, 1.0), 0.0)
    return a, b, c, np.maximum(c + t * (2.0 * b + t * a), 0.0)


def _contact_time(a, b, c, contact_m):
    """Earliest t in [0, 1] with ``|d0 + t delta| = contact`` (0 when overlapping at t = 0)."""
    c_rel = c - contact_m * contact_m
    disc = np.maximum(b * b - a * c_rel, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_enter = np.where(a > 0.0, (-b - np.sqrt(disc)) / a, 0.0)
    return np.where(c_rel <= 0.0, 0.0, np.clip(t_enter, 0.0, 1.0))


def _radii(radius_m, shape) -> np.ndarray:
    radius = np.broadcast_to(np.asarray(radius_m, dtype=np.float64), shape)
    if not np.all(np.isfinite(radius) & (radius > 0)):
        raise ValueError("radius_m must be finite and > 0")
    return radius


def _no_contacts(n: int, k: int) -> Contacts:
    """Contacts of envs with fewer than two drones: no pair, infinite separation."""
    return Contacts(
        np.zeros(n, dtype=bool),
        np.full((n, 2), -1, dtype=np.int64),
        np.full(n, np.nan),
        np.zeros((n, k, k), dtype=bool),
        np.full(n, np.inf),
    )


def swept_contacts(start_world_m, end_world_m, radius_m) -> Contacts:
    """Contacts of the drones moving from ``start`` to ``end`` over one substep.

    Args:
        start_world_m: ``(N, K, 3)`` positions at the start of the substep (any world frame).
        end_world_m: ``(N, K, 3)`` positions at its end.
        radius_m: sphere radius, a float or ``(N, K)`` per drone (randomized vehicles).
    """
    start = np.asarray(start_world_m, dtype=np.float64)
    end = np.asarray(end_world_m, dtype=np.float64)
    if start.ndim != 3 or start.shape[-1] != 3 or end.shape != start.shape:
        raise ValueError(
            f"start and end must both have shape (N, K, 3), got {start.shape} and {end.shape}"
        )
    return swept_contacts_path(np.stack([start, end]), radius_m)


def pairwise_distance_m(position_world_m) -> np.ndarray:
    """``(N, K, K)`` centre distances of every pair at one instant (0 on the diagonal)."""
    pos = np.asarray(position_world_m, dtype=np.float64)
    d = pos[:, None, :, :] - pos[:, :, None, :]
    return np.sqrt(np.einsum("nijk,nijk->nij", d, d))


def swept_contacts_path(path_world_m, radius_m) -> Contacts:
    """Contacts over a whole control step sampled at its S substeps, in one batched call.

    Args:
        path_world_m: ``(S + 1, N, K, 3)`` positions at the start and after each substep.
        radius_m: as in :func:`swept_contacts` (a float or ``(N, K)``).

    Returns:
        :class:`Contacts` of the first substep with a contact in each env (``pair`` and
        ``colliding`` of that substep); ``time_fraction`` counts over the whole path, so
        ``(s + t) / S`` for a contact at fraction t of substep s; ``min_separation_m`` is the
        minimum over all substeps.
    """
    path = np.asarray(path_world_m, dtype=np.float64)
    if path.ndim != 4 or path.shape[0] < 2 or path.shape[-1] != 3:
        raise ValueError(f"path_world_m must have shape (S + 1, N, K, 3), S >= 1, got {path.shape}")
    steps, (n, k) = path.shape[0] - 1, path.shape[1:3]
    radius = _radii(radius_m, (n, k))
    if k < 2:  # no pair
        return _no_contacts(n, k)
    ii, jj, d0, delta = _pair_differences(path, k)
    contact_m = radius[:, ii] + radius[:, jj]  # (N, P)
    a, b, c, dist2 = _closest_approach(d0, delta)  # (S, N, P) each
    hit = dist2 < contact_m * contact_m
    min_sep = np.sqrt(dist2.min(axis=(0, 2)))
    hit_step = hit.any(axis=2)  # (S, N)
    collided = hit_step.any(axis=0)
    pair = np.full((n, 2), -1, dtype=np.int64)
    time = np.full(n, np.nan)
    colliding = np.zeros((n, k, k), dtype=bool)
    rows = np.flatnonzero(collided)  # contacts are rare: solve only where there are
    if rows.size:
        s = np.argmax(hit_step[:, rows], axis=0)  # the earliest substep with a contact
        h = hit[s, rows]  # (R, P)
        sub = (a[s, rows], b[s, rows], c[s, rows], contact_m[rows])
        t = np.where(h, _contact_time(*sub), np.inf)
        first = np.argmin(t, axis=1)  # the lowest pair index among equal times
        time[rows] = (s + t[np.arange(rows.size), first]) / steps
        pair[rows] = np.stack([ii[first], jj[first]], axis=1)
        colliding[rows[:, None], ii, jj] = h
    return Contacts(collided, pair, time, colliding, min_sep)
