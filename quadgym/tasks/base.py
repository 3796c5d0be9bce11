"""A task as pure functions over a batched :class:`~quadgym.tasks.state.TaskState`.

In the style of Gymnasium's ``phys2d`` FuncEnv and gymnax: a :class:`Task` is built once from a
TaskConfig and the vehicles (immutable afterwards) and offers ``initial(rng, n)``,
``transition(state, action, rng)``, ``observation(state)``, ``reward(state, action,
next_state)``, ``terminal(state)`` and ``info(state, code, done)``; ``step`` fuses them for the
env (same numbers, computed once). All of it is written once, over ``(k, N)`` arrays.
How an episode ends (``terminal``, ``info``, the reason codes) is its base
:class:`~quadgym.tasks.termination.Termination`.

A task subclass sets its targets (``sample_targets``, ``reached``), its success rule
(``success``) and, where it has them, its own config section (``config_class``), state arrays
(``state_fields``, drawn in ``initial_fields``), terminal reasons (``reasons``, set in
``own_terminal``), info and metrics (``episode_info``, ``episode_metrics``). What every task
shares - wind, IMU, latency, noise, randomization, observation memories - are the layers of
:mod:`quadgym.layers`, applied here in their documented order. The env shell
(:class:`quadgym.envs.QuadVectorEnv`) owns the RNG, autoreset and the Gymnasium contract.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from quadgym.dynamics import QuadrotorDynamics, QuadrotorParams
from quadgym.dynamics import state as S
from quadgym.dynamics.frames import frame_rows
from quadgym.layers.imu import ImuLayer
from quadgym.layers.latency import ActionLatency, ObservationLatency
from quadgym.layers.memory import ErrorIntegral, History
from quadgym.layers.randomization import RandomizationLayer, sample_delays
from quadgym.layers.wind import WindLayer
from quadgym.sensors import imu
from quadgym.tasks.actions import build_action_mode
from quadgym.tasks.config import TaskConfig
from quadgym.tasks.core import (
    current_target,
    norm3,
    physics_step,
    sample_start,
)
from quadgym.tasks.observation import ObservationLayout, ObsInputs, observation_entries
from quadgym.tasks.rewards import StepReward
from quadgym.tasks.state import TaskState, scatter
from quadgym.tasks.termination import Termination


class StepResult(NamedTuple):
    """What one fused step returns for N envs."""

    state: TaskState
    observation: np.ndarray
    reward: np.ndarray
    code: np.ndarray


class Task(Termination):
    """Base task: fly a vehicle toward ``targets[target_index]``; subclasses set the targets.

    Args:
        cfg: the task configuration (an instance of the task's ``config_class``).
        params: the interface vehicle (action scale, observation normalization).
        plant: the simulated vehicle (defaults to ``params``); randomization draws around it.
    """

    name = ""
    env_id: str | None = None  # the Gymnasium id, e.g. "quadgym/Hover-v0"
    config_class: type = TaskConfig
    state_fields: tuple[str, ...] = ()  # names of the task's own TaskState.task_fields
    summary_columns: tuple[tuple[str, str, str], ...] = ()  # (header, summary key, format)
    has_waypoints = False  # reaching a target pays reward.waypoint and moves to the next

    @classmethod
    def episode_rows(cls, cfg: TaskConfig) -> int:
        """Batch rows per episode: 1, or the K drones of a fleet (quadgym.tasks.fleet), whose
        rows start, end and reset together; an env's ``num_envs`` is a multiple of it."""
        return 1

    def __init__(self, cfg: TaskConfig, params: QuadrotorParams, plant: QuadrotorParams | None):
        self.cfg, self.params = cfg, params
        self.plant = plant if plant is not None else params
        self.dt, self.max_steps = cfg.dt, cfg.max_steps
        self.dynamics = QuadrotorDynamics(self.plant, cfg.dt, cfg.physics_substeps, cfg.integrator)
        self.actions = build_action_mode(cfg, params, self.plant)
        self.inner_loop = hasattr(self.actions, "fly")  # the mode runs the physics (ctbr)
        self.layout = self.make_layout(cfg, params)
        self.simplified = params.model == "simplified"
        self.num_targets = self.count_targets(cfg)
        self._build_termination(cfg)
        self.step_reward = StepReward(cfg.reward, self.has_waypoints)
        self._build_layers(cfg, params)

    def _build_layers(self, cfg: TaskConfig, params: QuadrotorParams) -> None:
        """The feature layers the config switches on (None where off)."""
        self.wind = WindLayer.build(cfg)
        self.imu = ImuLayer.build(cfg, params.gravity_m_s2)
        self.randomization = RandomizationLayer.build(cfg, self.plant)
        hover = self.actions.action(np.full((1, 4), params.omega_hover_cmd_rad_s))[0]
        self.action_latency = ActionLatency.build(cfg, hover)
        self.obs_latency = ObservationLatency.build(cfg, self.layout)
        self.err_integral = ErrorIntegral.build(cfg)
        self.history = History.build(cfg, self.layout)

    # ------------------------------------------------------------ hooks for subclasses
    @staticmethod
    def count_targets(cfg: TaskConfig) -> int:
        """Targets per episode K."""
        return 1

    @staticmethod
    def make_layout(cfg: TaskConfig, params: QuadrotorParams) -> ObservationLayout:
        """The observation layout of the task (a task with terms of its own overrides it)."""
        return ObservationLayout.from_config(cfg, params)

    def initial_fields(self, rng: np.random.Generator, n: int) -> dict:
        """The task's own ``task_fields`` of new episodes (drawn first)."""
        return {}

    def sample_targets(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """Targets ``(K, 3, n)`` NED m of new episodes."""
        raise NotImplementedError

    def place_episodes(self, own: dict, targets: np.ndarray, x: np.ndarray):
        """``(targets, x)`` of new episodes after the start draw, moved by the task's own
        fields (a fleet puts each drone on its layout); unchanged here."""
        return targets, x

    def reached(self, dist: np.ndarray) -> np.ndarray | None:
        """Whether the current target counts as reached ``(N,)``, or None (never)."""
        return None

    @classmethod
    def episode_metrics(cls, traj: Any) -> dict[str, np.ndarray]:
        """The task's own per-episode metrics ``(N,)`` of recorded trajectories (arrays of
        :class:`quadgym.evaluation.rollout.Trajectories`: position, target, length, dt,
        reason, meta); summarized as mean and median by the evaluation."""
        return {}

    @classmethod
    def trajectory_meta(cls, cfg: TaskConfig) -> dict[str, Any]:
        """What :meth:`episode_metrics` needs of the config, kept with the trajectories."""
        return {}

    def episode_world(self, state: TaskState) -> dict[str, np.ndarray]:
        """The world of each env's episode beyond its flight, ``key -> (N, ...)``, recorded
        at reset for the flight report: every waypoint in order (``waypoints_m`` ``(N, K,
        3)``) where the task has waypoints; a race's track."""
        if not self.has_waypoints:
            return {}
        return {"waypoints_m": state.targets.transpose(2, 0, 1).copy()}

    def progress(self, state: TaskState) -> np.ndarray:
        """Targets reached so far ``(N,)`` int, recorded every step for the flight report
        (the waypoint counter; a race's gate counter)."""
        return state.target_index.copy()

    # ------------------------------------------------------------ pure functions
    def initial(self, rng: np.random.Generator, n: int) -> TaskState:
        """State of ``n`` new episodes (draws in the order of :mod:`quadgym.layers`)."""
        own = self.initial_fields(rng, n)
        targets = self.sample_targets(rng, n)
        home = np.asarray(self.cfg.target_position_m, np.float64)[:, None]
        x = sample_start(rng, n, home, self.cfg.init, self.params)
        targets, x = self.place_episodes(own, targets, x)
        fields: dict = {"coeffs": self.dynamics.coefficients}
        if self.wind is not None:
            fields |= self.wind.initial(rng, x, self.simplified)
        if self.randomization is not None:
            fields |= self.randomization.initial(rng, n)
        if self.imu is not None:
            fields |= self.imu.initial(x)
        if self.inner_loop:
            fields["rate_integral"] = np.zeros((self.actions.integral_rows, n))
        if self.err_integral is not None:
            fields |= self.err_integral.initial(n)
        if self.history is not None:
            fields |= self.history.initial(x)
        state = TaskState(
            x=x,
            targets=targets,
            target_index=np.zeros(n, np.int64),
            steps=np.zeros(n, np.int64),
            prev_action=np.zeros((4, n)),
            distance_m=norm3(x[S.POSITION] - targets[0]),
            task_fields=own,
            **fields,
        )
        if self.action_latency is None and self.obs_latency is None:
            return state
        action_delay, obs_delay = sample_delays(rng, n, self.cfg)
        if self.action_latency is not None:
            state = state._replace(**self.action_latency.initial(action_delay, n))
        if self.obs_latency is not None:
            first = self._components(state, *self.kinematics(x))
            state = state._replace(**self.obs_latency.initial(first, obs_delay, rng, n))
        return state

    def reset_envs(self, state: TaskState, idx: np.ndarray, fresh: TaskState) -> TaskState:
        """``state`` with envs ``idx`` replaced by the new episodes ``fresh``."""
        fields = scatter(state, idx, fresh)
        if self.randomization is not None:
            fields["coeffs"] = self.randomization.coefficients(fields["randomized"], state.num_envs)
        return state._replace(**fields)

    def transition(self, state: TaskState, action, rng: np.random.Generator) -> TaskState:
        """Next state under clipped ``action`` ``(4, N)`` (physics, layers, targets)."""
        return self._advance(state, action, rng)[0]

    def observation(self, state: TaskState) -> np.ndarray:
        """Observation ``(N, D)`` float32 (layout ``self.layout``)."""
        return self._observe(state, *self.kinematics(state.x))

    def reward(self, state: TaskState, action, next_state: TaskState) -> np.ndarray:
        """Per-step reward ``(N,)`` of ``action`` taking ``state`` to ``next_state``."""
        rot, vel = self.kinematics(next_state.x)
        return self._reward(state, action, next_state, rot, vel, self._code(next_state, rot))

    def step(self, state: TaskState, action, rng: np.random.Generator) -> StepResult:
        """transition + reward + terminal + observation at once, for ``(4, N)`` actions."""
        nxt, rot, vel = self._advance(state, action, rng)
        code = self._code(nxt, rot)
        rew = self._reward(state, action, nxt, rot, vel, code)
        return StepResult(nxt, self._observe(nxt, rot, vel), rew, code)

    # ------------------------------------------------------------ the step, over arrays
    def _actuate(self, s: TaskState, a):
        """Latency, action mode and physics: (x, nonfinite, rate-loop integral, queue, own),
        ``own`` the task fields the physics updates (a fleet's contacts; {} here)."""
        applied, queue = a, s.action_queue
        if self.action_latency is not None:
            applied, queue = self.action_latency.apply(s, a)
        if self.inner_loop:  # an action mode with a loop at the physics rate (ctbr)
            x, nonfinite, integral = self.actions.fly(s, applied)
            return x, nonfinite, integral, queue, {}
        cmd = self.actions.command(applied)
        x, nonfinite = physics_step(self.dynamics, s.x, cmd, s.disturbance, s.coeffs)
        return x, nonfinite, s.rate_integral, queue, {}

    def kinematics(self, x: np.ndarray) -> tuple:
        """``(the 9 entries of R, the 3 of the world velocity)``, blocks of ``(N,)`` rows, of
        states ``x``: computed once per step and handed to every function of it."""
        return frame_rows(x, self.simplified)

    def _advance(self, s: TaskState, a, rng):
        """(next state, rotation entries, world velocity) of one step."""
        x, nonfinite, integral, action_queue, own = self._actuate(s, a)
        rot, vel = self.kinematics(x)
        fields: dict = {}
        if self.wind is not None:
            fields |= self.wind.advance(s, rot, vel, rng)
        if self.imu is not None:
            d = fields.get("disturbance", s.disturbance)
            fields |= self.imu.advance(x, d, s.coeffs, s.attitude_est, rng)
        err = x[S.POSITION] - current_target(s.targets, s.target_index, self.num_targets)
        dist = norm3(err)
        index = s.target_index
        reached = self.reached(dist)
        if reached is not None:
            index = index + (reached & (index < self.num_targets))
        if self.err_integral is not None:  # the error to the target flown toward
            fields |= self.err_integral.advance(s.err_integral, err, dist)
        if self.history is not None:
            fields |= self.history.advance(s.history, s.x, s.prev_action)
        nxt = s._replace(
            x=x,
            target_index=index,
            steps=s.steps + 1,
            prev_action=a,
            distance_m=dist,
            nonfinite=nonfinite,
            action_queue=action_queue,
            rate_integral=integral,
            task_fields={**s.task_fields, **own} if own else s.task_fields,
            **fields,
        )
        if self.obs_latency is not None:
            comps = self._components(nxt, rot, vel)
            nxt = nxt._replace(**self.obs_latency.advance(nxt, comps, rng))
        return nxt, rot, vel

    def _reward(self, s: TaskState, a, nxt: TaskState, rot, vel, code) -> np.ndarray:
        return self.step_reward(s, a, nxt, rot, vel, self.crashed(code))

    def _observe(self, s: TaskState, rot, vel) -> np.ndarray:
        """The observation ``(N, D)`` float32, clipped to the layout bounds."""
        if self.obs_latency is not None:
            entries = ObservationLatency.seen(s)
        else:
            entries = self._components(s, rot, vel)
        obs = entries.T.astype(np.float32)
        np.minimum(obs, self.layout.high, out=obs)
        np.maximum(obs, self.layout.low, out=obs)
        return obs

    def _components(self, s: TaskState, rot, vel) -> np.ndarray:
        """The observation entries ``(D, N)`` (float64, unclipped) of state ``s``."""
        x, k = s.x, self.num_targets
        tgt = current_target(s.targets, s.target_index, k)
        if self.imu is not None:
            euler, rates, obs_rot, acc = s.attitude_est, s.gyro, None, s.accel
        else:
            euler, rates, obs_rot, acc = x[S.EULER], x[S.BODY_RATES], rot, None
            if self.cfg.observation.accelerometer:
                acc = imu.accelerometer(x, s.disturbance, s.coeffs)
        next_rel = None
        if "next_target" in self.layout.slices:
            next_rel = current_target(s.targets, s.target_index + 1, k) - tgt
        vel, extra = self._reference_inputs(s, vel, rot)
        history = None if s.history is None else s.history.reshape(-1, s.num_envs)
        inputs = ObsInputs(
            x=x,
            err=x[S.POSITION] - tgt,
            vel=vel,
            euler=euler,
            rot=obs_rot,
            rates=rates,
            acc=acc,
            prev_action=s.prev_action,
            next_rel=next_rel,
            err_integral=s.err_integral,
            history=history,
            **extra,
        )
        return observation_entries(self.layout, inputs)

    def _reference_inputs(self, s: TaskState, vel, rot):
        """(velocity relative to the target, extra ObsInputs fields): the target is at rest
        here; a moving target (``track.py``) subtracts its velocity and adds its terms.
        ``rot``: the 9 entries of the state's body-to-world R (:func:`.core.rotation_rows`)."""
        return vel, {}
