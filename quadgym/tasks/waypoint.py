"""``waypoint``: fly through K waypoints in order (given, or drawn per episode in a box around
``target_position_m``); a waypoint counts as reached inside ``waypoint.radius_m``, and the
episode ends ``completed`` (success) when the last one is reached."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from quadgym.config import check
from quadgym.tasks.base import Task
from quadgym.tasks.config import TaskConfig
from quadgym.tasks.registry import register
from quadgym.tasks.termination import COMPLETED


@dataclass(frozen=True)
class WaypointConfig:
    """Waypoint sequence: ``waypoints`` given (NED, relative to the start point) or random."""

    waypoints: tuple[tuple[float, float, float], ...] = ()
    num_random: int = 3
    random_box_m: tuple[float, float, float] = (2.0, 2.0, 1.0)
    radius_m: float = 0.2

    def __post_init__(self) -> None:
        check(self.num_random >= 1, "waypoint.num_random", "an integer >= 1", self.num_random)
        check(self.radius_m > 0, "waypoint.radius_m", "> 0", self.radius_m)
        for i, wp in enumerate(self.waypoints):
            finite = len(wp) == 3 and all(math.isfinite(c) for c in wp)
            check(finite, f"waypoint.waypoints[{i}]", "three finite numbers (NED, m)", wp)

    @property
    def count(self) -> int:
        """Number of waypoints per episode."""
        return len(self.waypoints) or self.num_random


@dataclass(frozen=True)
class WaypointTaskConfig(TaskConfig):
    """TaskConfig with the ``waypoint`` section."""

    waypoint: WaypointConfig = field(default_factory=WaypointConfig)


def waypoints_reached(target: np.ndarray, length: np.ndarray, completed: np.ndarray):
    """Waypoints reached per episode: target switches within the episode (+1 at completion).

    ``target`` ``(T + 1, N, 3)`` recorded targets, ``length`` ``(N,)`` steps."""
    changed = np.any(np.diff(target, axis=0) != 0, axis=-1)  # (T, N)
    inside = np.arange(changed.shape[0])[:, None] < np.asarray(length)[None, :]
    return (changed & inside).sum(0) + completed.astype(int)


class WaypointTask(Task):
    """Waypoints ``(K, 3, n)``; the current one is ``targets[target_index]``."""

    name = "waypoint"
    env_id = "quadgym/Waypoint-v0"
    config_class = WaypointTaskConfig
    has_waypoints = True
    summary_columns = (
        ("wp time [s]", "waypoint_time_median_s", "{:.2f}"),
        ("wp reached", "waypoints_reached_mean", "{:.2f}"),
    )

    @staticmethod
    def count_targets(cfg: TaskConfig) -> int:
        """``waypoint.count``: the given waypoints, else ``num_random``."""
        return cfg.waypoint.count

    def sample_targets(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """Given waypoints (relative to the home point) or uniform ones in ``random_box_m``."""
        home = np.asarray(self.cfg.target_position_m, dtype=np.float64)
        wp = self.cfg.waypoint
        if wp.waypoints:
            rel = np.asarray(wp.waypoints, dtype=np.float64)[:, :, None]
            return np.broadcast_to(home[None, :, None] + rel, (len(wp.waypoints), 3, n)).copy()
        box = np.asarray(wp.random_box_m, dtype=np.float64)[None, :, None]
        return home[None, :, None] + box * rng.uniform(-1.0, 1.0, size=(wp.num_random, 3, n))

    def reached(self, dist):
        """Inside ``waypoint.radius_m`` of the current waypoint."""
        return dist < self.cfg.waypoint.radius_m

    def success(self, state, code, terminated):
        """Every waypoint reached."""
        return code == COMPLETED

    @classmethod
    def episode_metrics(cls, traj) -> dict[str, np.ndarray]:
        """``waypoints_reached`` and ``waypoint_time_s`` (s to reach all; NaN otherwise)."""
        completed = traj.reason == "completed"
        return {
            "waypoints_reached": waypoints_reached(traj.target, traj.length, completed),
            "waypoint_time_s": np.where(completed, traj.length * traj.dt, np.nan),
        }


register(WaypointTask)
