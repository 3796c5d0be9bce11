"""The race panel of a flight video: the episode's track and the vehicle flying it.

Drawn once per episode from the recorded world (:func:`quadgym.evaluation.world.episode_track`,
so a level-2 or level-3 episode shows its own track): every gate's frame at its pose (the
four bars around the opening, in ``race_plots.GATE_COLOUR``, numbered in passing order), the poles
(cylinders) and the boxes in grey. Every frame: the vehicle and its trail, the openings of
the gates passed in the current lap outlined in :data:`PASSED_COLOUR`, the next gate's
opening dashed, and an overlay with the time, speed, gates passed of the race's total and
lap, and at the end the reason (a collision names the solid hit).
"""

from __future__ import annotations

import numpy as np

from quadgym.evaluation import world
from quadgym.evaluation.race_plots import track_collections
from quadgym.evaluation.video_scenes import Panel, Vehicles, enu, loops

PASSED_COLOUR = "#2ca02c"  # tab:green


class RacePanel(Panel):
    """The track (static), the vehicle and the race progress (module docstring)."""

    ground_floor = True  # the poles stand on it

    def __init__(self, fig, index: int, count: int, name: str, traj) -> None:
        super().__init__(fig, index, count, name, traj)
        ax, empty = self.ax, ([], [], [])
        self.vehicle = Vehicles(ax, ["tab:blue"], ["0.15"], front="tab:red")
        self.passed = ax.plot(*empty, lw=2.5, color=PASSED_COLOUR)[0]
        self.next = ax.plot(*empty, lw=1.2, ls="--", color="0.1")[0]
        self.animate(self.passed, self.next, *self.vehicle.artists)
        self.static: list = []  # this episode's track artists
        self.openings = np.zeros((0, 5, 3))
        self.passes = np.zeros(0, dtype=np.int64)
        self.total = 0

    def points(self, traj, ep: int) -> np.ndarray:
        """The flight and the whole track."""
        n = int(traj.length[ep]) + 1
        return np.concatenate([traj.position[:n, ep], world.world_points(self._track(traj, ep))])

    @staticmethod
    def _track(traj, ep: int):
        track = world.episode_track(traj, ep)
        if track is None:
            raise ValueError(f"agent {traj.agent!r}: no race world recorded (Trajectories.world)")
        return track

    def start_episode(self, traj, ep: int, lim: tuple, arm_m: float) -> None:
        """The grid, the gates, poles and boxes of episode ``ep``; its gate passes."""
        super().start_episode(traj, ep, lim, arm_m)
        for artist in self.static:
            artist.remove()
        track = self._track(traj, ep)
        self.openings, _ = world.gate_outlines(track)
        self.passes = world.gate_pass_samples(traj, ep)
        self.total = track.num_gates * int(traj.meta.get("laps", 1))
        self.static = self._draw_track(track)

    def _draw_track(self, track) -> list:
        """Gate frames, pole sides and box faces as 3-D polygons; gate numbers."""
        frames, obstacles = track_collections(track, enu)
        self.ax.add_collection3d(obstacles)
        self.ax.add_collection3d(frames)
        labels = []
        for i, outline in enumerate(self.openings):
            e, n, u = enu(outline[1])  # a top corner of the opening
            labels.append(self.ax.text(e[0], n[0], u[0] + 0.1, str(i), fontsize=7, color="0.2"))
        return [frames, obstacles, *labels]

    def gates_passed(self, k: int) -> int:
        """Gates passed by sample ``k``."""
        return int(np.searchsorted(self.passes, k, side="right"))

    def draw_sample(self, traj, ep: int, k: int) -> None:
        """The vehicle, the gates passed in this lap, the next gate, the overlay."""
        length = int(traj.length[ep])
        k = min(k, length)
        self.vehicle.draw(traj, [ep], k, self.arm_m, self.floor)
        done = self.gates_passed(k)
        final = traj.end_info.get("gates_passed")
        if k >= length and final is not None:  # the env's count, made on every substep
            done = int(final[ep])
        g = len(self.openings)
        in_lap = g if done >= self.total else done % g
        self.passed.set_data_3d(*enu(loops(self.openings[:in_lap])))
        nxt = self.openings[done % g : done % g + 1] if done < self.total else self.openings[:0]
        self.next.set_data_3d(*enu(loops(nxt)))
        speed = float(np.linalg.norm(traj.velocity[k, ep]))
        lap = min(done // g + 1, self.total // g)
        text = f"t = {k * traj.dt:5.2f} s  v = {speed:4.1f} m/s  gates {done}/{self.total}"
        text += f"  lap {lap}/{self.total // g}"
        if k >= length:
            kind = traj.end_info.get("collision_kind")
            hit = str(kind[ep]) if kind is not None and traj.reason[ep] == "collision" else ""
            text += self.ending(traj, ep, f" ({hit})" if hit else "")
        self.text.set_text(text)
        super().draw_sample(traj, ep, k)
