"""A race track: ordered gates, obstacles, a start pose and a lap count, from YAML.

``load_track("loop4")`` reads ``quadgym/configs/track/loop4.yaml`` (or a path) through
:func:`quadgym.config.from_dict`, so an unknown key or a non-finite value raises
:class:`~quadgym.config.ConfigError` naming the dotted field (``track.gates[2].center_m[0]``).
:class:`Track` then checks the layout: every gate above the ground, no gate intersecting a
pole, a box or another gate, the start clear of everything; each error names the field.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

from quadgym.config import (
    ConfigError,
    dump_yaml,
    from_dict,
    load_yaml,
    resolve_config_path,
)
from quadgym.files import atomic_write_text
from quadgym.geometry.distance import box_sdf, min_along_segments
from quadgym.geometry.shapes import Box, Gate, Pole, StartPose, rot_z

PREFIX = "track"


@dataclass(frozen=True)
class Track:
    """Gates in passing order, obstacles, start pose and laps (YAML keys = fields)."""

    gates: tuple[Gate, ...] = ()
    poles: tuple[Pole, ...] = ()
    boxes: tuple[Box, ...] = ()
    start: StartPose = field(default_factory=StartPose)
    laps: int = 1
    name: str = ""
    description: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "gates", tuple(self.gates))
        object.__setattr__(self, "poles", tuple(self.poles))
        object.__setattr__(self, "boxes", tuple(self.boxes))
        validate_track(self)

    @property
    def num_gates(self) -> int:
        """Gates per lap."""
        return len(self.gates)


def load_track(name: str | os.PathLike) -> Track:
    """A track file (a path, or a packaged name in ``configs/track/``), fully validated."""
    path = resolve_config_path(name, "track")
    data = load_yaml(path)
    data.setdefault("name", path.stem)
    return from_dict(Track, data, prefix=PREFIX)


def save_track(track: Track, path: str | os.PathLike) -> None:
    """Write ``track`` as a track file that :func:`load_track` reads back equal (atomic)."""
    atomic_write_text(path, dump_yaml(track))


# --------------------------------------------------------------------------- validation
def _obb(center, rotation, half) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return np.asarray(center, float), np.asarray(rotation, float), np.asarray(half, float)


def obb_overlap(a, b, margin_m: float = 0.0) -> bool:
    """Whether two oriented boxes ``(center (3,), rotation (3, 3), half (3,))`` overlap.

    Separating-axis test over the 15 candidate axes (the 3 + 3 face normals and their 9 cross
    products; Gottschalk, Lin and Manocha, "OBBTree", SIGGRAPH 1996); ``margin_m`` inflates
    both boxes.
    """
    (ca, ra, ha), (cb, rb, hb) = a, b
    axes = [ra[:, i] for i in range(3)] + [rb[:, i] for i in range(3)]
    axes += [np.cross(ra[:, i], rb[:, j]) for i in range(3) for j in range(3)]
    d = cb - ca
    for axis in axes:
        norm = np.linalg.norm(axis)
        if norm < 1e-9:  # parallel edges: the face axes already cover this direction
            continue
        axis = axis / norm
        reach_a = np.abs(ra.T @ axis) @ ha + margin_m
        reach_b = np.abs(rb.T @ axis) @ hb + margin_m
        if abs(d @ axis) > reach_a + reach_b:
            return False
    return True


def _pole_hits_box(pole: Pole, box) -> bool:
    """Whether a pole's solid cylinder intersects an oriented box (its axis within radius)."""
    center, rotation, half = box
    base = np.array([pole.position_m[0], pole.position_m[1], 0.0])
    top = base - np.array([0.0, 0.0, pole.height_m])

    def sdf(p):
        return box_sdf((p - center) @ rotation, half)

    dist, _ = min_along_segments(sdf, base[None], top[None])
    return bool(dist[0] <= pole.radius_m)


def _box_obb(box: Box):
    return _obb(box.center_m, rot_z(np.float64(box.yaw_rad)), np.asarray(box.size_m) / 2)


def gate_obb(gate: Gate):
    """The gate's outer box (frame and opening) ``(center, rotation, half)``."""
    return _obb(gate.center_m, gate.rotation, gate.outer_half_m)


def _check_gates(track: Track) -> None:
    boxes = [_box_obb(b) for b in track.boxes]
    gates = [gate_obb(g) for g in track.gates]
    for i, obb in enumerate(gates):
        where = f"{PREFIX}.gates[{i}].center_m"
        lowest_z = obb[0][2] + np.abs(obb[1][2]) @ obb[2]
        if lowest_z > 0.0:
            raise ConfigError(
                f"{where}: the gate reaches {lowest_z:.3f} m below the ground "
                "(z is down; the whole frame must have z <= 0)"
            )
        for j, pole in enumerate(track.poles):
            if _pole_hits_box(pole, obb):
                raise ConfigError(
                    f"{where}: gate {i} intersects pole {j} "
                    f"(track.poles[{j}] at {list(pole.position_m)})"
                )
        for j, box in enumerate(boxes):
            if obb_overlap(obb, box):
                raise ConfigError(f"{where}: gate {i} intersects box {j} (track.boxes[{j}])")
        for j in range(i):
            if obb_overlap(obb, gates[j]):
                raise ConfigError(f"{where}: gate {i} overlaps gate {j} (track.gates[{j}])")


def _check_start(track: Track) -> None:
    p = np.asarray(track.start.position_m, dtype=np.float64)
    where = f"{PREFIX}.start.position_m"
    if p[2] > 0.0:
        raise ConfigError(f"{where}: z = {p[2]} is below the ground (z is down, must be <= 0)")
    for j, pole in enumerate(track.poles):
        radial = np.hypot(p[0] - pole.position_m[0], p[1] - pole.position_m[1])
        if radial <= pole.radius_m and p[2] >= -pole.height_m:
            raise ConfigError(f"{where}: the start is inside pole {j} (track.poles[{j}])")
    for j, (center, rotation, half) in enumerate(_box_obb(b) for b in track.boxes):
        if box_sdf((p - center) @ rotation, half) <= 0.0:
            raise ConfigError(f"{where}: the start is inside box {j} (track.boxes[{j}])")


def validate_track(track: Track) -> None:
    """Raise ConfigError naming the field when the layout is impossible (module docstring)."""
    if not track.gates:
        raise ConfigError(f"{PREFIX}.gates: a track needs at least one gate")
    if isinstance(track.laps, bool) or not isinstance(track.laps, int) or track.laps < 1:
        raise ConfigError(f"{PREFIX}.laps: must be an integer >= 1, got {track.laps!r}")
    for key, items, cls in (
        ("gates", track.gates, Gate),
        ("poles", track.poles, Pole),
        ("boxes", track.boxes, Box),
    ):
        for i, item in enumerate(items):
            if not isinstance(item, cls):
                raise ConfigError(f"{PREFIX}.{key}[{i}]: expected a {cls.__name__}, got {item!r}")
    _check_gates(track)
    _check_start(track)
