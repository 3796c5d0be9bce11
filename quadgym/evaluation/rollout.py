"""Vectorized evaluation rollouts: N episodes at once, every agent on the same seeded starts.

:func:`rollout` creates ``QuadVectorEnv(num_envs=episodes, autoreset_mode="disabled")``,
resets it with ``seed`` and steps until every env has ended once. An env that has ended keeps
being stepped (with zero actions) so that the random streams (wind gusts, IMU noise) of the
others stay aligned across agents, but its recorded data is frozen at the end. With the same
config and seed every agent therefore sees the same initial states, the same waypoints and the
same wind draws; :func:`compare` asserts the initial states.

Plant changes (``plant=``): the env is built on the *nominal* vehicle (its config's vehicle
file), which fixes the action/observation interface (hover command, command scale) and what
model-based agents designed from ``env.params`` see; only the simulated physics uses ``plant``.
This is how a real vehicle whose mass or motors differ from the model behaves, and it keeps the
comparison fair: neither the policy nor the LQR is told about the change.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from quadgym.dynamics import QuadrotorParams
from quadgym.dynamics import state as S
from quadgym.envs.vector import QuadVectorEnv
from quadgym.evaluation.agents import Agent
from quadgym.tasks import core, get_task
from quadgym.tasks.config import TaskConfig


@dataclass
class Trajectories:
    """Recorded rollout of one agent: samples ``(T+1, N, ...)``, actions ``(T, N, ...)``.

    Sample ``k`` is the state after ``k`` control steps (``k = 0``: after reset). Env ``i``
    ended after ``length[i]`` steps; samples ``k > length[i]`` (and actions ``k >= length[i]``)
    are frozen copies of its last values (see :meth:`sample_mask`). ``world`` holds the
    task's ``episode_world`` at reset (env axis first), e.g. each race episode's own track.
    """

    agent: str
    task: str
    dt: float
    position: np.ndarray  # (T+1, N, 3) NED m
    target: np.ndarray  # (T+1, N, 3) current target, NED m
    attitude: np.ndarray  # (T+1, N, 3) Euler phi, theta, psi, rad
    velocity: np.ndarray  # (T+1, N, 3) world NED m/s
    actions: np.ndarray  # (T, N, 4) clipped actions
    rotor_commands: np.ndarray  # (T, N, 4) rad/s
    length: np.ndarray  # (N,) steps until the episode ended
    reason: np.ndarray  # (N,) str: time_limit, completed, ground, flipped, ...
    success: np.ndarray  # (N,) bool (env's is_success)
    final_error_m: np.ndarray  # (N,) m (env's final_error_m)
    returns: np.ndarray  # (N,) undiscounted sum of the env's rewards over the episode
    initial_state: np.ndarray  # (N, 16)
    hover_command: float  # rad/s, the nominal hover rotor command
    success_radius_m: float
    meta: dict[str, Any] = field(default_factory=dict)
    end_info: dict[str, np.ndarray] = field(default_factory=dict)  # the task's own end info
    progress: np.ndarray | None = None  # (T+1, N) int: targets reached / gates passed
    world: dict[str, np.ndarray] = field(default_factory=dict)  # the task's episode_world

    @property
    def episodes(self) -> int:
        """Number of episodes N."""
        return self.length.shape[0]

    @property
    def time(self) -> np.ndarray:
        """Sample times ``(T+1,)`` in seconds."""
        return np.arange(self.position.shape[0]) * self.dt

    def sample_mask(self) -> np.ndarray:
        """``(T+1, N)`` True where sample ``k`` belongs to the episode (``k <= length``)."""
        return np.arange(self.position.shape[0])[:, None] <= self.length[None, :]

    def action_mask(self) -> np.ndarray:
        """``(T, N)`` True where action ``k`` was applied in the episode (``k < length``)."""
        return np.arange(self.actions.shape[0])[:, None] < self.length[None, :]

    @property
    def error(self) -> np.ndarray:
        """Position error vector ``(T+1, N, 3)`` to the current target."""
        return self.position - self.target

    @property
    def distance(self) -> np.ndarray:
        """Distance to the current target ``(T+1, N)``."""
        return np.linalg.norm(self.error, axis=-1)

    def masked(self, values: np.ndarray) -> np.ndarray:
        """``values`` (T+1, N, ...) as float with NaN outside the episode (for plotting)."""
        out = np.array(values, dtype=np.float64)
        mask = self.sample_mask() if out.shape[0] == self.position.shape[0] else self.action_mask()
        out[~mask] = np.nan
        return out


def make_env(
    config: TaskConfig,
    episodes: int,
    plant: QuadrotorParams | None = None,
    vehicle: QuadrotorParams | None = None,
) -> QuadVectorEnv:
    """The evaluation env: ``episodes`` envs, autoreset disabled, optional plant change.

    A fleet task's episode is a group of K rows (one per drone), so the env has ``episodes
    K`` rows; the recorded arrays then hold one row per drone, group by group."""
    rows = get_task(config.task).episode_rows(config)
    return QuadVectorEnv(
        num_envs=episodes * rows,
        config=config,
        autoreset_mode="disabled",
        vehicle=vehicle,
        plant=plant,
    )


def rollout(
    agent: Agent,
    config: TaskConfig,
    episodes: int = 100,
    seed: int = 0,
    plant: QuadrotorParams | None = None,
    vehicle: QuadrotorParams | None = None,
    env: QuadVectorEnv | None = None,
) -> Trajectories:
    """Run ``episodes`` episodes of ``agent`` at once; every env runs until it ends once.

    Args:
        agent: the controller (:class:`~quadgym.evaluation.agents.Agent`).
        config: the task config.
        episodes: number of episodes N (= number of parallel envs).
        seed: reset seed; the same seed gives every agent the same starts (and wind).
        plant: vehicle to simulate instead of the nominal one (module docstring).
        vehicle: nominal vehicle instead of ``config.vehicle`` (interface and env.params).
        env: reuse an env built by :func:`make_env` (it is reset here).
    """
    if env is None:
        env = make_env(config, episodes, plant, vehicle)
    n = env.num_envs
    agent.check(env)
    obs, _ = env.reset(seed=seed)
    agent.reset(env)
    rec = _Recording(env)
    done = np.zeros(n, dtype=bool)
    with np.errstate(all="ignore"):
        for t in range(env.max_steps):
            a = np.asarray(agent.act(obs, env), dtype=np.float64)
            if a.shape != (n, 4):
                raise ValueError(
                    f"agent {agent.name!r} returned actions of shape {a.shape}, expected ({n}, 4)"
                )
            a = np.clip(np.nan_to_num(a, nan=0.0), -1.0, 1.0)
            a[done] = 0.0
            cmd = env.action_to_rotor_command(a.T).T
            obs, rew, term, trunc, info = env.step(a)
            rec.step(t, env, ~done, a, cmd, rew)
            ended = (term | trunc) & ~done
            if ended.any():
                rec.end(ended, t + 1, info)
                done |= ended
                if done.all():
                    break
    return rec.trajectories(agent.name, env, seed)


class _Recording:
    """The arrays of one rollout; an env's samples freeze once its episode has ended."""

    def __init__(self, env: QuadVectorEnv) -> None:
        n, T = env.num_envs, env.max_steps
        x0 = env.state
        self.x0 = x0
        self.pos, self.tgt, self.att, self.vel = (np.empty((T + 1, n, 3)) for _ in range(4))
        self.acts, self.cmds = np.zeros((T, n, 4)), np.zeros((T, n, 4))
        self.length = np.full(n, T, dtype=np.int64)
        self.reason = np.full(n, "", dtype=object)
        self.success = np.zeros(n, dtype=bool)
        self.final_dist = np.full(n, np.nan)
        self.returns = np.zeros(n)
        self.end_info: dict[str, np.ndarray] = {}
        self.last = 0
        self.pos[0], self.tgt[0], self.att[0] = x0[:, S.POSITION], env.target, x0[:, S.EULER]
        task = env.task_core
        self.world = task.episode_world(env.task_state)  # what the report draws around it
        self.prog = np.empty((T + 1, n), dtype=np.int64)
        self.prog[0] = task.progress(env.task_state)
        self.vel[0] = _world_velocity(x0, env.params)

    def step(self, t: int, env, live: np.ndarray, a, cmd, rew) -> None:
        """Record step ``t`` (actions ``t``, sample ``t + 1``) for the envs still ``live``."""
        x, keep = env.state, live[:, None]
        self.returns[live] += rew[live]
        self.acts[t] = np.where(keep, a, self.acts[t - 1]) if t else a
        self.cmds[t] = np.where(keep, cmd, self.cmds[t - 1]) if t else cmd
        self.pos[t + 1] = np.where(keep, x[:, S.POSITION], self.pos[t])
        self.tgt[t + 1] = np.where(keep, env.target, self.tgt[t])
        self.att[t + 1] = np.where(keep, x[:, S.EULER], self.att[t])
        self.vel[t + 1] = np.where(keep, _world_velocity(x, env.params), self.vel[t])
        self.prog[t + 1] = np.where(live, env.task_core.progress(env.task_state), self.prog[t])
        self.last = t + 1

    def end(self, ended: np.ndarray, length: int, info) -> None:
        """Episodes ``ended`` finished after ``length`` steps (reason, success from ``info``)."""
        self.reason[ended] = info["reason"][ended]
        self.success[ended] = info["is_success"][ended]
        self.final_dist[ended] = info["final_error_m"][ended]
        self.length[ended] = length
        for key, value in info.items():  # the task's own keys (episode_info, info)
            if key.startswith("_") or key in ("reason", "is_success", "final_error_m"):
                continue
            value = np.asarray(value)
            if key not in self.end_info:
                self.end_info[key] = np.zeros_like(value)
            self.end_info[key][ended] = value[ended]

    def trajectories(self, agent: str, env, seed: int) -> Trajectories:
        """The recording as :class:`Trajectories` (trimmed to the last step taken)."""
        sl, last = slice(0, self.last + 1), self.last
        return Trajectories(
            agent=agent,
            task=env.cfg.task,
            dt=env.dt,
            position=self.pos[sl],
            target=self.tgt[sl],
            attitude=self.att[sl],
            velocity=self.vel[sl],
            actions=self.acts[:last],
            rotor_commands=self.cmds[:last],
            length=self.length,
            reason=self.reason.astype(str),
            success=self.success,
            final_error_m=self.final_dist,
            returns=self.returns,
            initial_state=self.x0,
            hover_command=float(env.params.omega_hover_cmd_rad_s),
            success_radius_m=float(env.cfg.termination.success_radius_m),
            meta={"seed": seed, "episodes": env.num_envs, "max_steps": env.max_steps}
            | get_task(env.cfg.task).trajectory_meta(env.cfg),
            end_info=self.end_info,
            progress=self.prog[sl],
            world=self.world,
        )


def _world_velocity(x: np.ndarray, params: QuadrotorParams) -> np.ndarray:
    """World-frame (NED) velocity ``(N, 3)`` of states ``x`` ``(N, 16)``."""
    X = x.T
    rot = core.rotation_rows(X[S.EULER])
    return np.array(core.velocity_world(X, rot, params.model == "simplified")).T


def compare(
    agents: Sequence[Agent],
    config: TaskConfig,
    episodes: int = 100,
    seed: int = 0,
    plant: QuadrotorParams | None = None,
    vehicle: QuadrotorParams | None = None,
) -> list[Trajectories]:
    """:func:`rollout` for each agent on one env (same seed -> same starts, asserted)."""
    env = make_env(config, episodes, plant, vehicle)
    out: list[Trajectories] = []
    try:
        for agent in agents:
            traj = rollout(agent, config, episodes, seed, env=env)
            if out and not np.array_equal(traj.initial_state, out[0].initial_state):
                raise RuntimeError(
                    f"agent {agent.name!r} started from different initial states "
                    f"than {out[0].agent!r} with seed {seed}"
                )
            out.append(traj)
    finally:
        env.close()
    return out
