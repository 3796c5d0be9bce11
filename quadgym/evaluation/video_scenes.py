"""The 3-D panels of a flight video (:mod:`quadgym.evaluation.video`), one per agent.

:func:`panel_class` picks what a recording needs: :class:`SinglePanel` (one vehicle, its
target or reference path), :class:`FleetPanel` (every drone of the episode's group, each
with its own colour, trail and target; near misses and contacts drawn between the pair) or
:class:`RacePanel` (the episode's gates at their poses, poles and boxes, the gates passed).
A panel draws its static part once per episode and its vehicles every frame over a saved
background (blitting). Axes are east-north-up: world NED ``(x, y, z)`` is drawn as
``(y, x, -z)``.
"""

from __future__ import annotations

import numpy as np

from quadgym.evaluation import world
from quadgym.tasks.core import rotation_rows

ROTOR_ARMS = np.array([[1.0, 0, 0], [0, 1.0, 0], [-1.0, 0, 0], [0, -1.0, 0]])  # "+": 1 front
GRID_LINES = 7  # floor grid lines per direction
_CIRCLE = np.linspace(0.0, 2.0 * np.pi, 17)


def enu(p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """NED points ``(..., 3)`` -> east, north, up coordinate arrays."""
    p = np.asarray(p, dtype=np.float64).reshape(-1, 3)
    return p[:, 1], p[:, 0], -p[:, 2]


def body_points(pos: np.ndarray, euler: np.ndarray, arm_m: float) -> tuple[np.ndarray, list]:
    """Rotor hub positions (4, 3) and rotor disc outlines (4 x (17, 3)), NED world."""
    R = np.array(rotation_rows(np.asarray(euler, dtype=np.float64))).reshape(3, 3)
    hubs = (R @ (arm_m * ROTOR_ARMS).T).T + pos
    ring = 0.35 * arm_m * np.stack([np.cos(_CIRCLE), np.sin(_CIRCLE), 0 * _CIRCLE], axis=1)
    discs = [(R @ ring.T).T + h for h in hubs]
    return hubs, discs


def loops(points: np.ndarray) -> np.ndarray:
    """Polylines ``(L, M, 3)`` as one ``(L (M + 1), 3)`` array, NaN rows between them (one
    artist draws them all)."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, *np.shape(points)[-2:])
    gap = np.full((pts.shape[0], 1, 3), np.nan)
    return np.concatenate([pts, gap], axis=1).reshape(-1, 3)


class Vehicles:
    """The artists of M vehicles: each one's trail and arms (in its colours), and, one
    artist for all (every artist costs a draw per frame), the front arms, floor shadows of
    the trails (a depth cue), drop lines to the floor and rotor discs.

    Args:
        ax: the 3-D axes.
        trails: trail colour of each vehicle.
        arms: colour of each vehicle's rear and side arms.
        front: colour of the front arms (rotor 1, "+" layout).
        lw: trail line width.
    """

    def __init__(self, ax, trails, arms, front: str, lw: float = 1.2) -> None:
        empty = ([], [], [])
        self.traces = [ax.plot(*empty, lw=lw, color=c)[0] for c in trails]
        self.crosses = [ax.plot(*empty, lw=2.5, color=c)[0] for c in arms]
        self.front = ax.plot(*empty, lw=2.5, color=front)[0]
        self.shadows = ax.plot(*empty, lw=1.0, color="0.6")[0]
        self.drops = ax.plot(*empty, lw=0.6, ls=":", color="0.4")[0]
        self.discs = ax.plot(*empty, lw=1.2, color="0.3")[0]
        shared = [self.shadows, self.drops, self.front, self.discs]
        self.artists = [*self.traces, *self.crosses, *shared]

    def draw(self, traj, rows, k: int, arm_m: float, floor: float) -> None:
        """Vehicle ``i`` at sample ``k`` of ``rows[i]``, its trail up to it."""
        fronts, shadows, drops, discs = [], [], [], []
        for trace, cross, row in zip(self.traces, self.crosses, rows):
            pos, path = traj.position[k, row], traj.position[: k + 1, row]
            hubs, rings = body_points(pos, traj.attitude[k, row], arm_m)
            trace.set_data_3d(*enu(path))
            cross.set_data_3d(*enu(loops([np.stack([pos, hubs[2]]), hubs[[1, 3]]])))
            fronts.append(np.stack([hubs[0], pos]))
            shadows.append(path * [1.0, 1.0, 0.0] + [0.0, 0.0, -floor])
            drops.append(np.stack([pos, [*pos[:2], -floor]]))
            discs += rings
        self.front.set_data_3d(*enu(loops(fronts)))
        self.shadows.set_data_3d(*enu(np.concatenate([loops(p[None]) for p in shadows])))
        self.drops.set_data_3d(*enu(loops(drops)))
        self.discs.set_data_3d(*enu(loops(discs)))


class Panel:
    """One agent's 3-D axes: floor grid, title, overlay text; subclasses add the rest."""

    true_scale = True  # the vehicle drawn at its size (else at least 1/12 of the view)
    ground_floor = False  # the floor grid on the ground (z = 0) when in view, else the bottom

    def __init__(self, fig, index: int, count: int, name: str, traj) -> None:
        ax = fig.add_subplot(1, count, index + 1, projection="3d")
        ax.set_title(name, fontsize=10, pad=0)
        # No matplotlib axis (its ticks and panes cost most of a frame); a floor grid instead.
        ax.set_axis_off()
        ax.set_box_aspect((1, 1, 1), zoom=1.25)
        self.ax = ax
        self.grid = [ax.plot([], [], [], lw=0.5, color="0.75")[0] for _ in range(2 * GRID_LINES)]
        self.north = ax.text(0, 0, 0, "N", fontsize=8, color="0.4")
        self.text = ax.text2D(
            0.02, 0.02, "", transform=ax.transAxes, fontsize=8, family="monospace"
        )
        self.dynamic: list = [self.text]  # drawn every frame over the saved background
        self.floor, self.arm_m, self.spacing_m = 0.0, 0.0, 1.0

    def animate(self, *artists) -> None:
        """Mark ``artists`` as drawn every frame (not part of the saved background)."""
        for artist in artists:
            artist.set_animated(True)
        self.dynamic[-1:-1] = artists  # the text stays on top

    def points(self, traj, ep: int) -> np.ndarray:
        """NED points ``(M, 3)`` the view of episode ``ep`` must hold."""
        rows = world.episode_rows(traj, ep)
        n = int(traj.length[rows].max()) + 1
        return np.concatenate([traj.position[:n, rows], traj.target[:n, rows]]).reshape(-1, 3)

    def start_episode(self, traj, ep: int, lim: tuple, arm_m: float) -> None:
        """Axis limits, the floor grid and the static drawing of episode ``ep``."""
        (e0, e1), (n0, n1), (u0, u1) = lim
        self.ax.set_xlim(e0, e1)
        self.ax.set_ylim(n0, n1)
        self.ax.set_zlim(u0, u1)
        self.floor = 0.0 if self.ground_floor and u0 <= 0.0 <= u1 else u0
        self.arm_m, u0 = arm_m, self.floor
        es, ns = np.linspace(e0, e1, GRID_LINES), np.linspace(n0, n1, GRID_LINES)
        for i in range(GRID_LINES):
            self.grid[2 * i].set_data_3d([es[i], es[i]], [n0, n1], [u0, u0])
            self.grid[2 * i + 1].set_data_3d([e0, e1], [ns[i], ns[i]], [u0, u0])
        self.north.set_position_3d(((e0 + e1) / 2.0, n1, u0))
        self.spacing_m = (e1 - e0) / (GRID_LINES - 1)

    def draw_sample(self, traj, ep: int, k: int) -> None:
        """Sample ``k`` of episode ``ep`` (frozen once the episode ended), drawn now."""
        for artist in self.dynamic:
            self.ax.draw_artist(artist)

    @staticmethod
    def ending(traj, row: int, detail: str = "") -> str:
        """The overlay line of an ended episode: its reason and outcome."""
        outcome = "success" if traj.success[row] else "no success"
        return f"\nended: {traj.reason[row]}{detail} ({outcome})"


class SinglePanel(Panel):
    """One vehicle (front arm red), its trail, its target(s) or moving reference."""

    true_scale = False

    def __init__(self, fig, index: int, count: int, name: str, traj) -> None:
        super().__init__(fig, index, count, name, traj)
        ax, empty = self.ax, ([], [], [])
        self.reference = ax.plot(*empty, ls="--", lw=1, color="tab:green", alpha=0.6)[0]
        self.targets = ax.plot(*empty, ls="", marker="x", ms=8, mew=2, color="tab:green")[0]
        self.target_drop = ax.plot(*empty, lw=0.6, ls=":", color="tab:green")[0]
        self.vehicle = Vehicles(ax, ["tab:blue"], ["0.15"], front="tab:red")
        self.animate(*self.vehicle.artists)

    def start_episode(self, traj, ep: int, lim: tuple, arm_m: float) -> None:
        """The grid and the target: waypoints as crosses, a moving reference as a path."""
        super().start_episode(traj, ep, lim, arm_m)
        tgt = traj.target[: traj.length[ep] + 1, ep]
        unique = np.unique(np.round(tgt, 6), axis=0)
        if len(unique) > 10:  # a moving reference: draw its path
            self.reference.set_data_3d(*enu(tgt))
            self.targets.set_data_3d([], [], [])
        else:  # hover target or waypoints
            self.reference.set_data_3d([], [], [])
            self.targets.set_data_3d(*enu(unique))
        e, n, u = enu(tgt[:1])
        self.target_drop.set_data_3d([e[0], e[0]], [n[0], n[0]], [u[0], self.floor])

    def draw_sample(self, traj, ep: int, k: int) -> None:
        """The vehicle, its trail and the position error."""
        k = min(k, int(traj.length[ep]))
        self.vehicle.draw(traj, [ep], k, self.arm_m, self.floor)
        err = float(np.linalg.norm(traj.position[k, ep] - traj.target[k, ep]))
        text = f"t = {k * traj.dt:5.2f} s  |e| = {err:6.3f} m  (grid {self.spacing_m:.2g} m)"
        if k >= traj.length[ep]:
            text += self.ending(traj, ep)
        self.text.set_text(text)
        super().draw_sample(traj, ep, k)


def panel_class(traj) -> type[Panel]:
    """The panel a recording needs: a fleet group, a race world or one vehicle."""
    if world.drones_per_episode(traj) > 1:
        from quadgym.evaluation.video_fleet import FleetPanel

        return FleetPanel
    if "gate_center_m" in traj.world:
        from quadgym.evaluation.video_race import RacePanel

        return RacePanel
    return SinglePanel
