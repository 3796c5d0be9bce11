"""Which (segment, solid) pairs :func:`~quadgym.geometry.contacts` must look at, and their
signed distances at the segment ends.

A solid matters to a segment only if the sphere swept along it could come within ``reach``
(the vehicle radius plus the clearance tracked) of it. Tests go from cheap to exact, each a
lower bound on the distance over the segment, so no pair within reach is ever dropped:

1. per env, a ball holding all its segments of the call (centre, radius ``bound``) against
   each solid's bounding sphere (gates, boxes) or the pole's own signed distance;
2. gates: in the gate's frame, a lower bound on the distance to its frame that is far
   tighter than the sphere (:func:`frame_lower_bound`), first for the env's ball, then per
   segment at its midpoint minus half its length (every signed distance here is
   1-Lipschitz, so ``f(mid) - L / 2`` bounds ``f`` on the segment from below);
3. boxes and poles: the old per-segment test at the midpoint.

The survivors get their exact signed distances at both ends: a gate's 4 bars computed
from the gate-frame coordinates per component (:func:`bar_distances`), equal bit for bit to
:func:`~quadgym.geometry.distance.box_sdf` of each bar. Pairs come sorted by segment
(segment ``k * N + env``), then solid: the order ``np.nonzero`` gives over segments x solids.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from quadgym.geometry.batch import FRAME_ROWS, GT, TrackBatch
from quadgym.geometry.distance import box_sdf, cylinder_sdf
from quadgym.geometry.events import to_gate_frame

SLACK = 1e-9  # m: the lower bounds are compared with this margin over rounding
GATE_FRAME, POLE, BOX = 1, 2, 3  # codes into collisions.KINDS


class Path(NamedTuple):
    """The segments of a call and, per env, a ball holding every segment of it."""

    xyz: np.ndarray  # (3, S + 1, N) positions per component
    p0: np.ndarray  # (S N, 3) segment starts, segment index k * N + env
    p1: np.ndarray  # (S N, 3) segment ends
    mid: np.ndarray  # (S N, 3) midpoints
    half_length: np.ndarray  # (S N,)
    center: np.ndarray  # (N, 3) env ball centre
    bound: np.ndarray  # (N,) env ball radius >= |mid - center| + half_length, every segment
    envs: np.ndarray | None = None  # the track's env of each path column (None: the same)

    @property
    def num_envs(self) -> int:
        """N, the path's columns."""
        return self.center.shape[0]

    def rows(self, a: np.ndarray) -> np.ndarray:
        """The rows ``(N, ...)`` of a track array ``a`` for the path's envs."""
        return a if self.envs is None else a[self.envs]

    def track_env(self, column: np.ndarray) -> np.ndarray:
        """The track's env of path columns ``column``."""
        return column if self.envs is None else self.envs[column]

    def segments(self, env: np.ndarray, obj: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(seg, obj)`` of every segment of the (env, obj) pairs (sorted by env, then obj),
        sorted by segment, then obj."""
        steps = self.xyz.shape[1] - 1
        seg = (np.arange(steps)[:, None] * self.num_envs + env).ravel()
        return seg, np.tile(obj, steps)


def env_balls(xyz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per env, a ball ``(center (N, 3), bound (N,))`` holding every segment of the
    positions ``xyz`` ``(3, S + 1, N)``: around the mean of the midpoints, its radius the
    largest ``|mid - center| + L / 2`` (grown past rounding)."""
    d = [c[1:] - c[:-1] for c in xyz]
    half_length = 0.5 * np.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
    mids = [0.5 * (c[:-1] + c[1:]) for c in xyz]
    center = [m.mean(axis=0) for m in mids]
    e = [m - c for m, c in zip(mids, center)]
    extent = np.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]) + half_length
    return np.stack(center, axis=1), extent.max(axis=0) * (1 + SLACK) + SLACK


def make_path(stack: np.ndarray, xyz: np.ndarray, center, bound, envs=None) -> Path:
    """The segments of ``stack`` ``(S + 1, N, 3)`` (``xyz``: the same per component), the
    envs' balls (:func:`env_balls`) and the track's envs they are (None: all, in order)."""
    p0, p1 = stack[:-1].reshape(-1, 3), stack[1:].reshape(-1, 3)
    d = [c[1:] - c[:-1] for c in xyz]
    half_length = 0.5 * np.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])  # 2 x: the length
    return Path(xyz, p0, p1, 0.5 * (p0 + p1), half_length.ravel(), center, bound, envs)


class Pairs(NamedTuple):
    """Candidate (segment, solid) pairs of one shape family with their end distances.

    A pair may hold B solids (a gate's 4 bars; 1 otherwise): ``d0``, ``d1`` are ``(B, K)``.
    ``points(b, k)`` gives solid ``b`` of pairs ``k``: the segment ends ``(M, 3)`` in the
    solid's frame (world for poles) and the parameters of ``sdf(points, *params)``.
    """

    seg: np.ndarray  # (K,) segment index, sorted
    kind: int  # KINDS code
    d0: np.ndarray  # (B, K) signed distance at the segment start
    d1: np.ndarray  # (B, K) at the end
    points: Callable[[np.ndarray, np.ndarray], tuple]
    sdf: Callable[..., np.ndarray]


def _reach(reach, env: np.ndarray):
    """The reach of each of ``env`` (a scalar, or one per env)."""
    return reach if np.ndim(reach) == 0 else reach[env]


def _distance(centers, points) -> np.ndarray:
    """``|centers - points|`` per component (a trailing axis of 3 reduces slowly)."""
    d = [centers[..., k] - points[..., k] for k in range(3)]
    return np.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])


def _near(centers, bound, path: Path, reach) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(seg, obj, column)`` whose bounding sphere (``centers``, ``bound``: the path's
    rows) may be within ``reach`` of the segment (the segment lies within half its length
    of its midpoint), tested for the objects near an env's ball."""
    ball = _distance(centers, path.center[:, None]) - path.bound[:, None] - bound
    env, obj = np.nonzero(ball <= np.reshape(reach, (-1, 1)))
    seg, obj = path.segments(env, obj)
    e = seg % path.num_envs
    dist = _distance(centers[e, obj], path.mid[seg])
    keep = dist - path.half_length[seg] - bound[e, obj] <= _reach(reach, e)
    return seg[keep], obj[keep], e[keep]


def _rounded(qx, ox2, qy, qz):
    """:func:`.distance._rounded` with the x excess's square ``ox2`` given (bit for bit)."""
    oy, oz = np.maximum(qy, 0.0), np.maximum(qz, 0.0)
    inner = np.minimum(np.maximum(np.maximum(qx, qy), qz), 0.0)
    return np.sqrt(ox2 + oy * oy + oz * oz) + inner


def bar_distances(local, t) -> np.ndarray:
    """``(4, ...)`` signed distances of gate-frame points ``local`` (3 components) to the
    top, bottom, left and right bars of the gates ``t`` (:attr:`TrackBatch.gate_table`
    columns); :func:`~quadgym.geometry.distance.box_sdf` of each bar, bit for bit."""
    x, y, z = local
    qx = np.abs(x) - t[GT["bar_hx"]]
    ox = np.maximum(qx, 0.0)
    ox2 = ox * ox
    flat_y, side_z = np.abs(y) - t[GT["flat_hy"]], np.abs(z) - t[GT["side_hz"]]
    flat_hz, side_hy = t[GT["flat_hz"]], t[GT["side_hy"]]
    return np.stack(
        [
            _rounded(qx, ox2, flat_y, np.abs(z - t[GT["top_z"]]) - flat_hz),
            _rounded(qx, ox2, flat_y, np.abs(z - t[GT["bottom_z"]]) - flat_hz),
            _rounded(qx, ox2, np.abs(y - t[GT["left_y"]]) - side_hy, side_z),
            _rounded(qx, ox2, np.abs(y - t[GT["right_y"]]) - side_hy, side_z),
        ]
    )


def frame_lower_bound(local, t) -> np.ndarray:
    """A 1-Lipschitz lower bound on the distance of gate-frame points to the gate's frame:
    the frame lies in its outer box and outside the opening's prism, so the larger of the
    outer box's signed distance and the depth into that prism."""
    x, y, z = local
    ay, az = np.abs(y), np.abs(z)
    qx = np.abs(x) - t[GT["bar_hx"]]
    ox = np.maximum(qx, 0.0)
    outer = _rounded(qx, ox * ox, ay - t[GT["flat_hy"]], az - t[GT["outer_hz"]])
    inside = np.minimum(t[GT["half_width"]] - ay, t[GT["half_height"]] - az)
    return np.maximum(outer, inside)


def _bar_points(local0, local1, t):
    """``points(b, k)`` of the bar family: the ends in bar b's frame and its half extents."""

    def points(b, k):
        top, bottom, left, right = (t[GT[r], k] for r in ("top_z", "bottom_z", "left_y", "right_y"))
        cy = np.where(b == 2, left, np.where(b == 3, right, 0.0))
        cz = np.where(b == 0, top, np.where(b == 1, bottom, 0.0))
        ends = [
            np.stack([q[0][k] - 0.0, q[1][k] - cy, q[2][k] - cz], axis=1) for q in (local0, local1)
        ]
        flat = b < 2
        half = np.stack(
            [
                t[GT["bar_hx"], k],
                np.where(flat, t[GT["flat_hy"], k], t[GT["side_hy"], k]),
                np.where(flat, t[GT["flat_hz"], k], t[GT["side_hz"], k]),
            ],
            axis=1,
        )
        return ends[0], ends[1], (half,)

    return points


def bar_pairs(track: TrackBatch, path: Path, reach) -> Pairs | None:
    """Gates whose frame may be within reach of a segment, their 4 bars' end distances
    (None: no gate within reach)."""
    n, g = path.num_envs, track.num_gates
    ball = _distance(path.rows(track.gate_center_m), path.center[:, None]) - path.bound[:, None]
    env, gate = np.nonzero(ball - path.rows(track.gate_bound_m) <= np.reshape(reach, (-1, 1)))
    if env.size == 0:
        return None
    column = path.track_env(env) * g + gate
    t = np.take(track.gate_table[:FRAME_ROWS], column, axis=1)
    near = frame_lower_bound(to_gate_frame(t, path.center[env].T), t) - path.bound[env]
    keep = near <= _reach(reach, env) + SLACK
    if not keep.any():
        return None
    env, t = env[keep], np.take(track.gate_table, column[keep], axis=1)
    local = to_gate_frame(t, path.xyz[:, :, env])  # (S + 1, A) per component
    l0, l1 = [c[:-1] for c in local], [c[1:] for c in local]
    half_length = path.half_length.reshape(-1, n)[:, env]
    mid = [0.5 * (a + b) for a, b in zip(l0, l1)]
    near = frame_lower_bound(mid, t) - half_length <= _reach(reach, env) + SLACK
    k, a = np.nonzero(near)  # segment k of pair a: sorted by segment, then gate
    if k.size == 0:
        return None
    t = t[:, a]
    l0, l1 = [c[k, a] for c in l0], [c[k, a] for c in l1]
    seg = k * n + env[a]
    d0, d1 = bar_distances(l0, t), bar_distances(l1, t)
    return Pairs(seg, GATE_FRAME, d0, d1, _bar_points(l0, l1, t), box_sdf)


def box_pairs(track: TrackBatch, path: Path, reach) -> Pairs | None:
    """Obstacle boxes within reach, in the box's frame (None: none)."""
    if track.box_center_m.shape[1] == 0:
        return None
    center, half, rot = (
        path.rows(a) for a in (track.box_center_m, track.box_half_m, track.box_rotation)
    )
    seg, box, e = _near(center, path.rows(track.box_bound_m), path, reach)
    if seg.size == 0:
        return None
    rot, center, half = rot[e, box], center[e, box], half[e, box]
    q0, q1 = (np.matmul((p[seg] - center)[:, None, :], rot)[:, 0] for p in (path.p0, path.p1))
    return Pairs(
        seg,
        BOX,
        box_sdf(q0, half)[None],
        box_sdf(q1, half)[None],
        lambda b, k: (q0[k], q1[k], (half[k],)),
        box_sdf,
    )


def pole_pairs(track: TrackBatch, path: Path, reach) -> Pairs | None:
    """Poles within reach: their distance at the midpoint minus half the length, tested
    for the poles within reach of an env's ball (None: none)."""
    if track.pole_xy_m.shape[1] == 0:
        return None
    xy, rad, hgt = (
        path.rows(a) for a in (track.pole_xy_m, track.pole_radius_m, track.pole_height_m)
    )
    ball = cylinder_sdf(path.center[:, None], xy, rad, hgt) - path.bound[:, None]
    env, obj = np.nonzero(ball <= np.reshape(reach, (-1, 1)))
    if env.size == 0:
        return None
    seg, obj = path.segments(env, obj)
    e = seg % path.num_envs
    xy, rad, hgt = xy[e, obj], rad[e, obj], hgt[e, obj]
    keep = cylinder_sdf(path.mid[seg], xy, rad, hgt) - path.half_length[seg] <= _reach(reach, e)
    if not keep.any():
        return None
    seg, params = seg[keep], (xy[keep], rad[keep], hgt[keep])
    p0, p1 = path.p0[seg], path.p1[seg]
    return Pairs(
        seg,
        POLE,
        cylinder_sdf(p0, *params)[None],
        cylinder_sdf(p1, *params)[None],
        lambda b, k: (p0[k], p1[k], tuple(a[k] for a in params)),
        cylinder_sdf,
    )
