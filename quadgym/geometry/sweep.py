"""The swept-sphere contact and gate-pass loops, compiled (numba): env by env, segment by
segment, solid by solid, with the cheap tests first (docs/racing.md "Events").

NumPy pays a call's fixed cost for every stage of a batched check, and a race step has many
small ones (a few hundred of the 4096 envs near a solid, a few solids near each), so these
loops are compiled instead: one pass over the envs does what the stages did, with the same
formulas and the same decisions.

* :func:`segment_minima`: per segment, the smallest signed distance to the gate bars, boxes,
  poles and the ground and the kind holding it. A solid is looked at only if its bounding
  sphere may come within ``reach`` of the segment (every test a lower bound on the distance,
  so none within reach is dropped); an env whose ball of segments the clearance grid proves
  beyond reach of every solid skips them all. Of a solid looked at, the distances at the
  segment's ends bound its minimum (upper ``min(d0, d1)``, lower ``(d0 + d1 - L) / 2``: the
  distance is 1-Lipschitz); the minimum itself is found where it matters (``exact``: where the
  lower bound beats the segment's best upper bound; else where a contact is undecided) by
  :func:`_minimum`: convexity settles most from the ends, the rest are bracketed.
* :func:`first_passes`: per env, the gates passed in order along its segments.

The kernels compile on first use and are cached on disk next to this module (numba's
``cache=True``); ``numba`` is imported only when a check first runs, so a task without
solids never loads it.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from quadgym.geometry.batch import GT
from quadgym.geometry.distance import GRID_POINTS, GRID_ROUNDS
from quadgym.geometry.grid import ROUNDING_M

GATE_FRAME, POLE, BOX, GROUND = 1, 2, 3, 4  # codes into collisions.KINDS
END_STEP = 1e-7  # fraction of a segment probed at its ends (the minimum there is exact to it)
SLACK = 1e-9  # m: the env ball grows by this over rounding

# gate-table rows (quadgym.geometry.batch.GATE_TABLE)
R00, CX, HALF_W, HALF_H = GT["r00"], GT["cx"], GT["half_width"], GT["half_height"]
BAR_HX = GT["bar_hx"]
FLAT_HY, OUTER_HZ, FLAT_HZ = GT["flat_hy"], GT["outer_hz"], GT["flat_hz"]
SIDE_HY, SIDE_HZ = GT["side_hy"], GT["side_hz"]
TOP, BOTTOM, LEFT, RIGHT = GT["top_z"], GT["bottom_z"], GT["left_y"], GT["right_y"]


@njit(cache=True, inline="always")
def _box(x, y, z, hx, hy, hz):
    """Signed distance of a point in a box's frame to the box of half extents h."""
    qx, qy, qz = abs(x) - hx, abs(y) - hy, abs(z) - hz
    ox, oy, oz = max(qx, 0.0), max(qy, 0.0), max(qz, 0.0)
    return math.sqrt(ox * ox + oy * oy + oz * oz) + min(max(max(qx, qy), qz), 0.0)


@njit(cache=True, inline="always")
def _pole(dx, dy, z, radius, height):
    """Signed distance to a vertical cylinder from z = 0 up to -height, (dx, dy) from its axis."""
    half = 0.5 * height
    qx, qy = math.sqrt(dx * dx + dy * dy) - radius, abs(z + half) - half
    ox, oy = max(qx, 0.0), max(qy, 0.0)
    return math.sqrt(ox * ox + oy * oy) + min(max(qx, qy), 0.0)


@njit(cache=True)
def _sdf(kind, a, x, y, z):
    """A pole (a = x, y, radius, height; world point) or a box (a = half extents; box frame)."""
    if kind == POLE:
        return _pole(x - a[0], y - a[1], z, a[2], a[3])
    return _box(x, y, z, a[0], a[1], a[2])


@njit(cache=True)
def _minimum(kind, a, q, d0, d1):
    """The minimum over the segment ``q`` (x0 y0 z0 x1 y1 z1) of a convex solid's distance
    with end values d0, d1: at an end if the distance rises just after the start or falls
    just before the end (to END_STEP of the segment), else bracketed by GRID_ROUNDS rounds of
    GRID_POINTS samples, each shrinking the bracket 8x (as distance.min_along_segments)."""
    dx, dy, dz = q[3] - q[0], q[4] - q[1], q[5] - q[2]
    sx, sy, sz = END_STEP * dx, END_STEP * dy, END_STEP * dz
    if _sdf(kind, a, q[0] + sx, q[1] + sy, q[2] + sz) >= d0:
        return d0
    if _sdf(kind, a, q[3] - sx, q[4] - sy, q[5] - sz) >= d1:
        return d1
    lo, width, best = 0.0, 1.0, math.inf
    for _ in range(GRID_ROUNDS):
        f_min, s_min = math.inf, 0.0
        for i in range(GRID_POINTS):
            s = lo + width * (i / (GRID_POINTS - 1))
            f = _sdf(kind, a, q[0] + s * dx, q[1] + s * dy, q[2] + s * dz)
            if f < f_min:
                f_min, s_min = f, s
        best = min(best, f_min)
        cell = width / (GRID_POINTS - 1)
        lo = max(s_min - cell, 0.0)
        width = min(s_min + cell, 1.0) - lo
    return best


@njit(cache=True, inline="always")
def grid_bound(x, y, z, g_origin, g_spacing, g_shape, g_dist, g_slack):
    """:meth:`ClearanceGrid.lower_bound` at one point: the node nearest to it (clamped to the
    grid) minus the distance to that node, minus the slack and ``ROUNDING_M``."""
    flat, d2 = 0, 0.0
    for k, c in ((0, x), (1, y), (2, z)):
        u = (c - g_origin[k]) / g_spacing
        i = min(max(np.rint(u), 0.0), g_shape[k] - 1.0)
        d = (u - i) * g_spacing
        d2 += d * d
        flat = flat * g_shape[k] + int(i)
    return g_dist[flat] - math.sqrt(d2) - (g_slack + ROUNDING_M)


@njit(cache=True)
def grid_bounds(points, g_origin, g_spacing, g_shape, g_dist, g_slack):
    """:func:`grid_bound` of each of ``points`` ``(N, 3)``."""
    out = np.empty(points.shape[0])
    for n in range(points.shape[0]):
        x, y, z = points[n, 0], points[n, 1], points[n, 2]
        out[n] = grid_bound(x, y, z, g_origin, g_spacing, g_shape, g_dist, g_slack)
    return out


@njit(cache=True)
def _far_from_grid(stack, e, reach, g_origin, g_spacing, g_shape, g_dist, g_slack):
    """Whether the grid proves env ``e``'s ball of segments beyond ``reach`` of every solid:
    the ball around the mean of the midpoints, the grid bound at its centre."""
    steps = stack.shape[0] - 1
    cx = cy = cz = 0.0
    for s in range(steps):
        cx += 0.5 * (stack[s, e, 0] + stack[s + 1, e, 0]) / steps
        cy += 0.5 * (stack[s, e, 1] + stack[s + 1, e, 1]) / steps
        cz += 0.5 * (stack[s, e, 2] + stack[s + 1, e, 2]) / steps
    extent = 0.0
    for s in range(steps):
        d2, m2 = 0.0, 0.0
        for k, c in ((0, cx), (1, cy), (2, cz)):
            d = stack[s + 1, e, k] - stack[s, e, k]
            m = 0.5 * (stack[s, e, k] + stack[s + 1, e, k]) - c
            d2 += d * d
            m2 += m * m
        extent = max(extent, math.sqrt(m2) + 0.5 * math.sqrt(d2))
    extent = extent * (1 + SLACK) + SLACK
    bound = grid_bound(cx, cy, cz, g_origin, g_spacing, g_shape, g_dist, g_slack)
    return bound - extent > reach


@njit(cache=True, inline="always")
def gate_vector(t, col, vx, vy, vz):
    """A world vector in the gate frame of gate-table column ``col``: R^T v."""
    return (
        t[0, col] * vx + t[1, col] * vy + t[2, col] * vz,
        t[3, col] * vx + t[4, col] * vy + t[5, col] * vz,
        t[6, col] * vx + t[7, col] * vy + t[8, col] * vz,
    )


@njit(cache=True, inline="always")
def gate_point(t, col, x, y, z):
    """A world point in the gate frame of gate-table column ``col``: R^T (p - c)."""
    return gate_vector(t, col, x - t[CX, col], y - t[CX + 1, col], z - t[CX + 2, col])


@njit(cache=True, inline="always")
def bar(t, col, b):
    """Bar ``b`` (top, bottom, left, right) of gate ``col``: its centre's (y, z) in the gate
    frame and its half extents (x, y, z)."""
    cy = t[LEFT, col] if b == 2 else (t[RIGHT, col] if b == 3 else 0.0)
    cz = t[TOP, col] if b == 0 else (t[BOTTOM, col] if b == 1 else 0.0)
    hy = t[FLAT_HY, col] if b < 2 else t[SIDE_HY, col]
    hz = t[FLAT_HZ, col] if b < 2 else t[SIDE_HZ, col]
    return cy, cz, t[BAR_HX, col], hy, hz


@njit(cache=True)
def _gate_candidates(t, col, seg, length, reach, kinds, params, ends, k):
    """Append gate ``col``'s 4 bars (top, bottom, left, right) as candidates of segment
    ``seg`` (world x0 y0 z0 x1 y1 z1, ``length``) whose sphere may be within reach."""
    x0, y0, z0 = gate_point(t, col, seg[0], seg[1], seg[2])
    x1, y1, z1 = gate_point(t, col, seg[3], seg[4], seg[5])
    mx, my, mz = 0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.5 * (z0 + z1)
    for b in range(4):
        cy, cz, hx, hy, hz = bar(t, col, b)
        if _box(mx, my - cy, mz - cz, hx, hy, hz) - 0.5 * length > reach:
            continue
        kinds[k] = GATE_FRAME
        params[k, 0], params[k, 1], params[k, 2] = hx, hy, hz
        ends[k, 0], ends[k, 1], ends[k, 2] = x0, y0 - cy, z0 - cz
        ends[k, 3], ends[k, 4], ends[k, 5] = x1, y1 - cy, z1 - cz
        k += 1
    return k


@njit(cache=True, inline="always")
def box_axis(rot, j, e, i, vx, vy, vz):
    """Component ``i`` of R^T v in the frame of box ``j`` of env ``e`` (``rot`` the
    rotation of :attr:`TrackBatch.box_columns`)."""
    return rot[0, i, j, e] * vx + rot[1, i, j, e] * vy + rot[2, i, j, e] * vz


@njit(cache=True)
def _box_candidate(center, half, rot, j, e, seg, kinds, params, ends, k):
    """Append box ``j`` of env ``e`` in its own frame: R^T (p - c)."""
    for end in range(2):
        ux = seg[3 * end] - center[0, j, e]
        uy = seg[3 * end + 1] - center[1, j, e]
        uz = seg[3 * end + 2] - center[2, j, e]
        for i in range(3):
            ends[k, 3 * end + i] = box_axis(rot, j, e, i, ux, uy, uz)
    kinds[k] = BOX
    params[k, 0], params[k, 1], params[k, 2] = half[0, j, e], half[1, j, e], half[2, j, e]
    return k + 1


@njit(cache=True)
def _settle(length, kinds, params, ends, k, best, radius, exact, d):
    """(smallest value, kind) of a segment of ``length`` over its ``k`` candidates and the
    ground's ``best``; on a tie the later family (gate frame, box, pole) holds it. ``d``
    ``(>= k, 2)``: room for the end distances."""
    upper = best
    for i in range(k):
        a = params[i]
        d[i, 0] = _sdf(kinds[i], a, ends[i, 0], ends[i, 1], ends[i, 2])
        d[i, 1] = _sdf(kinds[i], a, ends[i, 3], ends[i, 4], ends[i, 5])
        upper = min(upper, d[i, 0], d[i, 1])
    kind = GROUND
    for fam in (GATE_FRAME, BOX, POLE):
        held = math.inf
        for i in range(k):
            if kinds[i] != fam:
                continue
            d0, d1 = d[i, 0], d[i, 1]
            value = min(d0, d1)
            lower = 0.5 * (d0 + d1 - length)
            if (lower < upper) if exact else (lower <= radius and value > radius):
                value = _minimum(fam, params[i], ends[i], d0, d1)
            held = min(held, value)
        if held <= best:
            best, kind = min(best, held), fam
    return best, kind


@njit(cache=True)
def _candidates(solids, e, seg, length, reach, kinds, params, ends):
    """Gather env ``e``'s solids whose bound at the midpoint of ``seg`` (x0 y0 z0 x1 y1 z1,
    ``length``) minus half its length is within ``reach``: their kinds, the parameters of
    their distance and the segment's ends in their frame. Returns how many."""
    table, gate_bound, num_gates, poles, box_center, box_half, box_rot, box_bound = solids
    mx, my, mz = 0.5 * (seg[0] + seg[3]), 0.5 * (seg[1] + seg[4]), 0.5 * (seg[2] + seg[5])
    k = 0
    for g in range(num_gates):
        col = e * num_gates + g
        cx, cy, cz = table[CX, col], table[CX + 1, col], table[CX + 2, col]
        far = math.sqrt((mx - cx) ** 2 + (my - cy) ** 2 + (mz - cz) ** 2)
        if far - 0.5 * length - gate_bound[e, g] <= reach:
            k = _gate_candidates(table, col, seg, length, reach, kinds, params, ends, k)
    for j in range(box_center.shape[1]):
        c = box_center[:, j, e]
        far = math.sqrt((mx - c[0]) ** 2 + (my - c[1]) ** 2 + (mz - c[2]) ** 2)
        if far - 0.5 * length - box_bound[e, j] <= reach:
            k = _box_candidate(box_center, box_half, box_rot, j, e, seg, kinds, params, ends, k)
    for j in range(poles.shape[1]):
        px, py, pr, ph = poles[0, j, e], poles[1, j, e], poles[2, j, e], poles[3, j, e]
        if _pole(mx - px, my - py, mz, pr, ph) - 0.5 * length <= reach:
            kinds[k] = POLE
            params[k, 0], params[k, 1], params[k, 2], params[k, 3] = px, py, pr, ph
            ends[k] = seg
            k += 1
    return k


@njit(cache=True)
def segment_minima(
    stack,
    solids,
    reach,
    radius,
    exact,
    grid,
    g_origin,
    g_spacing,
    g_shape,
    g_dist,
    g_slack,
):
    """``(best (S, N), kind (S, N))`` of substep positions ``stack`` ``(S + 1, N, 3)``
    (module docstring); ``solids`` :attr:`TrackBatch.solids`; ``reach`` ``(N,)``; ``grid``
    whether the ``g_*`` clearance grid may skip envs."""
    num_gates, poles, box_center = solids[2], solids[3], solids[4]
    steps, n = stack.shape[0] - 1, stack.shape[1]
    num_poles, num_boxes = poles.shape[1], box_center.shape[1]
    best = np.empty((steps, n))
    kind = np.full((steps, n), GROUND, dtype=np.int64)
    room = 4 * num_gates + num_poles + num_boxes
    kinds = np.empty(room, dtype=np.int64)
    params, ends, seg = np.empty((room, 4)), np.empty((room, 6)), np.empty(6)
    end_d = np.empty((room, 2))
    for e in range(n):
        for s in range(steps):
            best[s, e] = -max(stack[s, e, 2], stack[s + 1, e, 2])
        if room == 0 or (
            grid
            and _far_from_grid(stack, e, reach[e], g_origin, g_spacing, g_shape, g_dist, g_slack)
        ):
            continue
        for s in range(steps):
            for i in range(3):
                seg[i], seg[3 + i] = stack[s, e, i], stack[s + 1, e, i]
            length = math.sqrt(
                (seg[3] - seg[0]) ** 2 + (seg[4] - seg[1]) ** 2 + (seg[5] - seg[2]) ** 2
            )
            k = _candidates(solids, e, seg, length, reach[e], kinds, params, ends)
            best[s, e], kind[s, e] = _settle(
                length, kinds, params, ends, k, best[s, e], radius, exact, end_d
            )
    return best, kind


@njit(cache=True)
def first_passes(stack, table, num_gates, counter, radius):
    """Per env, along its segments in order: each forward crossing of its next gate's plane
    inside the opening shrunk by ``radius`` passes it and makes the following gate the next.
    Returns ``(passed count (N,), counter (N,), first passing segment (N,) or -1)``."""
    steps, n = stack.shape[0] - 1, stack.shape[1]
    count = np.zeros(n, dtype=np.int64)
    first = np.full(n, -1, dtype=np.int64)
    counter = counter.copy()
    for e in range(n):
        for s in range(steps):
            col = e * num_gates + counter[e] % num_gates
            x0, y0, z0 = gate_point(table, col, stack[s, e, 0], stack[s, e, 1], stack[s, e, 2])
            x1, y1, z1 = gate_point(
                table, col, stack[s + 1, e, 0], stack[s + 1, e, 1], stack[s + 1, e, 2]
            )
            if not (x0 < 0.0 and x1 >= 0.0):
                continue
            f = -x0 / (x1 - x0)
            y, z = y0 + f * (y1 - y0), z0 + f * (z1 - z0)
            if abs(y) <= table[HALF_W, col] - radius and abs(z) <= table[HALF_H, col] - radius:
                counter[e] += 1
                count[e] += 1
                if first[e] < 0:
                    first[e] = s
    return count, counter, first
