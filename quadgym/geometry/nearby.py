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

from quadgym.geometry.sweep import (
    BAR_HX,
    CX,
    FLAT_HY,
    OUTER_HZ,
    R00,
    bar,
    box_axis,
    gate_point,
    gate_vector,
)

_TINY = 1e-12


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
            vx = table[CX, col] - pos[0, e]
            vy = table[CX + 1, col] - pos[1, e]
            vz = table[CX + 2, col] - pos[2, e]
            _body(rot, e, vx, vy, vz, out, 6 * j)
            _body(rot, e, table[R00, col], table[R00 + 1, col], table[R00 + 2, col], out, 6 * j + 3)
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
    q0 = min(max(box_axis(rot, j, e, 0, dx, dy, dz), -half[0, j, e]), half[0, j, e])
    q1 = min(max(box_axis(rot, j, e, 1, dx, dy, dz), -half[1, j, e]), half[1, j, e])
    q2 = min(max(box_axis(rot, j, e, 2, dx, dy, dz), -half[2, j, e]), half[2, j, e])
    for i in range(3):
        turned = rot[i, 0, j, e] * q0 + rot[i, 1, j, e] * q1 + rot[i, 2, j, e] * q2
        vec[row, i] = center[i, j, e] + turned - p[i]


@njit(cache=True)
def obstacle_rows(solids, pos, rot, count, max_range):
    """``(4 count, N)``: per slot, nearest first (ties: the lower index, poles before
    boxes), the body-frame vector to the obstacle's closest point and its distance; a slot
    past the obstacles, or farther than ``max_range``, holds a zero vector and ``max_range``.
    ``solids``: :attr:`TrackBatch.solids`."""
    poles, box_center, box_half, box_rot = solids[3], solids[4], solids[5], solids[6]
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


@njit(cache=True, inline="always")
def _safe(d):
    """``d`` kept at least _TINY away from 0 (its sign kept; 0 counts as positive)."""
    if abs(d) < _TINY:
        return -_TINY if d < 0 else _TINY
    return d


@njit(cache=True)
def _slab(ox, oy, oz, dx, dy, dz, hx, hy, hz):
    """Entry distance of the ray o + t d into the box |x| <= h (its own frame): 0 from
    inside, inf when missed (Kay and Kajiya's slabs)."""
    t_near, t_far = -math.inf, math.inf
    for o, d, h in ((ox, dx, hx), (oy, dy, hy), (oz, dz, hz)):
        inv = 1.0 / _safe(d)
        t1, t2 = (-h - o) * inv, (h - o) * inv
        t_near, t_far = max(t_near, min(t1, t2)), min(t_far, max(t1, t2))
    return max(t_near, 0.0) if t_far >= max(t_near, 0.0) else math.inf


@njit(cache=True)
def _ray_box(half, rot, j, e, bx, by, bz, dx, dy, dz):
    """Hit distance of a ray from ``b`` (world, off box ``j``'s centre) along ``d`` to box
    ``j`` of env ``e``, in the box's frame (R^T b, R^T d)."""
    lx, ux = box_axis(rot, j, e, 0, bx, by, bz), box_axis(rot, j, e, 0, dx, dy, dz)
    ly, uy = box_axis(rot, j, e, 1, bx, by, bz), box_axis(rot, j, e, 1, dx, dy, dz)
    lz, uz = box_axis(rot, j, e, 2, bx, by, bz), box_axis(rot, j, e, 2, dx, dy, dz)
    return _slab(lx, ly, lz, ux, uy, uz, half[0, j, e], half[1, j, e], half[2, j, e])


@njit(cache=True)
def _ray_gate(t, col, ox, oy, oz, dx, dy, dz, max_range):
    """Hit distance of a world ray to gate ``col``'s 4 bars; only a ray that enters the
    gate's outer box within range is tested against them."""
    lx, ly, lz = gate_point(t, col, ox, oy, oz)
    ux, uy, uz = gate_vector(t, col, dx, dy, dz)
    if (
        _slab(lx, ly, lz, ux, uy, uz, t[BAR_HX, col], t[FLAT_HY, col], t[OUTER_HZ, col])
        >= max_range
    ):
        return math.inf
    hit = math.inf
    for b in range(4):
        cy, cz, hx, hy, hz = bar(t, col, b)
        hit = min(hit, _slab(lx, ly - cy, lz - cz, ux, uy, uz, hx, hy, hz))
    return hit


@njit(cache=True)
def _ray_pole(rx, ry, z0, dx, dy, dz, radius, height):
    """Hit distance of a ray from (rx, ry) off the pole's axis, at z0, to its side or top
    disk (inf if missed)."""
    top = -height
    a = dx * dx + dy * dy
    b = 2.0 * (rx * dx + ry * dy)
    c = rx * rx + ry * ry - radius * radius
    disc = b * b - 4.0 * a * c
    t_side = 0.0 if c <= 0.0 else (-b - math.sqrt(max(disc, 0.0))) / (2.0 * max(a, _TINY))
    z_side = z0 + t_side * dz
    side = disc >= 0.0 and t_side >= 0.0 and top <= z_side <= 0.0 and (a > _TINY or c <= 0.0)
    t_top = (top - z0) / _safe(dz)
    tx, ty = rx + t_top * dx, ry + t_top * dy
    on_top = t_top >= 0.0 and tx * tx + ty * ty <= radius * radius
    return min(t_side if side else math.inf, t_top if on_top else math.inf)


@njit(cache=True)
def ray_distances(
    solids,
    origin,
    rotation,
    directions,
    max_range,
):
    """``(N, K)``: along K unit body-frame ``directions`` ``(K, 3)`` from ``origin``
    ``(N, 3)`` (body-to-world ``rotation`` ``(N, 3, 3)``), the distance to the first solid
    (gate bars, boxes, poles, the ground), clipped to ``max_range``. A solid is tested only
    if its bounding sphere (a pole: its axis) starts within range; ``solids``
    :attr:`TrackBatch.solids`."""
    table, gate_bound, num_gates, poles, box_center, box_half, box_rot, box_bound = solids
    n, k = origin.shape[0], directions.shape[0]
    out = np.empty((n, k))
    near_g = np.empty(num_gates, dtype=np.int64)
    for e in range(n):
        ox, oy, oz = origin[e, 0], origin[e, 1], origin[e, 2]
        m = 0
        for g in range(num_gates):
            col = e * num_gates + g
            cx, cy, cz = table[CX, col] - ox, table[CX + 1, col] - oy, table[CX + 2, col] - oz
            if math.sqrt(cx * cx + cy * cy + cz * cz) - gate_bound[e, g] <= max_range:
                near_g[m] = col
                m += 1
        for r in range(k):
            d = directions[r]
            rt = rotation[e]
            dx = rt[0, 0] * d[0] + rt[0, 1] * d[1] + rt[0, 2] * d[2]
            dy = rt[1, 0] * d[0] + rt[1, 1] * d[1] + rt[1, 2] * d[2]
            dz = rt[2, 0] * d[0] + rt[2, 1] * d[1] + rt[2, 2] * d[2]
            hit = math.inf
            if oz >= 0.0:
                hit = 0.0
            elif dz > _TINY:
                hit = -oz / _safe(dz)
            for i in range(m):
                hit = min(hit, _ray_gate(table, near_g[i], ox, oy, oz, dx, dy, dz, max_range))
            for j in range(box_center.shape[1]):
                bx, by, bz = (
                    ox - box_center[0, j, e],
                    oy - box_center[1, j, e],
                    oz - box_center[2, j, e],
                )
                if math.sqrt(bx * bx + by * by + bz * bz) - box_bound[e, j] <= max_range:
                    hit = min(hit, _ray_box(box_half, box_rot, j, e, bx, by, bz, dx, dy, dz))
            for j in range(poles.shape[1]):
                rx, ry = ox - poles[0, j, e], oy - poles[1, j, e]
                if math.sqrt(rx * rx + ry * ry) - poles[2, j, e] > max_range:
                    continue
                hit = min(hit, _ray_pole(rx, ry, oz, dx, dy, dz, poles[2, j, e], poles[3, j, e]))
            out[e, r] = min(hit, max_range)
    return out
