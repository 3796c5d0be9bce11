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

All three are compiled loops over the envs (:mod:`.nearby`); :func:`next_gate_rows` and
:func:`nearest_obstacle_rows` give their rows env last, as the race observation reads them.
"""

from __future__ import annotations

import numpy as np

from quadgym.geometry.batch import TrackBatch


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
    from quadgym.geometry import nearby  # compiled on first use (numba)

    origin = np.ascontiguousarray(position_m, dtype=np.float64)
    k_dirs = np.asarray(directions_body, dtype=np.float64)
    k_dirs = np.ascontiguousarray(k_dirs / np.linalg.norm(k_dirs, axis=-1, keepdims=True))
    return nearby.ray_distances(
        track.solids,
        origin,
        np.ascontiguousarray(rotation_body, dtype=np.float64),
        k_dirs,
        float(max_range_m),
    )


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

    pos = np.ascontiguousarray(position, dtype=np.float64)
    return nearby.obstacle_rows(track.solids, pos, rot, count, float(max_range_m))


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
