"""PNG plots of race evaluations: the track with the flown paths, the speed along the lap.

The track of each episode is the recorded one (:func:`quadgym.evaluation.world.episode_track`,
so level-2 and level-3 episodes show their own). :func:`plot_race_top_view` draws it from
above (east right, north up): each gate's frame as its outline projected on the ground (a
bar across the flight direction for an upright gate), an arrow through it in the pass
direction and its number, poles as discs, boxes as their footprints; over it the paths of
every agent (one colour each) with the gate passes as dots and the end marked (a cross,
ringed red on a collision). :func:`plot_race_speed` plots the speed over the distance flown
with the same dots. :func:`track_collections` gives the gates and obstacles as 3-D polygons
for the 3-D trajectory plot and the video.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Polygon
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from quadgym.evaluation import world
from quadgym.evaluation.labels import AGENT_COLORS, agent_labels

GATE_COLOUR, GATE_EDGE = "#ff00ff", "#990099"  # magenta: far from every agent colour (tab10)
OBSTACLE_COLOUR = "0.45"


def _polys(polys: np.ndarray, convert: Callable) -> list[np.ndarray]:
    """NED polygons ``(..., V, 3)`` as a list of ``(V, 3)`` arrays in the axes' coordinates
    (``convert`` maps NED ``(M, 3)`` to three coordinate arrays)."""
    p = np.asarray(polys, dtype=np.float64).reshape(-1, *np.shape(polys)[-2:])
    return [np.stack(convert(poly), axis=1) for poly in p]


def track_collections(track, convert: Callable) -> tuple[Poly3DCollection, Poly3DCollection]:
    """``(gate frames, obstacles)`` of a one-env track as 3-D polygons: the 4 bars of each
    frame in the gate plane, the sides of the poles and the faces of the boxes."""
    frames = Poly3DCollection(
        _polys(world.gate_frame_quads(track), convert),
        facecolor=GATE_COLOUR,
        edgecolor=GATE_COLOUR,  # thin frames far away stay the gate colour
        linewidth=0.5,
    )
    bottom, top = world.pole_rings(track)
    sides = np.stack([bottom[:, :-1], bottom[:, 1:], top[:, 1:], top[:, :-1]], axis=2)
    corners = world.box_corners(track)
    faces = corners[:, world.BOX_FACES] if len(corners) else np.zeros((0, 6, 4, 3))
    solids = np.concatenate([sides.reshape(-1, 4, 3), faces.reshape(-1, 4, 3)])
    obstacles = Poly3DCollection(
        _polys(solids, convert), facecolor=OBSTACLE_COLOUR, edgecolor="0.3", linewidth=0.3
    )
    return frames, obstacles


def draw_track_3d(ax, traj, ep: int = 0) -> bool:
    """The track of episode ``ep`` on a 3-D axes of (north, east, altitude); False when
    ``traj`` holds no race world (nothing drawn)."""
    track = world.episode_track(traj, ep)
    if track is None:
        return False
    for collection in track_collections(track, lambda q: (q[:, 0], q[:, 1], -q[:, 2])):
        ax.add_collection3d(collection)
    p = world.world_points(track)
    ax.auto_scale_xyz(p[:, 0], p[:, 1], -p[:, 2], had_data=True)
    return True


def draw_track_top(ax, track) -> None:
    """The track seen from above on axes of (east, north) metres (module docstring)."""
    opening, outer = world.gate_outlines(track)
    for i, (inner, edge) in enumerate(zip(opening, outer)):
        ax.fill(edge[:, 1], edge[:, 0], color=GATE_COLOUR, alpha=0.35, lw=0)
        ax.plot(edge[:, 1], edge[:, 0], color=GATE_EDGE, lw=4.0, solid_capstyle="butt")
        ax.plot(edge[:, 1], edge[:, 0], color=GATE_COLOUR, lw=2.5, solid_capstyle="butt")
        ax.plot(inner[:, 1], inner[:, 0], color="white", lw=1.2)  # the opening's span
        centre = track.gate_center_m[0, i]
        normal = track.gate_rotation[0, i][:, 0]
        ax.annotate(
            "",
            xy=(centre[1] + 0.6 * normal[1], centre[0] + 0.6 * normal[0]),
            xytext=(centre[1] - 0.6 * normal[1], centre[0] - 0.6 * normal[0]),
            arrowprops={"arrowstyle": "->", "color": "0.2", "lw": 1.0},
        )
        ax.text(centre[1], centre[0], f" {i}", fontsize=8, color="0.2", ha="left", va="bottom")
    for xy, r in zip(track.pole_xy_m[0], track.pole_radius_m[0]):
        ax.add_patch(Circle((xy[1], xy[0]), r, color=OBSTACLE_COLOUR))
    for corners in world.box_corners(track):
        foot = corners[[0, 2, 6, 4]]  # the four corners of one face z = const (_BOX_SIGNS)
        ax.add_patch(Polygon(foot[:, [1, 0]], closed=True, color=OBSTACLE_COLOUR, alpha=0.7))


def _path(traj, ep: int) -> tuple[np.ndarray, np.ndarray]:
    """The flown positions ``(L + 1, 3)`` of episode ``ep`` and its gate-pass samples."""
    return traj.position[: int(traj.length[ep]) + 1, ep], world.gate_pass_samples(traj, ep)


def plot_race_top_view(trajs: Sequence, path, episodes: int = 3, title: str = "") -> Path:
    """One panel per episode (the first ``episodes``): its track and every agent's path."""
    from quadgym.evaluation.plots import save_figure

    count = min(episodes, trajs[0].episodes)
    fig = Figure(figsize=(4.6 * count, 4.8), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, count, squeeze=False)[0])
    names = agent_labels([t.agent for t in trajs])
    for ep, ax in enumerate(axes):
        draw_track_top(ax, world.episode_track(trajs[0], ep))
        for c, traj in enumerate(trajs):
            colour = AGENT_COLORS[c % len(AGENT_COLORS)]
            p, passes = _path(traj, ep)
            ax.plot(p[:, 1], p[:, 0], color=colour, lw=1.3, label=names[c] if ep == 0 else None)
            ax.plot(p[0, 1], p[0, 0], "o", color=colour, ms=4)
            ax.plot(p[passes, 1], p[passes, 0], ".", color=colour, ms=7)
            ax.plot(p[-1, 1], p[-1, 0], "x", color=colour, ms=7, mew=2)
            if traj.reason[ep] == "collision":
                ax.plot(p[-1, 1], p[-1, 0], "o", mfc="none", mec="red", ms=13, mew=2)
        ends = ", ".join(f"{n}: {t.reason[ep]}" for n, t in zip(names, trajs))
        ax.set_title(f"episode {ep} ({ends})", fontsize=8)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("y east [m]")
        ax.set_ylabel("x north [m]")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, loc="best")
    fig.suptitle(title or "race: track and flown paths (dots: gate passes, x: end)")
    return save_figure(fig, path)


def plot_race_speed(trajs: Sequence, path, samples: int = 5, title: str = "") -> Path:
    """Speed over the distance flown, ``samples`` episodes per agent; dots at gate passes."""
    from quadgym.evaluation.plots import save_figure

    fig = Figure(figsize=(9, 4.5), layout="constrained")
    ax = fig.subplots()
    names = agent_labels([t.agent for t in trajs])
    for c, traj in enumerate(trajs):
        colour = AGENT_COLORS[c % len(AGENT_COLORS)]
        for j in range(min(samples, traj.episodes)):
            p, passes = _path(traj, j)
            along = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
            speed = np.linalg.norm(traj.velocity[: len(p), j], axis=1)
            label = names[c] if j == 0 else None
            ax.plot(along, speed, color=colour, lw=1.0, alpha=0.8, label=label)
            ax.plot(along[passes], speed[passes], ".", color=colour, ms=8)
    ax.set_xlabel("distance flown [m]")
    ax.set_ylabel("speed [m/s]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title or "speed along the lap (dots: gate passes)")
    return save_figure(fig, path)


def race_plots(trajs: Sequence, out: Path, samples: int, suffix: str = "") -> list[Path]:
    """``race_top_view.png`` and ``race_speed.png`` in ``out`` (empty without a race world)."""
    if not trajs or "gate_center_m" not in trajs[0].world:
        return []
    return [
        plot_race_top_view(trajs, out / "race_top_view.png", 3, f"race paths{suffix}"),
        plot_race_speed(trajs, out / "race_speed.png", samples, f"speed along the lap{suffix}"),
    ]
