"""The next gates and the nearest obstacles in the body frame, compiled (numba): one loop
over the envs instead of NumPy's gathers, partial sort and rotation as separate calls
(:mod:`.sensing` holds the definitions; the race observation reads these rows directly).

Rotations come as R's 9 row-major entries ``rot`` ``(9, N)`` (``R[j, i]`` at ``3 j + i``,
body to world), so a world vector v reads ``sum_j R[j, i] v_j`` on body axis i. Imported
only where a check first runs (numba compiles it then, cached on disk).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from quadgym.geometry.batch import GT

_TINY = 1e-12
_CX, _R0 = GT["cx"], GT["r00"]


@njit(cache=True, inline="always")
def _body(rot, e, vx, vy, vz, out, row):
    """``out[row : row + 3, e]`` = R^T v of env ``e``."""
    for i in range(3):
        out[row + i, e] = rot[i, e] * vx + rot[3 + i, e] * vy + rot[6 + i, e] * vz


@njit(cache=True)
def gate_rows(table, num_gates, counter, pos, rot, count):
    """``(6 count, N)``: per gate ahead (``(counter + j) % G``, j < count) the body-frame
    vector from ``pos`` ``(3, N)`` to its centre, then its normal (the gate's x axis)."""
    n = pos.shape[1]
    out = np.empty((6 * count, n))
    for e in range(n):
        for j in range(count):
            col = e * num_gates + (counter[e] + j) % num_gates
            vx = table[_CX, col] - pos[0, e]
            vy = table[_CX + 1, col] - pos[1, e]
            vz = table[_CX + 2, col] - pos[2, e]
            _body(rot, e, vx, vy, vz, out, 6 * j)
            _body(rot, e, table[_R0, col], table[_R0 + 1, col], table[_R0 + 2, col], out, 6 * j + 3)
    return out


@njit(cache=True, inline="always")
def _pole_point(poles, j, e, x, y, z):
    """The closest point of pole ``j`` of env ``e`` (``poles`` ``(4, P, N)``) to (x, y, z)."""
    px, py, radius, height = poles[0, j, e], poles[1, j, e], poles[2, j, e], poles[3, j, e]
    rx, ry = x - px, y - py
    scale = min(1.0, radius / max(math.sqrt(rx * rx + ry * ry), _TINY))
    return px + rx * scale, py + ry * scale, min(max(z, -height), 0.0)


@njit(cache=True)
def _box_vector(center, half, rot, j, e, p, vec, row):
    """``vec[row]`` = the closest point of box ``j`` of env ``e`` to ``p`` (3,), minus ``p``:
    c + R clamp(R^T (p - c)) - p."""
    dx, dy, dz = p[0] - center[0, j, e], p[1] - center[1, j, e], p[2] - center[2, j, e]
    q0 = min(
        max(rot[0, 0, j, e] * dx + rot[1, 0, j, e] * dy + rot[2, 0, j, e] * dz, -half[0, j, e]),
        half[0, j, e],
    )
    q1 = min(
        max(rot[0, 1, j, e] * dx + rot[1, 1, j, e] * dy + rot[2, 1, j, e] * dz, -half[1, j, e]),
        half[1, j, e],
    )
    q2 = min(
        max(rot[0, 2, j, e] * dx + rot[1, 2, j, e] * dy + rot[2, 2, j, e] * dz, -half[2, j, e]),
        half[2, j, e],
    )
    for i in range(3):
        turned = rot[i, 0, j, e] * q0 + rot[i, 1, j, e] * q1 + rot[i, 2, j, e] * q2
        vec[row, i] = center[i, j, e] + turned - p[i]


@njit(cache=True)
def obstacle_rows(poles, box_center, box_half, box_rot, pos, rot, count, max_range):
    """``(4 count, N)``: per slot, nearest first (ties: the lower index, poles before
    boxes), the body-frame vector to the obstacle's closest point and its distance; a slot
    past the obstacles, or farther than ``max_range``, holds a zero vector and ``max_range``."""
    n = pos.shape[1]
    num_poles, num_boxes = poles.shape[1], box_center.shape[1]
    m = num_poles + num_boxes
    out = np.empty((4 * count, n))
    vec, dist = np.empty((m, 3)), np.empty(m)
    taken = np.zeros(m, dtype=np.bool_)
    p = np.empty(3)
    for e in range(n):
        for i in range(3):
            p[i] = pos[i, e]
        for j in range(num_poles):
            cx, cy, cz = _pole_point(poles, j, e, p[0], p[1], p[2])
            vec[j, 0], vec[j, 1], vec[j, 2] = cx - p[0], cy - p[1], cz - p[2]
        for j in range(num_boxes):
            _box_vector(box_center, box_half, box_rot, j, e, p, vec, num_poles + j)
        for j in range(m):
            dist[j] = math.sqrt(vec[j, 0] ** 2 + vec[j, 1] ** 2 + vec[j, 2] ** 2)
            taken[j] = False
        for slot in range(count):
            best, pick = math.inf, -1
            for j in range(m):
                if not taken[j] and (pick < 0 or dist[j] < best):
                    best, pick = dist[j], j
            row = 4 * slot
            if pick < 0 or best > max_range:
                out[row, e] = out[row + 1, e] = out[row + 2, e] = 0.0
                out[row + 3, e] = max_range
                continue
            taken[pick] = True
            _body(rot, e, vec[pick, 0], vec[pick, 1], vec[pick, 2], out, row)
            out[row + 3, e] = best
    return out
