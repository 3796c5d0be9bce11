"""The scene schema of the flight report: what the browser viewer draws, task-independent.

A report holds *episodes*; an episode holds one *run* per agent (the same seeded start) and the
*world* they fly in: waypoints, a reference path, race gates (in passing order) and obstacles,
landing pads. A run holds one or more *drones* (a fleet is K drones per frame), each a time
series of position and attitude sampled every ``dt_s`` (and, in a fleet, of its own target),
plus the run's target, progress (waypoints reached or gates passed) and rotor commands.

Frames and units: world NED metres (docs/model.md "Frames"); attitudes are body-to-world unit
quaternions ``(q0, q1, q2, q3)`` (scalar first, docs/model.md); the viewer draws east-north-up.
The vehicle's rotor layout is data: the arm angles measured in the body x-y plane from the
body x axis (front) towards body y (right); ``"+"`` is ``0, 90, 180, 270`` degrees (rotor 1
front, docs/model.md "Mixer"), an ``"X"`` vehicle would be ``45, 135, 225, 315``.

Every class has ``to_json()`` giving plain lists (numbers rounded to :data:`DECIMALS`
places, i.e. 0.1 mm and 1e-4 of a quaternion, which keeps the inlined data small).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

SCHEMA_VERSION = 1
DECIMALS = 4
PLUS_ARM_ANGLES_RAD = (0.0, 0.5 * math.pi, math.pi, 1.5 * math.pi)
X_ARM_ANGLES_RAD = tuple(a + 0.25 * math.pi for a in PLUS_ARM_ANGLES_RAD)


def _flat(values, name: str, width: int) -> list[float]:
    """``values`` ``(n, width)`` as one rounded flat list; ValueError on a bad shape or NaN."""
    arr = np.asarray(values, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != width:
        raise ValueError(f"{name} must have shape (n, {width}), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains non-finite values")
    return np.round(arr, DECIMALS).ravel().tolist()


def _point(values, name: str, size: int = 3) -> list[float]:
    return _flat(np.reshape(np.asarray(values, dtype=np.float64), (1, size)), name, size)


@dataclass(frozen=True)
class Vehicle:
    """How a drone is drawn: arm length, arm angles (body frame, from data) and rotor size."""

    arm_length_m: float
    arm_angles_rad: Sequence[float] = PLUS_ARM_ANGLES_RAD
    rotor_radius_m: float | None = None  # default: 0.35 arm lengths

    def to_json(self) -> dict:
        """The viewer's ``vehicle`` entry."""
        if not (math.isfinite(self.arm_length_m) and self.arm_length_m > 0):
            raise ValueError(f"arm_length_m must be a number > 0, got {self.arm_length_m!r}")
        radius = 0.35 * self.arm_length_m if self.rotor_radius_m is None else self.rotor_radius_m
        return {
            "arm_length_m": float(self.arm_length_m),
            "arm_angles_rad": [round(float(a), 6) for a in self.arm_angles_rad],
            "rotor_radius_m": float(radius),
        }


@dataclass(frozen=True)
class Gate:
    """A race gate: a frame of 4 bars around an opening (docs/racing.md, geometry.shapes).

    Args:
        centre_m: centre of the opening, NED world (m).
        yaw_rad: heading of the gate's normal (the flight direction) from north towards east.
        inner_m: ``(width, height)`` of the opening (m).
        frame_m: width of the frame bars around the opening (m).
        pitch_rad: tilt of the gate, the gate-to-world rotation being ``Rz(yaw) Ry(pitch)``.
        depth_m: depth of the bars along the normal (m); default half the bar width.
    """

    centre_m: Sequence[float]
    yaw_rad: float
    inner_m: tuple[float, float]
    frame_m: float
    pitch_rad: float = 0.0
    depth_m: float | None = None

    def to_json(self) -> dict:
        """The viewer's gate entry."""
        depth = 0.5 * self.frame_m if self.depth_m is None else self.depth_m
        return {
            "kind": "gate",
            "centre_m": _point(self.centre_m, "gate.centre_m"),
            "yaw_rad": float(self.yaw_rad),
            "pitch_rad": float(self.pitch_rad),
            "inner_m": _point(self.inner_m, "gate.inner_m", 2),
            "frame_m": float(self.frame_m),
            "depth_m": float(depth),
        }


@dataclass(frozen=True)
class Pad:
    """A landing pad: a disc on the ground, centre (NED m) and radius (m)."""

    centre_m: Sequence[float]
    radius_m: float

    def to_json(self) -> dict:
        """The viewer's pad entry."""
        return {
            "kind": "pad",
            "centre_m": _point(self.centre_m, "pad.centre_m"),
            "radius_m": float(self.radius_m),
        }


@dataclass(frozen=True)
class Cylinder:
    """A vertical cylinder (a pole): centre of its axis (NED), radius and height (m)."""

    centre_m: Sequence[float]
    radius_m: float
    height_m: float

    def to_json(self) -> dict:
        """The viewer's obstacle entry."""
        return {
            "kind": "cylinder",
            "centre_m": _point(self.centre_m, "cylinder.centre_m"),
            "radius_m": float(self.radius_m),
            "height_m": float(self.height_m),
        }


@dataclass(frozen=True)
class Box:
    """A box: centre (NED), size along its own north/east/down axes (m), yaw (rad)."""

    centre_m: Sequence[float]
    size_m: Sequence[float]
    yaw_rad: float = 0.0

    def to_json(self) -> dict:
        """The viewer's obstacle entry."""
        return {
            "kind": "box",
            "centre_m": _point(self.centre_m, "box.centre_m"),
            "size_m": _point(self.size_m, "box.size_m"),
            "yaw_rad": float(self.yaw_rad),
        }


@dataclass(frozen=True)
class Drone:
    """One drone's samples: position ``(n, 3)`` NED m, quaternion ``(n, 4)`` body-to-world,
    and, for a drone of a fleet, its own target ``(n, 3)`` NED m."""

    position_m: np.ndarray
    quaternion: np.ndarray
    target_m: np.ndarray | None = None

    def to_json(self) -> dict:
        """The viewer's drone entry (flat arrays)."""
        p = _flat(self.position_m, "drone.position_m", 3)
        q = _flat(self.quaternion, "drone.quaternion", 4)
        if len(p) // 3 != len(q) // 4:
            raise ValueError(f"drone has {len(p) // 3} positions but {len(q) // 4} attitudes")
        out = {"p": p, "q": q}
        if self.target_m is not None:
            out["t"] = _flat(self.target_m, "drone.target_m", 3)
            if len(out["t"]) != len(p):
                raise ValueError(
                    f"drone has {len(p) // 3} positions but {len(out['t']) // 3} targets"
                )
        return out


@dataclass(frozen=True)
class Run:
    """One agent's flight in an episode: its drones and what the time plots show.

    Args:
        agent: index into the report's agent list.
        drones: one :class:`Drone` per vehicle (all with the same sample count n).
        target_m: ``(n, 3)`` current target of drone 0 (NED), or None.
        rotor_rad_s: ``(n, 4)`` rotor-speed commands of drone 0, or None.
        progress: ``(n,)`` waypoints reached or gates passed at each sample, or None.
        ended_s: when the episode ended (samples after it are frozen copies).
        reason: why it ended (``time_limit``, ``ground``, ...).
        success: the env's is_success.
        final_error_m: distance to the target at the end (m).
    """

    agent: int
    drones: Sequence[Drone]
    target_m: np.ndarray | None = None
    rotor_rad_s: np.ndarray | None = None
    progress: np.ndarray | None = None
    ended_s: float = 0.0
    reason: str = ""
    success: bool = False
    final_error_m: float | None = None

    def to_json(self) -> dict:
        """The viewer's run entry."""
        if not self.drones:
            raise ValueError("a run needs at least one drone")
        drones = [d.to_json() for d in self.drones]
        n = len(drones[0]["p"]) // 3
        if any(len(d["p"]) // 3 != n for d in drones):
            raise ValueError("every drone of a run must have the same number of samples")
        out = {"agent": int(self.agent), "n": n, "drones": drones}
        for key, values, width in (("target", self.target_m, 3), ("rotor", self.rotor_rad_s, 4)):
            if values is not None:
                out[key] = _flat(values, f"run.{key}", width)
                if len(out[key]) // width != n:
                    raise ValueError(f"run.{key} has {len(out[key]) // width} samples, not {n}")
        if self.progress is not None:
            out["progress"] = np.asarray(self.progress, dtype=np.int64).ravel().tolist()
            if len(out["progress"]) != n:
                raise ValueError(f"run.progress has {len(out['progress'])} samples, not {n}")
        dist = self.final_error_m
        finite = dist is not None and math.isfinite(dist)
        return out | {
            "ended_s": round(float(self.ended_s), 6),
            "reason": str(self.reason),
            "success": bool(self.success),
            "final_error_m": float(dist) if finite else None,
        }


@dataclass(frozen=True)
class Episode:
    """One seeded start flown by every agent, and the world drawn around it."""

    index: int
    dt_s: float
    runs: Sequence[Run]
    waypoints_m: np.ndarray | None = None  # (m, 3) NED, drawn as markers joined in order
    path_m: np.ndarray | None = None  # (p, 3) NED reference path, drawn as a dashed line
    gates: Sequence[Gate] = ()  # in passing order
    obstacles: Sequence[Cylinder | Box] = field(default_factory=tuple)
    pads: Sequence[Pad] = ()
    laps: int = 1  # a race's laps: a run's progress counts gates over every lap

    def to_json(self) -> dict:
        """The viewer's episode entry."""
        if not (math.isfinite(self.dt_s) and self.dt_s > 0):
            raise ValueError(f"dt_s must be a number > 0, got {self.dt_s!r}")
        world = {
            "waypoints": []
            if self.waypoints_m is None
            else _flat(self.waypoints_m, "waypoints", 3),
            "path": [] if self.path_m is None else _flat(self.path_m, "path", 3),
            "gates": [g.to_json() for g in self.gates],
            "obstacles": [o.to_json() for o in self.obstacles],
            "pads": [p.to_json() for p in self.pads],
            "laps": int(self.laps),
        }
        return {
            "index": int(self.index),
            "dt_s": float(self.dt_s),
            "runs": [r.to_json() for r in self.runs],
            "world": world,
        }
