"""One track per env as arrays with a leading env axis: what the batched checks read.

Every env of a batch has the same number of gates G, poles P and boxes B (a level-2
perturbation moves them; a level-3 random track per env comes from one generator setting,
so the counts agree). :meth:`TrackBatch.from_track` repeats one :class:`Track` N times;
:meth:`TrackBatch.stack` stacks N tracks; :meth:`TrackBatch.where` takes envs from another
batch (a reset of some envs).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from quadgym.geometry.shapes import Box, Gate, Pole, frame_bars, rot_z, rot_zy
from quadgym.geometry.track import Track

GATE_FIELDS = (
    "gate_center_m",
    "gate_yaw_rad",
    "gate_pitch_rad",
    "gate_half_opening_m",
    "gate_frame_width_m",
    "gate_depth_m",
)
POLE_FIELDS = ("pole_xy_m", "pole_radius_m", "pole_height_m")
BOX_FIELDS = ("box_center_m", "box_half_m", "box_yaw_rad")
GATE_TABLE = (
    *(f"r{i}{j}" for j in range(3) for i in range(3)),  # gate-to-world R[i, j], by column
    *("cx", "cy", "cz", "half_width", "half_height"),
    *("bar_hx", "flat_hy", "outer_hz"),  # half extents: bars' depth, outer width and height
    *("top_z", "bottom_z", "left_y", "right_y"),  # bar centres in the gate frame
    *("flat_hz", "side_hy", "side_hz"),  # bar half extents: top/bottom z, sides y and z
)
"""Rows of :attr:`TrackBatch.gate_table`; ``GT[name]`` is a row's index. The first
:data:`FRAME_ROWS` place a gate and bound its frame (the broad phase reads only those)."""
FRAME_ROWS = 17
GT = {name: i for i, name in enumerate(GATE_TABLE)}


@dataclass(frozen=True, eq=False)
class TrackBatch:
    """Gates ``(N, G, ...)``, poles ``(N, P, ...)`` and boxes ``(N, B, ...)`` of N tracks.

    Gate fields: centre NED m, yaw and pitch rad, half opening (half width, half height) m,
    frame bar width m, depth m. Poles: axis (north, east) m, radius m, height m. Boxes:
    centre NED m, half extents m, yaw rad. ``laps`` is the lap count of the track(s).
    """

    gate_center_m: np.ndarray
    gate_yaw_rad: np.ndarray
    gate_pitch_rad: np.ndarray
    gate_half_opening_m: np.ndarray
    gate_frame_width_m: np.ndarray
    gate_depth_m: np.ndarray
    pole_xy_m: np.ndarray
    pole_radius_m: np.ndarray
    pole_height_m: np.ndarray
    box_center_m: np.ndarray
    box_half_m: np.ndarray
    box_yaw_rad: np.ndarray
    laps: int = 1

    @classmethod
    def from_track(cls, track: Track, n: int = 1) -> TrackBatch:
        """``track`` repeated for ``n`` envs."""
        return cls.stack([track] * n)

    @classmethod
    def stack(cls, tracks) -> TrackBatch:
        """One env per track; all tracks need the same numbers of gates, poles and boxes."""
        tracks = list(tracks)
        counts = {(t.num_gates, len(t.poles), len(t.boxes)) for t in tracks}
        if len(counts) != 1:
            raise ValueError(f"tracks of one batch need equal gate/pole/box counts, got {counts}")

        def arr(fn, k, shape):
            return np.array([[fn(x) for x in k(t)] for t in tracks], dtype=np.float64).reshape(
                len(tracks), -1, *shape
            )

        gates, poles, boxes = (lambda t: t.gates), (lambda t: t.poles), (lambda t: t.boxes)
        return cls(
            gate_center_m=arr(lambda g: g.center_m, gates, (3,)),
            gate_yaw_rad=arr(lambda g: g.yaw_rad, gates, ()),
            gate_pitch_rad=arr(lambda g: g.pitch_rad, gates, ()),
            gate_half_opening_m=arr(lambda g: (g.width_m / 2, g.height_m / 2), gates, (2,)),
            gate_frame_width_m=arr(lambda g: g.frame_width_m, gates, ()),
            gate_depth_m=arr(lambda g: g.depth_m, gates, ()),
            pole_xy_m=arr(lambda p: p.position_m, poles, (2,)),
            pole_radius_m=arr(lambda p: p.radius_m, poles, ()),
            pole_height_m=arr(lambda p: p.height_m, poles, ()),
            box_center_m=arr(lambda b: b.center_m, boxes, (3,)),
            box_half_m=arr(lambda b: tuple(s / 2 for s in b.size_m), boxes, (3,)),
            box_yaw_rad=arr(lambda b: b.yaw_rad, boxes, ()),
            laps=tracks[0].laps,
        )

    def track(self, i: int, like: Track) -> Track:
        """Env ``i``'s solids as a :class:`Track` (validated), with the start, laps and name
        of ``like`` (its nominal track: a level-2 perturbation moves solids only)."""

        def floats(a) -> tuple[float, ...]:
            return tuple(float(v) for v in a)

        gates = [
            Gate(
                center_m=floats(self.gate_center_m[i, k]),
                yaw_rad=float(self.gate_yaw_rad[i, k]),
                pitch_rad=float(self.gate_pitch_rad[i, k]),
                width_m=float(2.0 * self.gate_half_opening_m[i, k, 0]),
                height_m=float(2.0 * self.gate_half_opening_m[i, k, 1]),
                frame_width_m=float(self.gate_frame_width_m[i, k]),
                depth_m=float(self.gate_depth_m[i, k]),
            )
            for k in range(self.num_gates)
        ]
        poles = [
            Pole(floats(xy), float(r), float(h))
            for xy, r, h in zip(self.pole_xy_m[i], self.pole_radius_m[i], self.pole_height_m[i])
        ]
        boxes = [
            Box(floats(c), floats(2.0 * half), float(yaw))
            for c, half, yaw in zip(self.box_center_m[i], self.box_half_m[i], self.box_yaw_rad[i])
        ]
        return dataclasses.replace(like, gates=tuple(gates), poles=tuple(poles), boxes=tuple(boxes))

    # ------------------------------------------------------------------ sizes
    @property
    def num_envs(self) -> int:
        """N."""
        return self.gate_center_m.shape[0]

    @property
    def num_gates(self) -> int:
        """G, gates per lap."""
        return self.gate_center_m.shape[1]

    # ------------------------------------------------------------------ derived
    @cached_property
    def gate_rotation(self) -> np.ndarray:
        """Gate-to-world rotations ``(N, G, 3, 3)``: columns = normal, right, down."""
        return rot_zy(self.gate_yaw_rad, self.gate_pitch_rad)

    @cached_property
    def box_rotation(self) -> np.ndarray:
        """Box-to-world rotations ``(N, B, 3, 3)``."""
        return rot_z(self.box_yaw_rad)

    @cached_property
    def box_bound_m(self) -> np.ndarray:
        """``(N, B)`` radius of the sphere around each box centre holding the box."""
        return np.linalg.norm(self.box_half_m, axis=-1)

    @cached_property
    def pole_columns(self) -> np.ndarray:
        """``(4, P, N)``: the poles' north, east, radius and height, env last (what the
        nearest-obstacle observation reads per component)."""
        xy = self.pole_xy_m
        return np.stack([xy[..., 0].T, xy[..., 1].T, self.pole_radius_m.T, self.pole_height_m.T])

    @cached_property
    def box_columns(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Centre ``(3, B, N)``, half extents ``(3, B, N)`` and box-to-world R ``(3, 3, B,
        N)`` (``[i, j]`` = R[i, j]) of the boxes, env last."""
        center, half, rot = self.box_center_m, self.box_half_m, self.box_rotation
        return (
            np.ascontiguousarray(center.transpose(2, 1, 0)),
            np.ascontiguousarray(half.transpose(2, 1, 0)),
            np.ascontiguousarray(rot.transpose(2, 3, 1, 0)),
        )

    @property
    def solids(self) -> tuple:
        """What the compiled loops (:mod:`.sweep`, :mod:`.nearby`) read of the solids:
        ``(gate_table, gate_bound_m, G, pole_columns, *box_columns, box_bound_m)``."""
        g = self.num_gates
        return (
            self.gate_table,
            self.gate_bound_m,
            g,
            self.pole_columns,
            *self.box_columns,
            self.box_bound_m,
        )

    @cached_property
    def gate_table(self) -> np.ndarray:
        """``(GATE_ROWS, N G)``: per gate (column ``env * G + gate``, env-major) what a gate
        test needs, named by :data:`GATE_TABLE`, so one ``take`` of a column per env
        gathers it: the gate-to-world rotation column by column (the first: the gate's
        normal), the centre, the half opening, the bar centres' offsets and the bars' half
        extents (:attr:`gate_bars`, gate frame)."""
        n, g = self.gate_center_m.shape[:2]
        bar_c, bar_h = self.gate_bars
        hw, hh = self.gate_half_opening_m[..., 0], self.gate_half_opening_m[..., 1]
        rows = [
            *np.moveaxis(np.swapaxes(self.gate_rotation, -1, -2).reshape(n, g, 9), -1, 0),
            *np.moveaxis(self.gate_center_m, -1, 0),
            hw,
            hh,
            bar_h[..., 0, 0],  # every bar's half depth
            bar_h[..., 0, 1],  # top/bottom bars' half width: the outer half width
            hh + self.gate_frame_width_m,  # the outer half height
            bar_c[..., 0, 2],  # top bar centre z (the bars: top, bottom, left, right)
            bar_c[..., 1, 2],  # bottom bar centre z
            bar_c[..., 2, 1],  # left bar centre y
            bar_c[..., 3, 1],  # right bar centre y
            bar_h[..., 0, 2],  # top/bottom bars' half height
            *np.moveaxis(bar_h[..., 2, 1:], -1, 0),  # side bars' half width, half height
        ]
        return np.stack([np.broadcast_to(r, (n, g)).reshape(n * g) for r in rows])

    @cached_property
    def gate_bars(self) -> tuple[np.ndarray, np.ndarray]:
        """Centres and half extents ``(N, G, 4, 3)`` of the frame bars, in the gate frame."""
        return frame_bars(self.gate_half_opening_m, self.gate_frame_width_m, self.gate_depth_m)

    @cached_property
    def gate_bound_m(self) -> np.ndarray:
        """``(N, G)`` radius of the sphere around each gate centre holding its frame."""
        hw, hh = self.gate_half_opening_m[..., 0], self.gate_half_opening_m[..., 1]
        fw, hd = self.gate_frame_width_m, self.gate_depth_m / 2
        return np.sqrt(hd**2 + (hw + fw) ** 2 + (hh + fw) ** 2)

    @cached_property
    def solid_boxes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Every box-shaped solid: ``(center (N, M, 3), rotation (N, M, 3, 3), half (N, M, 3),
        is_frame (M,))``, the 4 G frame bars (gate by gate) then the B boxes."""
        local_c, half = self.gate_bars
        rot = self.gate_rotation
        n, g = self.gate_center_m.shape[:2]
        center = self.gate_center_m[:, :, None] + np.einsum("ngij,ngkj->ngki", rot, local_c)
        bar_rot = np.broadcast_to(rot[:, :, None], (n, g, 4, 3, 3))
        centers = np.concatenate([center.reshape(n, 4 * g, 3), self.box_center_m], axis=1)
        rots = np.concatenate([bar_rot.reshape(n, 4 * g, 3, 3), self.box_rotation], axis=1)
        halves = np.concatenate([half.reshape(n, 4 * g, 3), self.box_half_m], axis=1)
        is_frame = np.arange(centers.shape[1]) < 4 * g
        return centers, rots, halves, is_frame

    def head(self, k: int) -> TrackBatch:
        """The first ``k`` envs as views (:meth:`subset`): no copy, no recomputation."""
        return self if k == self.num_envs else self.subset(slice(0, k))

    def subset(self, envs) -> TrackBatch:
        """The envs ``envs`` (a slice or an index array), with the derived arrays computed
        so far taken along instead of computed again."""
        names = [f.name for f in dataclasses.fields(self) if f.name != "laps"]
        out = TrackBatch(**{name: getattr(self, name)[envs] for name in names}, laps=self.laps)
        done = self.__dict__
        for name in ("gate_rotation", "box_rotation", "gate_bound_m", "box_bound_m"):
            if name in done:
                out.__dict__[name] = done[name][envs]
        if "gate_bars" in done:
            out.__dict__["gate_bars"] = tuple(a[envs] for a in done["gate_bars"])
        if "solid_boxes" in done:
            *per_env, is_frame = done["solid_boxes"]
            out.__dict__["solid_boxes"] = (*(a[envs] for a in per_env), is_frame)
        if "gate_table" in done:  # env-major columns
            table = done["gate_table"].reshape(len(GATE_TABLE), self.num_envs, -1)[:, envs]
            out.__dict__["gate_table"] = table.reshape(len(GATE_TABLE), -1)
        return out

    # ------------------------------------------------------------------ editing
    def replace(self, **changes) -> TrackBatch:
        """A copy with some arrays replaced (derived arrays are recomputed)."""
        return dataclasses.replace(self, **changes)

    def where(self, mask, other: TrackBatch) -> TrackBatch:
        """Envs where ``mask`` ``(N,)`` is True from ``other``, the rest from ``self``."""
        mask = np.asarray(mask, dtype=bool)
        out = {}
        for f in dataclasses.fields(self):
            if f.name == "laps":
                continue
            mine, theirs = getattr(self, f.name), getattr(other, f.name)
            shape = (-1,) + (1,) * (mine.ndim - 1)
            out[f.name] = np.where(mask.reshape(shape), theirs, mine)
        return self.replace(**out)
