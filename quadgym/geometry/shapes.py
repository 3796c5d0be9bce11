"""Gates, poles and boxes of a race track (world frame NED, docs/model.md "Frames").

Every shape is a frozen dataclass whose fields are the YAML keys of a track file
(``quadgym/configs/track/*.yaml``, docs/racing.md). Geometry conventions:

* A **gate** is a square frame around an opening. Its own frame has x along the pass
  direction (the gate normal), y to the right of the opening, z down; the gate-to-world
  rotation is ``Rz(yaw) Ry(pitch)`` (the Z-Y-X convention of docs/model.md, no roll). The
  frame is 4 bars of cross-section ``frame_width_m`` x ``depth_m`` around the inner opening
  ``width_m`` x ``height_m``; the gate plane is ``x = 0`` in the gate frame.
* A **pole** is a solid vertical cylinder standing on the ground: axis at ``position_m``
  (north, east), from ``z = 0`` up to ``z = -height_m``.
* A **box** is a solid box rotated by ``yaw_rad`` about the vertical, ``size_m`` its full
  extents along its own x, y, z.

The default opening (1.5 m square) is a quadgym choice for the 0.62 m motor-to-motor vehicle
of docs/model.md, the size of the gates in the drone-racing work the issue cites (Kaufmann
et al., Nature 2023); the Crazyflie tracks of lsy_drone_racing (``config/level*.toml``) use
smaller gates for a smaller vehicle.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from quadgym.config import is_number

Vec3 = tuple[float, float, float]


def rot_z(yaw_rad: np.ndarray) -> np.ndarray:
    """``Rz(yaw)`` as ``(..., 3, 3)``: rotation about the NED z axis (docs/model.md)."""
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    z, o = np.zeros_like(c), np.ones_like(c)
    return np.stack(
        [np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2
    )


def rot_zy(yaw_rad: np.ndarray, pitch_rad: np.ndarray) -> np.ndarray:
    """``Rz(yaw) Ry(pitch)`` as ``(..., 3, 3)``: a gate's frame in the world."""
    c, s = np.cos(pitch_rad), np.sin(pitch_rad)
    z, o = np.zeros_like(c), np.ones_like(c)
    ry = np.stack([np.stack([c, z, s], -1), np.stack([z, o, z], -1), np.stack([-s, z, c], -1)], -2)
    return rot_z(yaw_rad) @ ry


# ValueError, not ConfigError: quadgym.config.from_dict prefixes it with the dotted field of
# the shape (``track.gates[2]: width_m ...``).
def _check_positive(**values: float) -> None:
    for name, value in values.items():
        if not (is_number(value) and value > 0):
            raise ValueError(f"{name} must be a finite number > 0, got {value!r}")


def _check_finite(name: str, values) -> None:
    if not all(map(is_number, values)):
        raise ValueError(f"{name} must hold finite numbers, got {list(values)!r}")


@dataclass(frozen=True)
class Gate:
    """A square gate (module docstring): centre NED m, yaw and pitch rad, sizes m."""

    center_m: Vec3 = (0.0, 0.0, -1.5)
    yaw_rad: float = 0.0
    pitch_rad: float = 0.0
    width_m: float = 1.5
    height_m: float = 1.5
    frame_width_m: float = 0.2
    depth_m: float = 0.1

    def __post_init__(self) -> None:
        _check_finite("center_m", self.center_m)
        _check_finite("yaw_rad", (self.yaw_rad,))
        _check_finite("pitch_rad", (self.pitch_rad,))
        _check_positive(
            width_m=self.width_m,
            height_m=self.height_m,
            frame_width_m=self.frame_width_m,
            depth_m=self.depth_m,
        )

    @property
    def outer_half_m(self) -> np.ndarray:
        """Half extents ``(3,)`` of the whole gate (frame and opening) in the gate frame."""
        return np.array(
            [
                self.depth_m / 2,
                self.width_m / 2 + self.frame_width_m,
                self.height_m / 2 + self.frame_width_m,
            ]
        )

    @property
    def rotation(self) -> np.ndarray:
        """Gate-to-world rotation ``(3, 3)``, ``Rz(yaw) Ry(pitch)``."""
        return rot_zy(np.float64(self.yaw_rad), np.float64(self.pitch_rad))


@dataclass(frozen=True)
class Pole:
    """A vertical pole on the ground: axis (north, east) m, radius m, height m."""

    position_m: tuple[float, float] = (0.0, 0.0)
    radius_m: float = 0.15
    height_m: float = 4.0

    def __post_init__(self) -> None:
        _check_finite("position_m", self.position_m)
        _check_positive(radius_m=self.radius_m, height_m=self.height_m)


@dataclass(frozen=True)
class Box:
    """A solid box: centre NED m, full size along its own axes m, yaw rad."""

    center_m: Vec3 = (0.0, 0.0, -1.0)
    size_m: Vec3 = (1.0, 1.0, 2.0)
    yaw_rad: float = 0.0

    def __post_init__(self) -> None:
        _check_finite("center_m", self.center_m)
        _check_finite("yaw_rad", (self.yaw_rad,))
        for i, v in enumerate(self.size_m):
            _check_positive(**{f"size_m[{i}]": v})


@dataclass(frozen=True)
class StartPose:
    """Where the vehicle starts: NED position m and yaw rad."""

    position_m: Vec3 = (0.0, 0.0, -1.0)
    yaw_rad: float = 0.0

    def __post_init__(self) -> None:
        _check_finite("position_m", self.position_m)
        _check_finite("yaw_rad", (self.yaw_rad,))


def frame_bars(half_opening_m: np.ndarray, frame_width_m, depth_m) -> tuple[np.ndarray, np.ndarray]:
    """Centres and half extents ``(..., 4, 3)`` of a gate's 4 bars, in the gate frame.

    Args:
        half_opening_m: ``(..., 2)`` half width (y) and half height (z) of the opening.
        frame_width_m: ``(...)`` bar width.
        depth_m: ``(...)`` bar depth along the gate normal.
    """
    hw, hh = half_opening_m[..., 0], half_opening_m[..., 1]
    fw = np.asarray(frame_width_m, dtype=np.float64)
    hd = np.asarray(depth_m, dtype=np.float64) / 2
    zero = np.zeros_like(hw)
    # top and bottom bars span the full outer width; the side bars fill the opening height
    centers = np.stack(
        [
            np.stack([zero, zero, -(hh + fw / 2)], -1),
            np.stack([zero, zero, hh + fw / 2], -1),
            np.stack([zero, -(hw + fw / 2), zero], -1),
            np.stack([zero, hw + fw / 2, zero], -1),
        ],
        -2,
    )
    horiz = np.stack([hd + zero, hw + fw, fw / 2 + zero], -1)
    vert = np.stack([hd + zero, fw / 2 + zero, hh], -1)
    halves = np.stack([horiz, horiz, vert, vert], -2)
    return centers, halves
