"""A task as pure functions over a batched :class:`~quadgym.tasks.state.TaskState`.

In the style of Gymnasium's ``phys2d`` FuncEnv and gymnax: a :class:`Task` is built once from a
TaskConfig and the vehicles (immutable afterwards) and offers ``initial(rng, n)``,
``transition(state, action, rng)``, ``observation(state)``, ``reward(state, action,
next_state)``, ``terminal(state)`` and ``info(state, code, done)``; ``step`` fuses them for the
env (same numbers, computed once). Tasks differ in a few hooks (``sample_targets``,
``reached``, ``success``); see ``hover.py`` and ``waypoint.py``. The env shell
(:class:`quadgym.envs.QuadVectorEnv`) owns the RNG, autoreset and the Gymnasium contract.
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import NamedTuple

import numpy as np

from quadgym.disturbances import wind
from quadgym.dynamics import QuadrotorDynamics, QuadrotorParams
from quadgym.dynamics import state as S
from quadgym.sensors import imu
from quadgym.tasks import randomization, rewards
from quadgym.tasks.actions import build_action_mode
from quadgym.tasks.config import TaskConfig
from quadgym.tasks.core import norm3, rotation_rows, velocity_world
from quadgym.tasks.observation import (
    ObservationLayout,
    ObsInputs,
    integrate_error,
    noise_std,
    observation_components,
)
from quadgym.tasks.paths import FLYING, REASONS, ArrayPath, ScalarPath
from quadgym.tasks.state import TaskState

_REASON_NAMES = np.array(("time_limit", *REASONS[1:]), dtype=object)  # code 0 ends by time


class StepResult(NamedTuple):
    """What one fused step returns (N envs; floats/ints for :meth:`Task.step_scalar`)."""

    state: TaskState
    observation: np.ndarray
    reward: np.ndarray
    code: np.ndarray


class Task:
    """Base task: fly a vehicle toward ``targets[target_index]``; subclasses set the targets.

    Args:
        cfg: the task configuration.
        params: the interface vehicle (action scale, observation normalization).
        plant: the simulated vehicle (defaults to ``params``); randomization draws around it.
    """

    name = ""
    has_waypoints = False  # reaching a target pays reward.waypoint and moves to the next

    def __init__(self, cfg: TaskConfig, params: QuadrotorParams, plant: QuadrotorParams | None):
        self.cfg, self.params = cfg, params
        self.plant = plant if plant is not None else params
        self.dt, self.max_steps = cfg.dt, cfg.max_steps
        self.dynamics = QuadrotorDynamics(self.plant, cfg.dt, cfg.physics_substeps,
                                          cfg.integrator)  # fmt: skip
        self.actions = build_action_mode(cfg, params, self.plant)
        self.inner_loop = hasattr(self.actions, "fly")  # the mode runs the physics (ctbr)
        self.layout = self.make_layout(cfg, params)
        self.simplified = params.model == "simplified"
        self.num_targets = self.count_targets(cfg)
        t = cfg.termination
        self.limits = SimpleNamespace(max_distance_m=t.max_distance_m, ground_z_m=t.ground_z_m,
                                      cos_max_tilt=float(np.cos(t.max_tilt_rad)))  # fmt: skip
        self.dryden = wind.dryden_params(cfg.wind)
        self.gust_ab = (wind.gust_coefficients(self.dt, cfg.wind)
                        if cfg.wind.enabled and self.dryden is None else None)  # fmt: skip
        self.obs_noise_std = noise_std(cfg.observation.noise_std, self.layout)
        lat, r = cfg.latency, cfg.randomization
        self.action_queue_len = lat.action_steps + r.action_latency_steps + 1
        self.obs_queue_len = lat.observation_steps + r.observation_latency_steps + 1
        self.action_latency = self.action_queue_len > 1
        self.obs_buffered = self.obs_queue_len > 1 or self.obs_noise_std is not None
        o = cfg.observation
        self.imu = (imu.ImuNoise(o.accel_noise_std_m_s2, o.gyro_noise_std_rad_s,
                                 o.complementary_alpha) if o.imu else None)  # fmt: skip

    # ------------------------------------------------------------ hooks for subclasses
    @staticmethod
    def count_targets(cfg: TaskConfig) -> int:
        """Targets per episode K."""
        return 1

    def sample_targets(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """Targets ``(K, 3, n)`` NED m of new episodes."""
        raise NotImplementedError

    def reached(self, dist):
        """Whether the current target counts as reached (components), or None (never)."""
        return None

    def success(self, code: np.ndarray, terminated: np.ndarray, dist: np.ndarray) -> np.ndarray:
        """``is_success`` of envs whose episode ends now."""
        raise NotImplementedError

    # ------------------------------------------------------------ pure functions
    def initial(self, rng: np.random.Generator, n: int) -> TaskState:
        """State of ``n`` new episodes (draws: the task's own fields, targets, start, wind,
        parameters, in order)."""
        cfg, p = self.cfg, self.params
        own = self.initial_fields(rng, n)
        targets = self.sample_targets(rng, n)
        x = _sample_start(rng, n, np.asarray(cfg.target_position_m, np.float64)[:, None],
                          cfg.init, p)  # fmt: skip
        air_mean = gust = d = turbulence = None
        if cfg.wind.enabled:
            air_mean = wind.sample_mean_wind(rng, n, cfg.wind, cfg.randomization.wind_speed_m_s)
            if self.dryden is None:
                gust = wind.sample_gust(rng, n, cfg.wind)
            else:
                turbulence, gust = wind.sample_turbulence(rng, air_mean, self.dryden)
            # The first step of the episode feels this episode's wind, not the last one's.
            rot = rotation_rows(x[S.PHI], x[S.THETA], x[S.PSI])
            air = [a + g for a, g in zip(air_mean, gust)]
            vel = velocity_world(x, rot, self.simplified)
            d = np.array(wind.wind_disturbance(air, vel, rot, cfg.wind.force_per_speed_N_s_m))
        values = {}
        coeffs = self.dynamics.coefficients
        if randomization.active(cfg):
            values = randomization.sample_vehicle(rng, n, cfg, self.plant)
            coeffs = randomization.coefficients(self.plant, values, n)
        est = gyro = acc = None
        if self.imu is not None:
            est, gyro = x[S.EULER].copy(), x[S.BODY_RATES].copy()
            acc = np.zeros((3, n))
            acc[2] = p.gravity_m_s2
        state = TaskState(
            x=x, targets=targets, target_index=np.zeros(n, np.int64),
            steps=np.zeros(n, np.int64), prev_action=np.zeros((4, n)),
            distance_m=norm3(x[S.POSITION] - targets[0]), nonfinite=None, air_mean=air_mean,
            gust=gust, disturbance=d, attitude_est=est, gyro=gyro, accel=acc, coeffs=coeffs,
            randomized=values, rate_integral=np.zeros((3, n)) if self.inner_loop else None,
            turbulence=turbulence,
            err_integral=np.zeros((3, n)) if cfg.observation.error_integral else None,
            history=self._initial_history(x) if cfg.observation.history_steps else None,
            **own,
        )  # fmt: skip
        if self.action_latency or self.obs_buffered:
            state = self._initial_queues(rng, n, state)
        return state

    @staticmethod
    def make_layout(cfg: TaskConfig, params: QuadrotorParams) -> ObservationLayout:
        """The observation layout of the task (a task with terms of its own overrides it)."""
        return ObservationLayout.from_config(cfg, params)

    def initial_fields(self, rng: np.random.Generator, n: int) -> dict:
        """TaskState fields of a task's own (drawn first; e.g. the track task's reference),
        in place before anything derived from the state (observation queues) is built."""
        return {}

    def _initial_history(self, x: np.ndarray) -> np.ndarray:
        """History of new episodes: the start's rotor entries and zero actions, repeated."""
        entry = np.concatenate([self._rotor_entries(x), np.zeros((4, x.shape[1]))])
        return np.repeat(entry[None], self.cfg.observation.history_steps, axis=0)

    def _rotor_entries(self, x) -> list:
        lay = self.layout
        return [x[S.OMEGA1 + i] * lay.rotor_gain - lay.rotor_offset for i in range(4)]

    def _initial_queues(self, rng, n: int, state: TaskState) -> TaskState:
        """Latency queues of new episodes: hover actions, the first observation repeated."""
        action_delay, obs_delay = randomization.sample_delays(rng, n, self.cfg)
        fields = {}
        if self.action_latency:
            hover = self.actions.action(np.full((1, 4), self.params.omega_hover_cmd_rad_s))
            fields["action_queue"] = np.repeat(hover.T[None], self.action_queue_len, 0)
            fields["action_queue"] = np.repeat(fields["action_queue"], n, axis=2)
            fields["action_delay"] = np.zeros(n, np.int64) if action_delay is None else action_delay
        if self.obs_buffered:
            x = state.x
            rot = rotation_rows(x[S.PHI], x[S.THETA], x[S.PSI])
            first = self._noisy(
                self._components(state, rot, velocity_world(x, rot, self.simplified), ArrayPath),
                rng,
                n,
                ArrayPath,
            )
            fields["obs_queue"] = np.repeat(np.asarray(first)[None], self.obs_queue_len, 0)
            fields["obs_delay"] = np.zeros(n, np.int64) if obs_delay is None else obs_delay
        return state._replace(**fields)

    def transition(self, state: TaskState, action, rng: np.random.Generator) -> TaskState:
        """Next state under clipped ``action`` ``(4, N)`` (physics, wind, IMU, targets)."""
        return self._advance(state, action, rng, ArrayPath)[0]

    def observation(self, state: TaskState) -> np.ndarray:
        """Observation ``(N, D)`` float32 (layout ``self.layout``)."""
        x = state.x
        rot = rotation_rows(x[S.PHI], x[S.THETA], x[S.PSI])
        return self._observe(state, rot, velocity_world(x, rot, self.simplified), ArrayPath)

    def terminal(self, state: TaskState) -> np.ndarray:
        """Termination reason ``(N,)`` int64 after a step (``REASONS``; 0 = flying)."""
        x = state.x
        cos_tilt = np.cos(x[S.PHI]) * np.cos(x[S.THETA])  # R22
        return ArrayPath.code(state.distance_m, cos_tilt, x[S.Z], state.nonfinite,
                              state.target_index, self.num_targets, self.limits)  # fmt: skip

    def reward(self, state: TaskState, action, next_state: TaskState) -> np.ndarray:
        """Per-step reward ``(N,)`` of ``action`` taking ``state`` to ``next_state``."""
        x = next_state.x
        rot = rotation_rows(x[S.PHI], x[S.THETA], x[S.PSI])
        vel = velocity_world(x, rot, self.simplified)
        code = self.terminal(next_state)
        return self._reward(state, action, next_state, rot, vel, code, ArrayPath)

    def info(self, state: TaskState, code=None, done=None) -> dict:
        """End-of-episode info of the envs in ``done`` (Gymnasium's ``_key`` mask layout).

        ``code`` defaults to :meth:`terminal` of ``state``; ``done`` to terminated or at the
        config's time limit (the env passes both: it may have a shorter limit).
        """
        if code is None:
            code = self.terminal(state)
        terminated = code != FLYING
        if done is None:
            done = terminated | (state.steps >= self.max_steps)
        dist = state.distance_m
        reason = np.where(done, _REASON_NAMES[code], "")
        return {
            "reason": reason, "_reason": done.copy(),
            "is_success": self.success(code, terminated, dist) & done,
            "_is_success": done.copy(),
            "final_distance_m": np.where(done, dist, 0.0), "_final_distance_m": done.copy(),
        }  # fmt: skip

    def step(self, state: TaskState, action, rng: np.random.Generator) -> StepResult:
        """transition + reward + terminal + observation at once, for ``(4, N)`` actions."""
        nxt, rot, vel = self._advance(state, action, rng, ArrayPath)
        code = self._code(nxt, rot, ArrayPath)
        rew = self._reward(state, action, nxt, rot, vel, code, ArrayPath)
        return StepResult(nxt, self._observe(nxt, rot, vel, ArrayPath), rew, code)

    def step_scalar(self, view: TaskState, action: list, rng) -> StepResult:
        """:meth:`step` for N = 1 on Python floats: ``view`` is a one-env state as
        :func:`~quadgym.tasks.paths.unpack` gives it, ``action`` 4 clipped floats. Returns the
        next view, the observation ``(1, D)``, and the reward and code as a float and an int."""
        nxt, rot, vel = self._advance(view, action, rng, ScalarPath)
        code = self._code(nxt, rot, ScalarPath)
        rew = self._reward(view, action, nxt, rot, vel, code, ScalarPath)
        return StepResult(nxt, self._observe(nxt, rot, vel, ScalarPath), rew, code)

    # ------------------------------------------------------------ written once over components
    def _actuate(self, s: TaskState, a, P):
        """Physics of one step: (x, nonfinite, rate-loop integral, action queue)."""
        applied, action_queue = a, s.action_queue
        if action_queue is not None:  # actuation latency: the action of delay steps ago
            action_queue = P.push(action_queue, a)
            applied = P.pick(action_queue, s.action_delay)
        if self.inner_loop:  # an action mode with a loop at the physics rate (ctbr)
            x, nonfinite, integral = self.actions.fly(P, s, applied)
            return x, nonfinite, integral, action_queue
        x, nonfinite = P.physics(self.dynamics, s.x, P.command(self.actions, applied),
                                 s.disturbance, s.coeffs)  # fmt: skip
        return x, nonfinite, s.rate_integral, action_queue

    def _wind(self, s: TaskState, rot, vel, rng, n: int, P):
        """Wind of the next step: (gust, disturbance d, Dryden state)."""
        gust, d, turbulence = s.gust, s.disturbance, s.turbulence
        w = self.cfg.wind
        if self.gust_ab is not None:
            gust = P.rows(wind.advance_gust(gust, P.normal(rng, n), *self.gust_ab))
            air = [am + g for am, g in zip(s.air_mean, gust)]
            d = P.rows(wind.wind_disturbance(air, vel, rot, w.force_per_speed_N_s_m))
        if self.dryden is not None:
            turbulence, gust, rates = wind.advance_turbulence(turbulence, s.air_mean, rng,
                                                              self.dt, self.dryden)  # fmt: skip
            air = [am + g for am, g in zip(s.air_mean, gust)]
            d = wind.wind_disturbance(air, vel, rot, w.force_per_speed_N_s_m)
            if rates is not None:
                d = wind.add_wind_moment(d, rates, rot, w.moment_per_rate_Nm_s_rad)
            d = P.rows(d)
        return gust, d, turbulence

    def _advance(self, s: TaskState, a, rng, P):
        """(next state, rotation entries, world velocity) of one step on path ``P``."""
        m = P.m
        x, nonfinite, integral, action_queue = self._actuate(s, a, P)
        rot = rotation_rows(x[S.PHI], x[S.THETA], x[S.PSI], m)
        vel = velocity_world(x, rot, self.simplified)
        n = s.num_envs if P is ArrayPath else 1
        gust, d, turbulence = self._wind(s, rot, vel, rng, n, P)
        est, gyro, acc = s.attitude_est, s.gyro, s.accel
        if self.imu is not None:
            gyro_noise, accel_noise = P.normal(rng, n), P.normal(rng, n)
            gyro, acc = imu.read(x, d, s.coeffs, self.imu, gyro_noise, accel_noise)
            est = imu.complementary_update(est, gyro, acc, self.dt, self.imu.alpha, m)
            est, gyro, acc = P.rows(est), P.rows(gyro), P.rows(acc)
        tgt = P.target(s.targets, s.target_index, self.num_targets)
        dist = norm3([x[S.X] - tgt[0], x[S.Y] - tgt[1], x[S.Z] - tgt[2]], m)
        index = s.target_index
        reached = self.reached(dist)
        if reached is not None:
            index = P.advance(index, reached, self.num_targets)
        err_int = s.err_integral
        if err_int is not None:  # clipped integral of the error to the target flown toward
            err = [x[S.X] - tgt[0], x[S.Y] - tgt[1], x[S.Z] - tgt[2]]
            err_int = P.rows(integrate_error(err_int, err, dist, self.cfg.observation, self.dt, m))
        history = s.history
        if history is not None:  # the step before this one: its rotors and its previous action
            history = P.push(history, [*self._rotor_entries(s.x), *s.prev_action])
        nxt = s._replace(x=x, target_index=index, steps=s.steps + 1, prev_action=a,
                         distance_m=dist, nonfinite=nonfinite, gust=gust, disturbance=d,
                         attitude_est=est, gyro=gyro, accel=acc, turbulence=turbulence,
                         action_queue=action_queue, err_integral=err_int,
                         history=history, rate_integral=integral)  # fmt: skip
        if s.obs_queue is not None:  # observation latency / noise: queue this step's entries
            now = self._noisy(self._components(nxt, rot, vel, P), rng, n, P)
            nxt = nxt._replace(obs_queue=P.push(s.obs_queue, now))
        return nxt, rot, vel

    def _noisy(self, comps, rng, n: int, P):
        """Observation entries plus Gaussian noise of ``observation.noise_std`` (if any)."""
        if self.obs_noise_std is None:
            return comps
        z = P.noise(rng, len(comps), n)
        return [c + sd * zi for c, sd, zi in zip(comps, self.obs_noise_std, z)]

    def _code(self, s: TaskState, rot, P):
        return P.code(s.distance_m, rot[8], s.x[S.Z], s.nonfinite, s.target_index,
                      self.num_targets, self.limits)  # fmt: skip

    def _reward(self, s: TaskState, a, nxt: TaskState, rot, vel, code, P):
        return rewards.reward(self.cfg.reward, s, a, nxt, rot, vel, code, P, self.has_waypoints)

    def _observe(self, s: TaskState, rot, vel, P):
        if s.obs_queue is not None:
            return P.observation(P.pick(s.obs_queue, s.obs_delay), self.layout)
        return P.observation(self._components(s, rot, vel, P), self.layout)

    def _components(self, s: TaskState, rot, vel, P) -> list:
        """The observation entries (float64 components, unclipped) of state ``s``."""
        x, k = s.x, self.num_targets
        tgt = P.target(s.targets, s.target_index, k)
        err = [x[S.X] - tgt[0], x[S.Y] - tgt[1], x[S.Z] - tgt[2]]
        if self.imu is not None:
            euler, rates, obs_rot, acc = s.attitude_est, s.gyro, None, s.accel
        else:
            euler, rates = [x[S.PHI], x[S.THETA], x[S.PSI]], [x[S.P], x[S.Q], x[S.R]]
            obs_rot, acc = rot, None
            if self.cfg.observation.accelerometer:
                acc = imu.accelerometer(x, s.disturbance, s.coeffs)
        next_rel = None
        if "next_target" in self.layout.slices:
            nxt = P.target(s.targets, s.target_index + 1, k)
            next_rel = [nxt[i] - tgt[i] for i in range(3)]
        vel, extra = self._reference_inputs(s, vel, P)
        inputs = ObsInputs(x=x, err=err, vel=vel, euler=euler, rot=obs_rot, rates=rates, acc=acc,
                           prev_action=s.prev_action, next_rel=next_rel, m=P.m,
                           err_integral=s.err_integral,
                           history=None if s.history is None else P.flatten(s.history),
                           **extra)  # fmt: skip
        return observation_components(self.layout, inputs)

    def _reference_inputs(self, s: TaskState, vel, P):
        """(velocity relative to the target, extra ObsInputs fields): the target is at rest
        here; a moving target (``track.py``) subtracts its velocity and adds its terms."""
        return vel, {}


def _sample_start(rng, n: int, home: np.ndarray, init, params: QuadrotorParams) -> np.ndarray:
    """``(16, n)`` uniform start around ``home`` (3, 1); rotors at hover speed."""
    X = np.empty((S.STATE_DIM, n))
    u = rng.uniform(-1.0, 1.0, size=(12, n))
    X[S.POSITION] = home + init.position_m * u[0:3]
    X[S.PHI] = init.attitude_rad * u[3]
    X[S.THETA] = init.attitude_rad * u[4]
    X[S.PSI] = init.yaw_rad * u[5]
    X[S.BODY_VELOCITY] = init.velocity_m_s * u[6:9]
    X[S.BODY_RATES] = init.body_rate_rad_s * u[9:12]
    X[S.ROTORS] = params.omega_hover_rad_s
    return X
