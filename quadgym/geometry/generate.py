"""Seeded random tracks (level 3) and per-episode pose perturbations (level 2).

:func:`random_track` places ``num_gates`` gates on a closed loop around the origin (angles
evenly spread with jitter, radii and altitudes drawn in their bands), rejects layouts whose
consecutive gates are closer or farther than the spacing limits or turn more than
``max_turn_rad``, faces each gate along the loop (from the previous gate towards the next),
then drops poles uniformly in the loop's bounding square, rejecting any within
``corridor_clearance_m`` of the straight flight corridor between consecutive gates or of the
start. The result is a validated :class:`~quadgym.geometry.track.Track` (so no gate touches
a pole or another gate).

:func:`perturb` moves every gate and obstacle of a :class:`TrackBatch` by uniform draws, the
level-2 randomization of lsy_drone_racing (``config/level2.toml``: gates +-0.15 m in x, y and
+-0.1 rad in yaw, obstacles +-0.15 m in x, y), reproducible by the generator's seed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from quadgym.config import ConfigError, check, is_number
from quadgym.geometry.batch import TrackBatch
from quadgym.geometry.distance import point_segment_distance
from quadgym.geometry.shapes import Gate, Pole, StartPose
from quadgym.geometry.track import Track


@dataclass(frozen=True)
class GeneratorConfig:
    """Settings of :func:`random_track` (lengths m, angles rad; ranges are ``[low, high]``)."""

    num_gates: int = 5
    loop_radius_m: tuple[float, float] = (4.0, 7.0)
    altitude_m: tuple[float, float] = (1.2, 3.0)
    min_gate_distance_m: float = 3.5
    max_gate_distance_m: float = 9.0
    max_turn_rad: float = 1.6
    num_poles: int = 3
    pole_radius_m: float = 0.15
    pole_height_m: float = 4.5
    corridor_clearance_m: float = 1.5
    start_distance_m: float = 3.0
    laps: int = 1
    max_tries: int = 500

    def __post_init__(self) -> None:
        check(self.num_gates >= 2, "generator.num_gates", ">= 2", self.num_gates)
        for key in ("loop_radius_m", "altitude_m"):
            lo, hi = getattr(self, key)
            ok = is_number(lo) and is_number(hi) and 0 < lo <= hi
            check(ok, f"generator.{key}", "[low, high] with 0 < low <= high", [lo, hi])
        check(
            0 < self.min_gate_distance_m < self.max_gate_distance_m,
            "generator.min_gate_distance_m",
            "> 0 and below max_gate_distance_m",
            self.min_gate_distance_m,
        )


def _gate_loop(rng: np.random.Generator, cfg: GeneratorConfig) -> np.ndarray | None:
    """Gate centres ``(G, 3)`` on a jittered loop, or None when the draw breaks a limit."""
    g = cfg.num_gates
    angles = 2 * np.pi * (np.arange(g) + rng.uniform(-0.25, 0.25, g)) / g
    radii = rng.uniform(*cfg.loop_radius_m, g)
    alt = rng.uniform(*cfg.altitude_m, g)
    pts = np.stack([radii * np.cos(angles), radii * np.sin(angles), -alt], axis=1)
    legs = np.roll(pts, -1, axis=0) - pts  # leg i: gate i -> gate i + 1
    length = np.linalg.norm(legs, axis=1)
    if length.min() < cfg.min_gate_distance_m or length.max() > cfg.max_gate_distance_m:
        return None
    unit = legs[:, :2] / np.linalg.norm(legs[:, :2], axis=1, keepdims=True)
    turn = np.arccos(np.clip((unit * np.roll(unit, 1, axis=0)).sum(1), -1.0, 1.0))
    return None if turn.max() > cfg.max_turn_rad else pts


def _poles(rng, cfg: GeneratorConfig, pts: np.ndarray, start: np.ndarray) -> list[Pole] | None:
    """Poles clear of the corridor between consecutive gates and of the start."""
    span = np.abs(pts[:, :2]).max() + 1.0
    a, b = pts, np.roll(pts, -1, axis=0)
    a2 = np.concatenate([a[:, :2], np.zeros((len(a), 1))], 1)
    b2 = np.concatenate([b[:, :2], np.zeros((len(b), 1))], 1)
    a2 = np.concatenate([a2, start[None] * [1, 1, 0]])
    b2 = np.concatenate([b2, (pts[0] * [1, 1, 0])[None]])
    poles: list[Pole] = []
    for _ in range(50 * max(cfg.num_poles, 1)):
        if len(poles) == cfg.num_poles:
            return poles
        xy = rng.uniform(-span, span, 2)
        p = np.array([xy[0], xy[1], 0.0])
        corridor = point_segment_distance(p, a2, b2).min()
        others = min((np.hypot(*(xy - q.position_m)) for q in poles), default=np.inf)
        if corridor > cfg.corridor_clearance_m + cfg.pole_radius_m and others > 1.0:
            poles.append(Pole(tuple(map(float, xy)), cfg.pole_radius_m, cfg.pole_height_m))
    return poles if len(poles) == cfg.num_poles else None


def random_track(rng: np.random.Generator, cfg: GeneratorConfig | None = None) -> Track:
    """A random feasible track (module docstring); raises RuntimeError after ``max_tries``."""
    cfg = cfg or GeneratorConfig()
    for _ in range(cfg.max_tries):
        pts = _gate_loop(rng, cfg)
        if pts is None:
            continue
        heading = np.roll(pts, -1, axis=0) - np.roll(pts, 1, axis=0)  # previous -> next
        yaw = np.arctan2(heading[:, 1], heading[:, 0])
        normal0 = np.array([np.cos(yaw[0]), np.sin(yaw[0]), 0.0])
        start = pts[0] - cfg.start_distance_m * normal0
        poles = _poles(rng, cfg, pts, start)
        if poles is None:
            continue
        gates = tuple(Gate(tuple(map(float, p)), float(y)) for p, y in zip(pts, yaw))
        try:
            return Track(
                gates=gates,
                poles=tuple(poles),
                start=StartPose(tuple(map(float, start)), float(yaw[0])),
                laps=cfg.laps,
                name="random",
            )
        except ConfigError:
            continue  # a gate touches another or a pole: draw again
    raise RuntimeError(f"no feasible random track in {cfg.max_tries} tries; relax {cfg}")


def random_tracks(rng: np.random.Generator, n: int, cfg: GeneratorConfig | None = None):
    """``n`` random tracks as one :class:`TrackBatch` (a pool to draw episodes from)."""
    return TrackBatch.stack([random_track(rng, cfg) for _ in range(n)])


@dataclass(frozen=True)
class PerturbConfig:
    """Half-widths of the uniform level-2 perturbations (lsy_drone_racing level2.toml)."""

    gate_position_m: tuple[float, float, float] = (0.15, 0.15, 0.0)
    gate_yaw_rad: float = 0.1
    obstacle_position_m: tuple[float, float] = (0.15, 0.15)

    def __post_init__(self) -> None:
        for key in ("gate_position_m", "gate_yaw_rad", "obstacle_position_m"):
            value = getattr(self, key)
            widths = value if isinstance(value, (tuple, list)) else (value,)
            ok = all(is_number(v) and v >= 0 for v in widths)
            check(ok, f"perturbation.{key}", "half-widths that are finite and >= 0", value)


def perturb(
    nominal: TrackBatch, rng: np.random.Generator, cfg: PerturbConfig | None = None, mask=None
) -> TrackBatch:
    """Gates and obstacles of ``nominal`` moved by uniform draws (module docstring).

    Every env draws (so the stream does not depend on ``mask``); envs outside ``mask``
    ``(N,)`` keep ``nominal``'s poses.
    """
    cfg = cfg or PerturbConfig()
    n, g = nominal.gate_center_m.shape[:2]
    p, b = nominal.pole_xy_m.shape[1], nominal.box_center_m.shape[1]
    gate_d = rng.uniform(-1, 1, (n, g, 3)) * np.asarray(cfg.gate_position_m)
    yaw_d = rng.uniform(-1, 1, (n, g)) * cfg.gate_yaw_rad
    pole_d = rng.uniform(-1, 1, (n, p, 2)) * np.asarray(cfg.obstacle_position_m)
    box_d = rng.uniform(-1, 1, (n, b, 2)) * np.asarray(cfg.obstacle_position_m)
    box_d = np.concatenate([box_d, np.zeros((n, b, 1))], axis=-1)
    moved = nominal.replace(
        gate_center_m=nominal.gate_center_m + gate_d,
        gate_yaw_rad=nominal.gate_yaw_rad + yaw_d,
        pole_xy_m=nominal.pole_xy_m + pole_d,
        box_center_m=nominal.box_center_m + box_d,
    )
    return moved if mask is None else nominal.where(mask, moved)
