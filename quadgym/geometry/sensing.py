"""What the vehicle can sense of the track: range rays, next gates, nearest obstacles.

All batched over N envs; ``rotation_body`` ``(N, 3, 3)`` is the body-to-world rotation R of
docs/model.md (``p_world = R p_body``), so a world vector v reads ``R^T v`` in the body
frame. :func:`next_gates_body` and :func:`nearest_obstacles_body` also take R as its 9
row-major entries ``(N,)`` each (:func:`quadgym.tasks.core.rotation_rows`, what a task step
has at hand).

* :func:`range_sensor`: K rays from the body origin along fixed body-frame directions;
  distance to the first solid (gate bars, poles, boxes, the ground) clipped to
  ``max_range_m``. Closed forms: slabs for boxes (Kay and Kajiya, SIGGRAPH 1986), the
  quadratic of a ray and a vertical cylinder plus its top disk, the ground plane.
* :func:`next_gates_body`: centre and normal (pass direction) of the next ``count`` gates in
  the body frame.
* :func:`nearest_obstacles_body`: vector to the closest surface point of the ``count``
  nearest poles and boxes, in the body frame, with the distance.

The last two are compiled loops over the envs (:mod:`.nearby`); :func:`next_gate_rows` and
:func:`nearest_obstacle_rows` give their rows env last, as the race observation reads them.
"""

from __future__ import annotations

import numpy as np

from quadgym.geometry.batch import TrackBatch

_TINY = 1e-12


def _safe(d):
    return np.where(np.abs(d) < _TINY, np.where(d < 0, -_TINY, _TINY), d)


def _env_min(n: int, env: np.ndarray, t: np.ndarray) -> np.ndarray:
    """``(N, K)``: per env the smallest row of ``t`` ``(P, K)`` (``env`` sorted; inf if none)."""
    out = np.full((n, t.shape[1]), np.inf)
    if env.size:
        starts = np.flatnonzero(np.concatenate([[True], env[1:] != env[:-1]]))
        out[env[starts]] = np.minimum.reduceat(t, starts, axis=0)
    return out


def _slab(o, d, half) -> np.ndarray:
    """Entry distance of rays ``o + t d`` into boxes ``|x| <= half`` (all ``(..., 3)``, the
    box frame); 0 from inside, inf when missed (Kay and Kajiya's slabs)."""
    inv = 1.0 / _safe(d)
    t1, t2 = (-half - o) * inv, (half - o) * inv
    lo, hi = np.minimum(t1, t2), np.maximum(t1, t2)
    t_near = np.maximum(np.maximum(lo[..., 0], lo[..., 1]), lo[..., 2])
    t_far = np.minimum(np.minimum(hi[..., 0], hi[..., 1]), hi[..., 2])
    hit = t_far >= np.maximum(t_near, 0.0)
    return np.where(hit, np.maximum(t_near, 0.0), np.inf)


def _in_range(centers, bound, origin, max_range_m):
    """``(env, obj)`` pairs, env-sorted, whose bounding sphere starts within the range."""
    d = centers - origin[:, None]
    dist = np.sqrt((d * d).sum(-1))
    return np.nonzero(dist - bound <= max_range_m)


def _ray_bars(origin, dirs, track: TrackBatch, max_range_m) -> np.ndarray:
    """Hit distance ``(N, K)`` to the nearest gate bar, rays taken into each gate's frame;
    only the rays that enter a gate's outer box are tested against its 4 bars."""
    env, gate = _in_range(track.gate_center_m, track.gate_bound_m, origin, max_range_m)
    rot = track.gate_rotation[env, gate]
    o = np.matmul((origin[env] - track.gate_center_m[env, gate])[:, None], rot)  # (P, 1, 3)
    d = np.matmul(dirs[env], rot)  # (P, K, 3): R^T d as rows
    hw, hh = (track.gate_half_opening_m[env, gate, i] for i in (0, 1))
    fw, hd = track.gate_frame_width_m[env, gate], track.gate_depth_m[env, gate] / 2
    outer = np.stack([hd, hw + fw, hh + fw], axis=-1)[:, None]  # (P, 1, 3)
    pair, ray = np.nonzero(_slab(o, d, outer) < max_range_m)
    bar_c, bar_h = (a[env[pair], gate[pair]] for a in track.gate_bars)  # (Q, 4, 3)
    t_bar = _slab(o[pair] - bar_c, d[pair, ray][:, None], bar_h).min(axis=-1)
    t = np.full(d.shape[:2], np.inf)
    t[pair, ray] = t_bar
    return _env_min(origin.shape[0], env, t)


def _ray_boxes(origin, dirs, track: TrackBatch, max_range_m) -> np.ndarray:
    """Hit distance ``(N, K)`` to the nearest obstacle box."""
    bound = np.linalg.norm(track.box_half_m, axis=-1)
    env, box = _in_range(track.box_center_m, bound, origin, max_range_m)
    rot = track.box_rotation[env, box]
    o = np.matmul((origin[env] - track.box_center_m[env, box])[:, None], rot)  # (P, 1, 3)
    t = _slab(o, np.matmul(dirs[env], rot), track.box_half_m[env, box][:, None])
    return _env_min(origin.shape[0], env, t)


def _ray_poles(origin, dirs, track: TrackBatch, max_range_m) -> np.ndarray:
    """Hit distance ``(N, K)`` to the nearest pole (side or top disk; inf if none)."""
    flat = np.concatenate([track.pole_xy_m, np.zeros((*track.pole_xy_m.shape[:2], 1))], -1)
    env, pole = _in_range(flat, track.pole_radius_m, origin * [1.0, 1.0, 0.0], max_range_m)
    rel = (origin[env, :2] - track.pole_xy_m[env, pole])[:, None]  # (P, 1, 2)
    dxy = dirs[env, :, :2]  # (P, K, 2)
    rad, top = track.pole_radius_m[env, pole][:, None], -track.pole_height_m[env, pole][:, None]
    a = (dxy * dxy).sum(-1)
    b = 2.0 * (rel * dxy).sum(-1)
    c = (rel * rel).sum(-1) - rad**2
    disc = b * b - 4.0 * a * c
    root = np.sqrt(np.maximum(disc, 0.0))
    t_side = np.where(c <= 0.0, 0.0, (-b - root) / (2.0 * np.maximum(a, _TINY)))
    z0, dz = origin[env, 2][:, None], dirs[env, :, 2]
    z_side = z0 + t_side * dz
    side_ok = (disc >= 0.0) & (t_side >= 0.0) & (z_side >= top) & (z_side <= 0.0)
    side_ok &= (a > _TINY) | (c <= 0.0)
    t_top = (top - z0) / _safe(dz)
    at_top = rel + t_top[..., None] * dxy
    top_ok = (t_top >= 0.0) & ((at_top * at_top).sum(-1) <= rad**2)
    t = np.minimum(np.where(side_ok, t_side, np.inf), np.where(top_ok, t_top, np.inf))
    return _env_min(origin.shape[0], env, t)


def fibonacci_directions(k: int) -> np.ndarray:
    """``k`` unit vectors spread evenly over the sphere (golden-angle spiral), ``(k, 3)``:
    the body-frame directions of a K-ray range sensor."""
    i = np.arange(k) + 0.5
    z = 1.0 - 2.0 * i / k
    phi = np.pi * (3.0 - np.sqrt(5.0)) * i
    r = np.sqrt(1.0 - z * z)
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


def range_sensor(
    track: TrackBatch, position_m, rotation_body, directions_body, max_range_m: float = 5.0
) -> np.ndarray:
    """Distances ``(N, K)`` m along K body-frame rays (module docstring).

    Args:
        track: the envs' tracks.
        position_m: ``(N, 3)`` NED ray origin (the body origin).
        rotation_body: ``(N, 3, 3)`` body-to-world rotations.
        directions_body: ``(K, 3)`` ray directions in the body frame (normalized here).
        max_range_m: distances are clipped to this.
    """
    origin = np.asarray(position_m, dtype=np.float64)
    k_dirs = np.asarray(directions_body, dtype=np.float64)
    k_dirs = k_dirs / np.linalg.norm(k_dirs, axis=-1, keepdims=True)
    dirs = np.einsum("nij,kj->nki", rotation_body, k_dirs)  # world directions (N, K, 3)
    dz = dirs[..., 2]
    ground = np.where(dz > _TINY, -origin[:, None, 2] / _safe(dz), np.inf)
    ground = np.where(origin[:, None, 2] >= 0.0, 0.0, ground)
    t = ground
    for solids in (_ray_bars, _ray_boxes, _ray_poles):
        t = np.minimum(t, solids(origin, dirs, track, max_range_m))
    return np.minimum(t, max_range_m)


def rotation_entries(rotation_body) -> np.ndarray:
    """R's 9 row-major entries ``(9, N)`` (``R[j, i]`` at ``3 j + i``), from ``(N, 3, 3)``
    or already the 9 entries (arrays ``(N,)``, or floats for constant entries)."""
    if isinstance(rotation_body, (tuple, list)):
        n = next((np.size(r) for r in rotation_body if np.ndim(r)), 1)
        return np.stack([np.broadcast_to(np.asarray(r, np.float64), (n,)) for r in rotation_body])
    return np.ascontiguousarray(np.asarray(rotation_body, np.float64).reshape(-1, 9).T)


def next_gate_rows(track: TrackBatch, next_gate, position, rot, count: int = 2) -> np.ndarray:
    """``(6 count, N)``: per gate ahead the body-frame vector from ``position`` ``(3, N)`` to
    its centre, then its normal (pass direction); ``rot`` :func:`rotation_entries`. Gate
    ``j`` ahead is ``(next_gate + j) % G``, so the last gates of a lap see the first gates of
    the next."""
    from quadgym.geometry import nearby  # compiled on first use (numba)

    counter = np.ascontiguousarray(next_gate, dtype=np.int64).reshape(track.num_envs)
    pos = np.ascontiguousarray(position, dtype=np.float64)
    return nearby.gate_rows(track.gate_table, track.num_gates, counter, pos, rot, count)


def nearest_obstacle_rows(
    track: TrackBatch, position, rot, count: int = 2, max_range_m: float = 10.0
) -> np.ndarray:
    """``(4 count, N)``: per slot the body-frame vector from ``position`` ``(3, N)`` to the
    closest point of the nearest poles/boxes, then its distance
    (:func:`nearest_obstacles_body` says which and how they are padded)."""
    from quadgym.geometry import nearby  # compiled on first use (numba)

    center, half, box_rot = track.box_columns
    pos = np.ascontiguousarray(position, dtype=np.float64)
    return nearby.obstacle_rows(
        track.pole_columns, center, half, box_rot, pos, rot, count, float(max_range_m)
    )


def next_gates_body(
    track: TrackBatch, next_gate, position_m, rotation_body, count: int = 2
) -> tuple[np.ndarray, np.ndarray]:
    """Centre ``(N, count, 3)`` and normal ``(N, count, 3)`` of the next gates, body frame
    (:func:`next_gate_rows`)."""
    p = np.asarray(position_m, dtype=np.float64).T
    rows = next_gate_rows(track, next_gate, p, rotation_entries(rotation_body), count)
    rows = rows.reshape(count, 2, 3, -1).transpose(3, 1, 0, 2)  # (N, centre/normal, count, 3)
    return rows[:, 0], rows[:, 1]


def nearest_obstacles_body(
    track: TrackBatch, position_m, rotation_body, count: int = 2, max_range_m: float = 10.0
) -> tuple[np.ndarray, np.ndarray]:
    """Vectors ``(N, count, 3)`` (body frame) to the nearest poles/boxes and distances.

    Sorted nearest first (ties: the lower index, poles before boxes); slots beyond the
    track's obstacles, or farther than ``max_range_m``, hold a zero vector and the distance
    ``max_range_m`` (never NaN). Inside an obstacle the vector is zero and the distance 0.
    """
    p = np.asarray(position_m, dtype=np.float64).T
    rot = rotation_entries(rotation_body)
    rows = nearest_obstacle_rows(track, p, rot, count, max_range_m).reshape(count, 4, -1)
    return rows[:, :3].transpose(2, 0, 1), rows[:, 3].T
