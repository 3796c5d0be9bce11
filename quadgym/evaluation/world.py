"""The world of recorded episodes, for videos and plots: race tracks and fleet groups.

Everything here reads a :class:`~quadgym.evaluation.rollout.Trajectories` only:

* ``world``: the task's ``episode_world`` at reset, env axis first. A race episode's own
  gates, poles and boxes (the :class:`~quadgym.geometry.TrackBatch` arrays; level 2 and 3
  give every episode a track of its own) come back as a one-env TrackBatch from
  :func:`episode_track`;
* ``meta``: a race's ``laps`` and ``vehicle_radius_m``; a fleet's ``num_drones`` K (episode
  ``g`` is rows ``g K .. g K + K - 1``), ``collision_radius_m`` and ``safety_distance_m``.

Points are world NED metres (docs/model.md "Frames"); a gate's own frame is x along its
normal, y right, z down, rotated into the world by ``Rz(yaw) Ry(pitch)``
(:mod:`quadgym.geometry.shapes`).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from quadgym.geometry import TrackBatch, gate_passes

# The corners of a rectangle in the gate plane, as a closed loop of (right, down) signs.
_LOOP = np.array([[1.0, 1.0], [1.0, -1.0], [-1.0, -1.0], [-1.0, 1.0], [1.0, 1.0]])
_BOX_SIGNS = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
BOX_FACES = ((0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5))


def drones_per_episode(traj) -> int:
    """K: the rows of one episode (a fleet's drones; 1 for a single vehicle)."""
    return int(traj.meta.get("num_drones", 1))


def episode_count(traj) -> int:
    """Episodes (env groups) recorded: rows / K."""
    return traj.episodes // drones_per_episode(traj)


def episode_rows(traj, ep: int) -> np.ndarray:
    """The recorded rows of episode ``ep``: one, or its K drones in label order."""
    k = drones_per_episode(traj)
    return np.arange(ep * k, (ep + 1) * k)


def episode_track(traj, ep: int, copies: int = 1) -> TrackBatch | None:
    """The track episode ``ep`` flew (``copies`` envs of it), None without a race world."""
    if "gate_center_m" not in traj.world:
        return None
    names = [f.name for f in dataclasses.fields(TrackBatch) if f.name != "laps"]
    arrays = {k: np.repeat(traj.world[k][ep : ep + 1], copies, axis=0) for k in names}
    return TrackBatch(**arrays, laps=int(traj.meta.get("laps", 1)))


def _in_gate_plane(track: TrackBatch, half_m: np.ndarray) -> np.ndarray:
    """Closed rectangles ``(G, 5, 3)`` NED of half extents ``half_m`` ``(G, 2)`` (right,
    down) in each gate's plane, around its centre."""
    local = np.zeros((*half_m.shape[:1], len(_LOOP), 3))
    local[..., 1:] = _LOOP[None] * half_m[:, None, :]
    rot = track.gate_rotation[0]
    return track.gate_center_m[0][:, None] + np.einsum("gij,gkj->gki", rot, local)


def gate_outlines(track: TrackBatch) -> tuple[np.ndarray, np.ndarray]:
    """``(opening, outer)``: each gate's inner opening and the outer edge of its frame as
    closed loops ``(G, 5, 3)`` NED (env 0 of ``track``)."""
    half = track.gate_half_opening_m[0]
    outer = half + track.gate_frame_width_m[0][:, None]
    return _in_gate_plane(track, half), _in_gate_plane(track, outer)


def gate_frame_quads(track: TrackBatch) -> np.ndarray:
    """The 4 bars of each gate frame as quads in the gate plane, ``(G, 4, 4, 3)`` NED:
    the ring between the opening and the outer edge cut at the corners."""
    inner, outer = gate_outlines(track)
    quads = [
        np.stack([inner[:, i], inner[:, i + 1], outer[:, i + 1], outer[:, i]], axis=1)
        for i in range(4)
    ]
    return np.stack(quads, axis=1)


def box_corners(track: TrackBatch) -> np.ndarray:
    """The 8 corners ``(B, 8, 3)`` NED of each box (env 0); faces index :data:`BOX_FACES`."""
    half = track.box_half_m[0][:, None, :] * _BOX_SIGNS[None]
    return track.box_center_m[0][:, None] + np.einsum("bij,bkj->bki", track.box_rotation[0], half)


def pole_rings(track: TrackBatch, facets: int = 16) -> tuple[np.ndarray, np.ndarray]:
    """``(bottom, top)`` outlines ``(P, facets + 1, 3)`` NED of each pole (env 0)."""
    ang = np.linspace(0.0, 2.0 * np.pi, facets + 1)
    ring = np.stack([np.cos(ang), np.sin(ang)], axis=-1)
    xy = track.pole_xy_m[0][:, None] + track.pole_radius_m[0][:, None, None] * ring[None]
    bottom = np.concatenate([xy, np.zeros((*xy.shape[:2], 1))], axis=-1)
    top = bottom.copy()
    top[..., 2] = -track.pole_height_m[0][:, None]
    return bottom, top


def world_points(track: TrackBatch) -> np.ndarray:
    """Points ``(M, 3)`` NED that a view of the whole track must hold."""
    _, outer = gate_outlines(track)
    bottom, top = pole_rings(track, 4)
    parts = [outer.reshape(-1, 3), bottom.reshape(-1, 3), top.reshape(-1, 3)]
    return np.concatenate([*parts, box_corners(track).reshape(-1, 3)])


def gate_pass_samples(traj, ep: int) -> np.ndarray:
    """The sample index right after each gate pass of episode ``ep``, in order (empty when
    none or no race world).

    Counted by :func:`quadgym.geometry.gate_passes` on the recorded control-step path (each
    segment one env, one call per gate), with the task's vehicle radius; the env counts on
    every physics substep, so a pass grazing the opening's edge may differ: the episode's
    final count is ``end_info["gates_passed"]``.
    """
    length = int(traj.length[ep])
    track = episode_track(traj, ep, copies=max(length, 1))
    if track is None or length == 0:
        return np.zeros(0, dtype=np.int64)
    pos = traj.position[: length + 1, ep]
    radius = float(traj.meta.get("vehicle_radius_m", 0.0))
    total = track.num_gates * int(traj.meta.get("laps", 1))
    out, start = [], 0
    for gate in range(total):
        passed = gate_passes(track, np.full(length, gate), pos[:-1], pos[1:], radius).count > 0
        after = np.flatnonzero(passed[start:])
        if not after.size:
            break
        start += int(after[0]) + 1
        out.append(start)
    return np.asarray(out, dtype=np.int64)
