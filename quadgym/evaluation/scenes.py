"""The viewer's episodes of one cell: the recorded flights and the task's world as scenes.

:func:`cell_episodes` turns one cell's :class:`~quadgym.evaluation.rollout.Trajectories` (one per
agent, the same seeded starts) into the episodes of :mod:`quadgym.report.scene`, decimated to
the display rate. What each task kind puts in (docs/report.md "What is drawn"):

- every task: each drone with its attitude, trail and rotor commands, and its current target;
- waypoints: every waypoint of the episode in order (the task's ``episode_world``), and per
  run its progress (waypoints reached at each sample), so the ones not reached are drawn
  apart; other single-drone tasks: the distinct targets (hover's point) or, for a target
  that moves (track, land), its path;
- race: every gate (pose, opening, frame bars), pole and box of the episode's track, the
  path start - gate 1 - ... in passing order, the laps and per run the gates passed at each
  sample; a run's target is the centre of its next gate;
- fleets (``meta["num_drones"]`` K > 1): the K rows of a group are one episode with one run
  of K drones per agent, each drone with its own target;
- land: the pad.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from quadgym.evaluation.rollout import Trajectories
from quadgym.report import Box, Cylinder, Drone, Episode, Gate, Pad, Run
from quadgym.tasks.core import quaternion_from_euler

DISPLAY_HZ = 25.0  # samples per second kept for the viewer
MAX_WAYPOINTS = 10  # more distinct targets than this in an episode: a moving reference path


def sample_indices(length: int, stride: int) -> np.ndarray:
    """Samples ``0, stride, 2 stride, ...`` of an episode of ``length`` steps, plus its last."""
    idx = np.arange(0, length + 1, stride)
    return idx if idx[-1] == length else np.append(idx, length)


def group_size(traj: Trajectories) -> int:
    """Rows per episode: the K drones of a fleet, else 1."""
    return int(traj.meta.get("num_drones", 1))


def cell_episodes(
    trajs: Sequence[Trajectories],
    agents: Sequence[str],
    episodes: int,
    display_hz: float = DISPLAY_HZ,
) -> list[dict[str, Any]]:
    """The first ``episodes`` episodes of every agent of one cell, as viewer JSON.

    Args:
        trajs: one Trajectories per agent, rolled out on the same seed.
        agents: the report's agent names (a run's ``agent`` is an index into it).
        episodes: how many episodes to keep (at most the recorded ones).
        display_hz: samples per second kept (every ``round(control_hz / display_hz)``-th).
    """
    if not trajs:
        return []
    dt = trajs[0].dt
    stride = max(1, round(1.0 / (dt * display_hz)))
    k = group_size(trajs[0])
    index = {name: i for i, name in enumerate(agents)}
    out = []
    for ep in range(min(episodes, min(t.episodes for t in trajs) // k)):
        rows = np.arange(ep * k, (ep + 1) * k)
        runs = [_run(t, index[t.agent], rows, stride) for t in trajs]
        out.append(Episode(ep, dt * stride, runs, **_world(trajs, rows, stride)).to_json())
    return out


# --------------------------------------------------------------------------- runs
def _run(traj: Trajectories, agent: int, rows: np.ndarray, stride: int) -> Run:
    """One agent's run of the episode of ``rows`` (a fleet's rows start and end together)."""
    r0 = int(rows[0])
    length = int(traj.length[r0])
    idx = sample_indices(length, stride)
    fleet = len(rows) > 1
    drones = [_drone(traj, int(r), idx, own_target=fleet) for r in rows]
    # The command applied from sample k (the last sample shows the last command applied).
    cmd_idx = np.clip(np.minimum(idx, length - 1), 0, max(traj.rotor_commands.shape[0] - 1, 0))
    rotor = traj.rotor_commands[cmd_idx, r0] if traj.rotor_commands.shape[0] else None
    counted = traj.progress is not None and (
        "waypoints_m" in traj.world or "gate_center_m" in traj.world
    )
    progress = traj.progress[idx, r0] if counted else None  # waypoints reached, gates passed
    return Run(
        agent=agent,
        drones=drones,
        target_m=_run_target(traj, r0, idx, progress),
        rotor_rad_s=rotor,
        progress=progress,
        ended_s=length * traj.dt,
        reason=_reason(traj, r0),
        success=bool(traj.success[r0]),
        final_error_m=float(np.max(traj.final_error_m[rows])),  # a fleet: its worst drone
    )


def _drone(traj: Trajectories, row: int, idx: np.ndarray, own_target: bool) -> Drone:
    euler = traj.attitude[idx, row]
    quat = np.stack(quaternion_from_euler(euler[:, 0], euler[:, 1], euler[:, 2]), axis=1)
    target = traj.target[idx, row] if own_target else None
    return Drone(traj.position[idx, row], quat, target)


def _run_target(traj: Trajectories, row: int, idx: np.ndarray, progress) -> np.ndarray:
    """The target drawn and plotted: the recorded one; in a race the next gate's centre."""
    centres = traj.world.get("gate_center_m")
    if centres is None or progress is None:
        return traj.target[idx, row]
    g = centres.shape[1]
    total = g * int(traj.meta.get("laps", 1))
    return centres[row, np.minimum(progress, total - 1) % g]


def _reason(traj: Trajectories, row: int) -> str:
    """The end reason, with the colliding drones or the solid hit where recorded."""
    reason = str(traj.reason[row])
    if reason != "collision":
        return reason
    pair = traj.end_info.get("collision_pair")
    if pair is not None and pair[row][0] >= 0:
        return f"collision (drones {pair[row][0]}-{pair[row][1]})"
    kind = traj.end_info.get("collision_kind")
    return f"collision ({kind[row]})" if kind is not None and kind[row] else reason


# --------------------------------------------------------------------------- world
def _world(trajs: Sequence[Trajectories], rows: np.ndarray, stride: int) -> dict[str, Any]:
    """The Episode fields of the world of ``rows`` (module docstring)."""
    first, r0 = trajs[0], int(rows[0])
    world = first.world
    out: dict[str, Any] = {"waypoints_m": None, "path_m": None}
    if "pad_xy_m" in first.meta:
        x, y = first.meta["pad_xy_m"]
        out["pads"] = [Pad([x, y, 0.0], float(first.meta.get("pad_radius_m", 0.1)))]
    if "gate_center_m" in world:
        return out | race_world(world, r0, int(first.meta.get("laps", 1)))
    if "waypoints_m" in world:
        return out | {"waypoints_m": world["waypoints_m"][r0]}
    if len(rows) > 1:  # a fleet: each drone carries its own target
        return out
    return out | _targets_seen(trajs, r0, stride)


def _targets_seen(trajs: Sequence[Trajectories], ep: int, stride: int) -> dict[str, Any]:
    """Waypoints (distinct targets in order of first use) or, for a moving target, its path."""
    seen: dict[tuple, np.ndarray] = {}
    for t in trajs:
        for p in t.target[: t.length[ep] + 1, ep]:
            seen.setdefault(tuple(np.round(p, 6)), p)
    if len(seen) <= MAX_WAYPOINTS:
        return {"waypoints_m": np.array(list(seen.values())), "path_m": None}
    longest = max(trajs, key=lambda t: t.length[ep])
    path = longest.target[sample_indices(int(longest.length[ep]), stride), ep]
    return {"waypoints_m": None, "path_m": path}


def race_world(world: dict[str, np.ndarray], row: int, laps: int) -> dict[str, Any]:
    """Gates, obstacles, laps and the path start - gates (in order) of env ``row``'s track
    (the arrays of :class:`~quadgym.geometry.TrackBatch`, as ``RaceTask.episode_world``)."""
    gates = [
        Gate(
            centre_m=world["gate_center_m"][row, j],
            yaw_rad=float(world["gate_yaw_rad"][row, j]),
            inner_m=tuple(2.0 * world["gate_half_opening_m"][row, j]),
            frame_m=float(world["gate_frame_width_m"][row, j]),
            pitch_rad=float(world["gate_pitch_rad"][row, j]),
            depth_m=float(world["gate_depth_m"][row, j]),
        )
        for j in range(world["gate_center_m"].shape[1])
    ]
    poles = [
        Cylinder([*xy, -0.5 * h], float(r), float(h))  # standing on z = 0, up to z = -h
        for xy, r, h in zip(
            world["pole_xy_m"][row], world["pole_radius_m"][row], world["pole_height_m"][row]
        )
    ]
    boxes = [
        Box(c, 2.0 * half, float(yaw))
        for c, half, yaw in zip(
            world["box_center_m"][row], world["box_half_m"][row], world["box_yaw_rad"][row]
        )
    ]
    centres = world["gate_center_m"][row]
    route = [centres, centres[:1]] if laps > 1 else [centres]
    if "start" in world:
        route.insert(0, world["start"][row, None, :3])
    return {
        "gates": gates,
        "obstacles": poles + boxes,
        "laps": laps,
        "path_m": np.concatenate(route),
    }
