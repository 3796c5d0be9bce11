"""Fleets: K drones per episode, each drone one row of the batch (docs/fleets.md).

A :class:`FleetTask` flies N episodes of K drones as ``N K`` rows of the usual batch: row
``g K + i`` is drone ``i`` of env group ``g``. Every row has the dynamics, vehicle, layers
(wind, IMU, latency, randomization) and reward of a single drone; the fleet adds, per group:

- **downwash** (:mod:`quadgym.disturbances.downwash`, ``downwash.enabled``, on by default):
  before every physics substep the wake of each drone pushes on the drones below it; the
  force is added to the row's body-frame disturbance input for that substep;
- **collisions** (:mod:`quadgym.fleet.contacts`): spheres of ``fleet.collision_radius_m``
  swept over every physics substep (the substeps run one by one, as the ``ctbr`` mode does),
  so drones crossing between two control steps are caught. A contact ends the whole group
  with ``info["reason"] = "collision"`` and ``info["collision_pair"] = (i, j)``;
- **group episodes**: any drone's crash ends its group (the group's reason is the crash of
  its lowest drone; a collision first), the time limit is shared, and success is every drone
  within ``termination.success_radius_m`` of its goal at the time limit. So the rows of a
  group always end together and the env's autoreset resets whole groups;
- **neighbours** (:mod:`quadgym.fleet.neighbours`): the observation term ``neighbours``
  holds, per drone, the relative position and velocity (world NED) of its
  ``fleet.neighbours`` nearest within ``fleet.sensing_range_m``, sorted by distance
  (relabelling-invariant), each followed by 1 (a drone) or 0 (padding, all zeros);
- **proximity**: ``fleet.proximity_penalty`` per step, from 0 at ``fleet.safety_distance_m``
  to 1 at contact of the nearest neighbour; the crash penalty falls on the colliding pair.

A subclass sets the layout (``layout_episodes``: starts and goals ``(G, K, 3)``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from quadgym.config import ConfigError
from quadgym.disturbances.downwash import DownwashConfig, body_disturbance, downwash_force_world
from quadgym.dynamics import QuadrotorDynamics
from quadgym.dynamics import state as S
from quadgym.dynamics.model import rotor_wrench
from quadgym.fleet.contacts import pairwise_distance_m, swept_contacts_path
from quadgym.fleet.formations import FleetConfig
from quadgym.fleet.neighbours import nearest_distance_m, nearest_neighbours
from quadgym.tasks.base import Task
from quadgym.tasks.config import TaskConfig
from quadgym.tasks.core import fly_substeps, rotation_rows
from quadgym.tasks.observation import ObservationLayout, ObsTerm
from quadgym.tasks.state import TaskState
from quadgym.tasks.termination import FLYING

NEIGHBOUR_ENTRIES = ("dx", "dy", "dz", "dvx", "dvy", "dvz", "valid")
NEIGHBOUR_BOUND = 100.0  # m and m/s: beyond any fleet layout


@dataclass(frozen=True)
class FleetTaskConfig(TaskConfig):
    """TaskConfig with the ``fleet`` and ``downwash`` sections."""

    fleet: FleetConfig = field(default_factory=FleetConfig)
    downwash: DownwashConfig = field(default_factory=DownwashConfig)


def neighbour_term(k: int) -> ObsTerm:
    """The ``neighbours`` observation term of ``k`` neighbours (7 entries each)."""
    names = tuple(f"nb{m}_{e}" for m in range(1, k + 1) for e in NEIGHBOUR_ENTRIES)
    return ObsTerm("neighbours", names, NEIGHBOUR_BOUND)


def group_rows(values: np.ndarray, k: int) -> np.ndarray:
    """``(..., G K)`` -> ``(..., G, K)``: the rows of each env group."""
    return values.reshape(*values.shape[:-1], -1, k)


class FleetTask(Task):
    """K drones per env group as K rows of the batch (module docstring)."""

    config_class = FleetTaskConfig
    state_fields = ("start_m", "collision", "min_separation_m")
    reasons = ("collision",)
    summary_columns = (
        ("collided", "collision_mean", "{:.2f}"),
        ("min sep [m]", "min_separation_median_m", "{:.2f}"),
        ("t done [s]", "time_to_complete_median_s", "{:.1f}"),
        ("path ratio", "path_length_ratio_mean", "{:.2f}"),
    )

    def __init__(self, cfg: TaskConfig, params, plant) -> None:
        self.num_drones = k = self.episode_rows(cfg)
        super().__init__(cfg, params, plant)
        if k > 1 and cfg.init.position_m != 0:
            raise ConfigError(
                "init.position_m must be 0 in a fleet task (fleet.jitter_m spreads the "
                f"starts without overlaps), got {cfg.init.position_m!r}"
            )
        self.fleet = cfg.fleet
        self.downwash = cfg.downwash if cfg.downwash.enabled and k > 1 else None
        self.substeps = cfg.physics_substeps
        h = cfg.dt / cfg.physics_substeps
        self.substep_dynamics = QuadrotorDynamics(self.plant, h, 1, cfg.integrator)
        self.collision_code = self.codes["collision"]

    @classmethod
    def episode_rows(cls, cfg: TaskConfig) -> int:
        """K = ``fleet.num_drones`` rows per env group."""
        return cfg.fleet.num_drones

    @staticmethod
    def make_layout(cfg: TaskConfig, params) -> ObservationLayout:
        """The single-drone terms plus ``neighbours``."""
        base = ObservationLayout.from_config(cfg, params)
        return base.with_terms(neighbour_term(cfg.fleet.neighbours))

    def layout_episodes(self, rng: np.random.Generator, groups: int):
        """``(start, goal)`` NED m ``(groups, K, 3)`` of new episodes."""
        raise NotImplementedError

    # ------------------------------------------------------------ episodes of whole groups
    def _groups(self, n: int) -> int:
        if n % self.num_drones:
            raise ConfigError(
                f"num_envs must be a multiple of fleet.num_drones = {self.num_drones} "
                f"(one row per drone), got {n}"
            )
        return n // self.num_drones

    def initial_fields(self, rng: np.random.Generator, n: int) -> dict:
        """Starts and goals of ``n / K`` groups (drawn first), no contact yet."""
        k, groups = self.num_drones, self._groups(n)
        start, goal = self.layout_episodes(rng, groups)
        gap = np.full(groups, np.inf)
        if k > 1:
            ii, jj = np.triu_indices(k, 1)
            gap = pairwise_distance_m(start)[:, ii, jj].min(axis=1)
        return {
            "start_m": start.reshape(n, 3).T.copy(),
            "goal_m": goal.reshape(n, 3).T.copy(),
            "collision": np.tile(np.array([[0.0], [-1.0], [-1.0], [0.0]]), (1, n)),
            "min_separation_m": np.repeat(gap, k),
        }

    def sample_targets(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """A placeholder: :meth:`place_episodes` puts the goals in (no draw)."""
        return np.zeros((1, 3, n))

    def place_episodes(self, own: dict, targets: np.ndarray, x: np.ndarray):
        """Goals as targets; each start draw moved from the home point to its layout slot."""
        home = np.asarray(self.cfg.target_position_m, np.float64)[:, None]
        x[S.POSITION] += own["start_m"] - home
        return own.pop("goal_m")[None].copy(), x

    def reset_envs(self, state: TaskState, idx: np.ndarray, fresh: TaskState) -> TaskState:
        """Whole groups only: ``idx`` must hold every row of each group it touches."""
        k = self.num_drones
        rows = np.asarray(idx).reshape(-1, k) if np.size(idx) % k == 0 else None
        if rows is None or np.any(rows[:, 0] % k) or np.any(np.diff(rows, axis=1) != 1):
            raise ValueError(
                f"a fleet resets whole env groups: the reset mask must hold all rows "
                f"g*{k} .. g*{k}+{k - 1} of every group g it touches"
            )
        return super().reset_envs(state, idx, fresh)

    # ------------------------------------------------------------ physics of the fleet
    def _actuate(self, s: TaskState, a):
        """The substeps one by one: downwash before each, contacts swept over each."""
        x, nonfinite, integral, queue, path = fly_substeps(
            self, s, a, lambda x: self._disturbance(x, s.disturbance, s.coeffs)
        )
        return x, nonfinite, integral, queue, self._contacts(s, path)

    def _disturbance(self, x: np.ndarray, d_wind, coeffs):
        """The wind's body disturbance plus the downwash on each drone at state ``x``."""
        if self.downwash is None:
            return d_wind
        k = self.num_drones
        thrust = rotor_wrench(
            x[S.OMEGA1], x[S.OMEGA1 + 1], x[S.OMEGA1 + 2], x[S.OMEGA1 + 3], coeffs
        )[0]
        pos = group_rows(x[S.POSITION], k).transpose(1, 2, 0)  # (G, K, 3)
        force = downwash_force_world(pos, group_rows(thrust, k), self.downwash)
        rot = rotation_rows(x[S.EULER])
        d = np.array(body_disturbance(force.reshape(-1, 3).T, rot))
        return d if d_wind is None else d_wind + d

    def _contacts(self, s: TaskState, path: np.ndarray) -> dict:
        """The ``collision`` and ``min_separation_m`` fields after a step's ``path``."""
        k = self.num_drones
        if k < 2:
            return {}
        pos = group_rows(path, k).transpose(0, 2, 3, 1)  # (S + 1, G, K, 3)
        c = swept_contacts_path(pos, self.fleet.collision_radius_m)
        count = c.colliding.sum(axis=(1, 2))
        info = np.stack([c.collided, c.pair[:, 0], c.pair[:, 1], count]).astype(np.float64)
        gap = np.minimum(s.task_fields["min_separation_m"], np.repeat(c.min_separation_m, k))
        return {"collision": np.repeat(info, k, axis=1), "min_separation_m": gap}

    # ------------------------------------------------------------ ends, rewards, observation
    def _in_pair(self, s: TaskState) -> np.ndarray:
        """Rows that are a drone of their group's colliding pair this step."""
        col = s.task_fields["collision"]
        drone = np.arange(s.num_envs) % self.num_drones
        return (col[0] > 0) & ((col[1] == drone) | (col[2] == drone))

    def own_terminal(self, s: TaskState, rot, code: np.ndarray) -> np.ndarray:
        """The colliding pair's rows end ``collision``."""
        if self.num_drones > 1:
            code[self._in_pair(s)] = self.collision_code
        return code

    def _code(self, s: TaskState, rot) -> np.ndarray:
        """One code per group, on all its rows: a collision, else its lowest drone's end."""
        row = super()._code(s, rot)
        k = self.num_drones
        if k == 1:
            return row
        g = group_rows(row, k)
        first = g[np.arange(g.shape[0]), np.argmax(g != FLYING, axis=1)]
        collided = group_rows(s.task_fields["collision"][0], k)[:, 0] > 0
        return np.repeat(np.where(collided, self.collision_code, first), k)

    def _reward(self, s: TaskState, a, nxt: TaskState, rot, vel, code):
        """A single drone's reward; its own crash (or collision) pays the crash penalty,
        minus the proximity term."""
        crashed = self.crashed(super()._code(nxt, rot))
        r = self.step_reward(s, a, nxt, rot, vel, crashed)
        f = self.fleet
        if self.num_drones > 1 and f.proximity_penalty > 0:
            pos = group_rows(nxt.x[S.POSITION], self.num_drones).transpose(1, 2, 0)
            nearest = nearest_distance_m(pos).reshape(-1)
            contact = 2.0 * f.collision_radius_m
            near = np.clip((f.safety_distance_m - nearest) / (f.safety_distance_m - contact), 0, 1)
            r = r - f.proximity_penalty * near
        return r

    def _reference_inputs(self, s: TaskState, vel, rot):
        """The ``neighbours`` rows: k nearest per drone, 7 entries each (module docstring)."""
        k, f = self.num_drones, self.fleet
        pos = group_rows(s.x[S.POSITION], k).transpose(1, 2, 0)
        v = group_rows(np.asarray(vel), k).transpose(1, 2, 0)
        nb = nearest_neighbours(pos, v, f.neighbours, max_range_m=f.sensing_range_m)
        rows = np.concatenate([nb.features, nb.valid[..., None]], axis=-1)
        return vel, {"own": {"neighbours": rows.reshape(s.num_envs, -1).T}}

    def success(self, state, code, terminated):
        """No crash in the group and every drone within the success radius."""
        inside = state.distance_m < self.cfg.termination.success_radius_m
        group = group_rows(inside, self.num_drones).all(axis=1)
        return ~terminated & np.repeat(group, self.num_drones)

    def episode_info(self, state: TaskState, done: np.ndarray) -> dict:
        """``collision_count`` (pairs touching when the group ended), the group's
        ``min_separation_m`` over every substep, and ``drone``, the row's label in its group."""
        col = state.task_fields["collision"]
        return {
            "collision_count": col[3] * (col[0] > 0),
            "min_separation_m": state.task_fields["min_separation_m"],
            "drone": np.arange(state.num_envs) % self.num_drones,
        }

    def info(self, state: TaskState, code=None, done=None) -> dict:
        """The end-of-episode info plus ``collision_pair`` ``(N, 2)`` int: the group's
        first colliding drones ``(i, j)``, ``(-1, -1)`` without a collision."""
        out = super().info(state, code, done)
        done = out["_reason"]
        col = state.task_fields["collision"]
        hit = done & (col[0] > 0)
        out["collision_pair"] = np.where(hit[:, None], col[1:3].T, -1.0).astype(np.int64)
        out["_collision_pair"] = done.copy()
        return out

    # ------------------------------------------------------------ metrics of recorded groups
    @classmethod
    def trajectory_meta(cls, cfg: TaskConfig) -> dict:
        """K (what the group metrics need), the contact and safety distances (videos)."""
        return {
            "num_drones": cls.episode_rows(cfg),
            "collision_radius_m": cfg.fleet.collision_radius_m,
            "safety_distance_m": cfg.fleet.safety_distance_m,
        }

    @classmethod
    def episode_metrics(cls, traj) -> dict[str, np.ndarray]:
        """Per row (:func:`quadgym.evaluation.fleet_metrics`-style, group values repeated on
        every drone of the group): see :func:`fleet_episode_metrics`."""
        return fleet_episode_metrics(traj, traj.meta["num_drones"])


def fleet_episode_metrics(traj, k: int) -> dict[str, np.ndarray]:
    """``collision`` (1 if the group ended in a collision), ``collisions`` (pairs touching
    then), ``min_separation_m`` (the group's, over every substep), ``time_to_complete_s``
    (first time every drone of the group is within the success radius, NaN if never) and
    ``path_length_ratio`` (flown path over the straight start-goal distance, per drone);
    ``collision_pairs`` labels ``"group:i-j"`` (the summary lists them)."""
    end = getattr(traj, "end_info", {}) or {}
    n = traj.length.shape[0]
    collided = (traj.reason == "collision").astype(np.float64)
    count = np.asarray(end.get("collision_count", np.zeros(n)), dtype=np.float64)
    gap = np.asarray(end.get("min_separation_m", np.full(n, np.nan)), dtype=np.float64)
    samples = traj.position.shape[0]
    inside_ep = np.arange(samples)[:, None] <= traj.length[None, :]
    within = (traj.distance < traj.success_radius_m) & inside_ep
    together = group_rows(within, k).all(axis=2)  # (T + 1, G)
    first = np.argmax(together, axis=0)
    done_t = np.where(together.any(axis=0), first * traj.dt, np.nan)
    step = np.linalg.norm(np.diff(traj.position, axis=0), axis=-1)
    flown = np.where(inside_ep[1:], step, 0.0).sum(axis=0)
    straight = np.linalg.norm(traj.position[0] - traj.target[0], axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(straight > 0, flown / straight, np.nan)
    pair = np.asarray(end.get("collision_pair", np.full((n, 2), -1)))
    group = np.arange(n) // k
    labels = np.array(
        [f"{g}:{i}-{j}" if i >= 0 else "" for g, (i, j) in zip(group, pair)], dtype=object
    )
    return {
        "collision": collided,
        "collisions": count,
        "collision_pairs": labels,
        "min_separation_m": gap,
        "time_to_complete_s": np.repeat(done_t, k),
        "path_length_ratio": ratio,
    }
