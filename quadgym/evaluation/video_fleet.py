"""The fleet panel of a flight video: every drone of an episode's group in one view.

Drone ``i`` of the group (row ``g K + i``, docs/fleets.md) has colour ``C{i}`` (tab10, then
again): its trail, its arms (the front arm black) and its goal (a cross). Every pair
closer than ``fleet.safety_distance_m`` is joined by a line: dashed black for a near miss,
thick magenta once the centres are within ``2 fleet.collision_radius_m`` (the spheres touch;
colours outside the drones' tab10 cycle). When the group ended in a collision, the pair the
env named (``end_info["collision_pair"]``) is ringed in magenta. The overlay gives the time,
the group's smallest centre distance so far (on the recorded samples; the env's over every
substep is in the metrics) and the end reason.
"""

from __future__ import annotations

import numpy as np

from quadgym.evaluation import world
from quadgym.evaluation.video_scenes import Panel, Vehicles, enu, loops

NEAR_COLOUR, CONTACT_COLOUR = "0.1", "#ff00ff"  # not in tab10: the drones' colours


def drone_colour(i: int) -> str:
    """The colour of drone ``i`` of a group (matplotlib's tab10 cycle)."""
    return f"C{i % 10}"


def pair_lines(pos: np.ndarray, below_m: float) -> tuple[np.ndarray, float]:
    """Segments ``(M, 2, 3)`` between the drones ``pos`` ``(K, 3)`` closer than ``below_m``,
    and the smallest centre distance of the group."""
    d = np.linalg.norm(pos[:, None] - pos[None], axis=-1)
    i, j = np.triu_indices(len(pos), 1)
    near = d[i, j] < below_m
    segments = np.stack([pos[i[near]], pos[j[near]]], axis=1)
    return segments, float(d[i, j].min()) if len(i) else np.inf


class FleetPanel(Panel):
    """All K drones of the episode's group (module docstring)."""

    def __init__(self, fig, index: int, count: int, name: str, traj) -> None:
        super().__init__(fig, index, count, name, traj)
        ax, empty = self.ax, ([], [], [])
        self.k = world.drones_per_episode(traj)
        self.contact_m = 2.0 * float(traj.meta.get("collision_radius_m", 0.0))
        self.safety_m = float(traj.meta.get("safety_distance_m", self.contact_m))
        colours = [drone_colour(i) for i in range(self.k)]
        self.goals = [ax.plot(*empty, ls="", marker="x", ms=8, mew=2, color=c)[0] for c in colours]
        self.vehicles = Vehicles(ax, colours, colours, front="0.1", lw=2.2)
        self.near = ax.plot(*empty, lw=1.2, ls="--", color=NEAR_COLOUR)[0]
        self.contact = ax.plot(*empty, lw=3.0, color=CONTACT_COLOUR)[0]
        ring = {"ls": "", "marker": "o", "ms": 16, "mfc": "none", "mew": 2.5}
        self.pair = ax.plot(*empty, **ring, color=CONTACT_COLOUR)[0]
        self.animate(*self.vehicles.artists)
        self.animate(self.near, self.contact, self.pair)
        self.closest_m = np.inf

    def start_episode(self, traj, ep: int, lim: tuple, arm_m: float) -> None:
        """The grid and each drone's goal."""
        super().start_episode(traj, ep, lim, arm_m)
        for goal, row in zip(self.goals, world.episode_rows(traj, ep)):
            goal.set_data_3d(*enu(traj.target[0, row]))
        self.closest_m = np.inf

    def draw_sample(self, traj, ep: int, k: int) -> None:
        """Every drone, the lines of near pairs, the colliding pair at the end."""
        rows = world.episode_rows(traj, ep)
        length = int(traj.length[rows].max())
        k = min(k, length)
        self.vehicles.draw(traj, rows, k, self.arm_m, self.floor)
        segments, closest = pair_lines(traj.position[k, rows], self.safety_m)
        self.closest_m = min(self.closest_m, closest)
        gap = np.linalg.norm(segments[:, 0] - segments[:, 1], axis=-1)
        touching = gap <= self.contact_m
        self.near.set_data_3d(*enu(loops(segments[~touching])))
        self.contact.set_data_3d(*enu(loops(segments[touching])))
        text = f"t = {k * traj.dt:5.2f} s  closest {self.closest_m:5.2f} m  K = {self.k}"
        text += f"  (grid {self.spacing_m:.2g} m)"
        self.pair.set_data_3d([], [], [])
        if k >= length:
            detail = self._collision(traj, rows, k)
            text += self.ending(traj, rows[0], detail)
        self.text.set_text(text)
        super().draw_sample(traj, ep, k)

    def _collision(self, traj, rows: np.ndarray, k: int) -> str:
        """Ring the pair the env named when the group collided; its label for the text."""
        pair = traj.end_info.get("collision_pair")
        if traj.reason[rows[0]] != "collision" or pair is None:
            return ""
        i, j = (int(v) for v in pair[rows[0]])
        if i < 0:
            return ""
        self.pair.set_data_3d(*enu(traj.position[k, rows[[i, j]]]))
        return f" of drones {i} and {j}"
