"""The one native vector env: every quadgym environment steps through :class:`QuadVectorEnv`."""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from quadgym.config import deep_merge as _merge
from quadgym.config import from_dict, load_yaml, resolve_config_path, to_dict
from quadgym.dynamics import QuadrotorDynamics, QuadrotorParams, wrench_to_rotor_command
from quadgym.dynamics import state as S
from quadgym.dynamics.model import Coefficients
from quadgym.tasks import core, imu, wind
from quadgym.tasks.config import TaskConfig

_AUTORESET = {m.value.lower(): m for m in AutoresetMode} | {
    "next_step": AutoresetMode.NEXT_STEP, "same_step": AutoresetMode.SAME_STEP,
    "disabled": AutoresetMode.DISABLED,
}  # fmt: skip


def load_task_config(task: str = "hover", config: Any = None, **overrides) -> TaskConfig:
    """Resolve a TaskConfig: packaged YAML of ``task``, or ``config`` (path/dict/TaskConfig),
    with keyword ``overrides`` merged on top (nested dicts for sub-sections)."""
    if isinstance(config, TaskConfig):
        if not overrides:
            return config
        base = to_dict(config)
    elif config is None or isinstance(config, (str, os.PathLike)):
        base = load_yaml(resolve_config_path(task if config is None else config, "task"))
    elif isinstance(config, Mapping):
        base = dict(config)
    else:
        raise TypeError(f"config must be a TaskConfig, mapping or path, got {type(config)}")
    base.setdefault("task", task)
    return from_dict(TaskConfig, _merge(base, overrides))


class QuadVectorEnv(gym.vector.VectorEnv):
    """N quadrotors stepped at once (struct-of-arrays NumPy), hover or waypoint task.

    See :class:`quadgym.envs.QuadEnv` for the task description (observation, action, reward,
    episode end). This class is the only stepping code; ``QuadEnv`` is it with ``num_envs=1``.

    Args:
        num_envs: number of environments N.
        task: ``"hover"`` or ``"waypoint"`` (selects the packaged YAML config).
        config: a TaskConfig, a mapping, or a YAML path/name; ``None`` = packaged default.
        render_mode: ``None`` or ``"rgb_array"`` (frame of environment 0).
        autoreset_mode: ``"next_step"`` (Gymnasium's default), ``"same_step"`` (final
            observation in ``info["final_obs"]``) or ``"disabled"`` (reset with
            ``options={"reset_mask": mask}``).
        vehicle: a QuadrotorParams to use instead of the config's vehicle file; it defines the
            action/observation interface (hover command, scales) and, by default, the physics.
        plant: the vehicle actually simulated, if it differs from ``vehicle`` (robustness
            studies: the agent keeps the nominal interface); randomization draws around it.
        **overrides: TaskConfig fields (sub-sections as dicts), e.g. ``wind={"enabled": True}``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50,
                "autoreset_mode": AutoresetMode.NEXT_STEP}  # fmt: skip

    def __init__(
        self,
        num_envs: int = 1,
        task: str = "hover",
        config: Any = None,
        render_mode: str | None = None,
        autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
        vehicle: QuadrotorParams | None = None,
        plant: QuadrotorParams | None = None,
        **overrides,
    ) -> None:
        if not (isinstance(num_envs, (int, np.integer)) and num_envs >= 1):
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        mode = autoreset_mode
        if not isinstance(mode, AutoresetMode):
            mode = _AUTORESET.get(str(mode).lower())
            if mode is None:
                raise ValueError(
                    f"autoreset_mode must be one of next_step, same_step, disabled; "
                    f"got {autoreset_mode!r}"
                )
        self.cfg = load_task_config(task, config, **overrides)
        self.params = (
            vehicle if vehicle is not None else QuadrotorParams.from_yaml(self.cfg.vehicle)
        )
        self.num_envs = int(num_envs)
        self.render_mode = render_mode
        self.autoreset_mode = mode
        self.metadata = {**self.metadata, "autoreset_mode": mode,
                         "render_fps": int(round(self.cfg.control_hz))}  # fmt: skip
        self.plant = plant if plant is not None else self.params
        self.dynamics = QuadrotorDynamics(
            self.plant, self.cfg.dt, self.cfg.physics_substeps, self.cfg.integrator
        )
        self.dt = self.cfg.dt
        self.max_steps = self.cfg.max_steps
        self.num_targets = 1 if self.cfg.task == "hover" else self.cfg.waypoint.count

        p = self.params
        self._hover_cmd = p.omega_hover_cmd_rad_s
        self._cmd_scale = p.omega_cmd_max_rad_s - self._hover_cmd
        arm_kf_dw = p.k_f_N_s2 * (p.omega_max_rad_s**2 - p.omega_hover_rad_s**2)
        self._wrench_scale = np.array(
            [p.hover_thrust_N, p.arm_length_m * arm_kf_dw, p.arm_length_m * arm_kf_dw,
             2.0 * p.k_m_Nm_s2 * (p.omega_max_rad_s**2 - p.omega_hover_rad_s**2)]
        )  # fmt: skip

        self.observation_names = self._observation_names()
        obs_dim = len(self.observation_names)
        self._obs_high = self._observation_bounds().astype(np.float32)
        self._obs_low = -self._obs_high
        self._obs_buf = np.zeros((obs_dim, num_envs))
        self._rotor_obs_gain = 1.0 / (p.motor_gain * self._cmd_scale)
        self._rotor_obs_offset = self._hover_cmd / self._cmd_scale
        self.single_observation_space = gym.spaces.Box(
            self._obs_low, self._obs_high, (obs_dim,), np.float32
        )
        self.single_action_space = gym.spaces.Box(-1.0, 1.0, (4,), np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)

        n = self.num_envs
        self._X = np.zeros((S.STATE_DIM, n))
        self._X[S.ROTORS] = p.omega_hover_rad_s
        self._targets = np.zeros((self.num_targets, 3, n))
        self._targets[:] = np.asarray(self.cfg.target_position_m)[None, :, None]
        self._wp_index = np.zeros(n, dtype=np.int64)
        self._steps = np.zeros(n, dtype=np.int64)
        self._prev_action = np.zeros((4, n))
        self._air_mean = np.zeros((3, n))
        self._gust = np.zeros((3, n))
        self._imu_est = np.zeros((3, n))
        self._last_accel = np.zeros((3, n))
        self._last_gyro = np.zeros((3, n))
        self._disturbance: np.ndarray | None = None
        self._rand = {}  # per-env randomized parameter arrays (field -> (N,))
        self._coeffs = self.dynamics.coefficients
        self._autoreset = np.zeros(n, dtype=bool)
        self._needs_reset = True
        self._np_random, self._np_random_seed = seeding.np_random()
        self._renderer = None

    # ------------------------------------------------------------------ layout
    def _observation_names(self) -> list[str]:
        o = self.cfg.observation
        names = ["err_x", "err_y", "err_z", "vel_x", "vel_y", "vel_z"]
        if o.attitude == "rotation_matrix":
            names += [f"R{i}{j}" for i in range(3) for j in range(3)]
        elif o.attitude == "quaternion":
            names += ["q0", "q1", "q2", "q3"]
        else:
            names += ["sin_phi", "cos_phi", "sin_theta", "cos_theta", "sin_psi", "cos_psi"]
        names += ["p", "q", "r", "rotor1", "rotor2", "rotor3", "rotor4"]
        if o.imu:
            names += ["acc_x", "acc_y", "acc_z"]
        if o.previous_action:
            names += ["prev_a1", "prev_a2", "prev_a3", "prev_a4"]
        if o.next_target:
            names += ["next_x", "next_y", "next_z"]
        return names

    def _observation_bounds(self) -> np.ndarray:
        """Finite symmetric bounds per observation entry; observations are clipped to them."""
        high = []
        for name in self.observation_names:
            if name.startswith(("err_", "next_")):
                high.append(2.0 * self.cfg.termination.max_distance_m + 10.0)
            elif name.startswith(("R", "q", "sin_", "cos_", "prev_")) and name not in ("q",):
                high.append(1.0)
            elif name.startswith("rotor"):
                # Omega = 0 maps to -hover/scale; Omega_max maps to 1.
                high.append(max(1.0, self._hover_cmd / self._cmd_scale))
            else:  # velocities, rates, accelerations
                high.append(100.0)
        return np.array(high)

    # ------------------------------------------------------------------ public state
    @property
    def state(self) -> np.ndarray:
        """Copy of the simulator state, ``(N, 16)`` (MODEL.md order)."""
        return self._X.T.copy()

    @property
    def target(self) -> np.ndarray:
        """Current target of each env, ``(N, 3)`` NED metres."""
        return self._current_target().T.copy()

    @property
    def disturbance(self) -> np.ndarray:
        """Body-frame disturbance d applied in the last step, ``(N, 6)``."""
        if self._disturbance is None:
            return np.zeros((self.num_envs, 6))
        return self._disturbance.T.copy()

    def rotor_command_to_action(self, omega_cmd) -> np.ndarray:
        """Rotor-speed commands ``(N, 4)`` rad/s -> the action that produces them (rotor mode),
        or the wrench action that maps back to them (wrench mode); clipped to [-1, 1]."""
        cmd = np.asarray(omega_cmd, dtype=np.float64)
        if self.cfg.action_mode == "rotor":
            a = (cmd - self._hover_cmd) / self._cmd_scale
        else:
            from quadgym.dynamics import mix

            wrench = mix(cmd * self.params.motor_gain, self.params)
            wrench[:, 0] -= self.params.hover_thrust_N
            a = wrench / self._wrench_scale
        return np.clip(a, -1.0, 1.0).astype(np.float32)

    def action_to_rotor_command(self, actions) -> np.ndarray:
        """Clipped actions ``(4, N)`` -> rotor-speed commands ``(4, N)`` rad/s."""
        if self.cfg.action_mode == "rotor":
            return self._hover_cmd + self._cmd_scale * actions
        wrench = actions.T * self._wrench_scale
        wrench[:, 0] += self.params.hover_thrust_N
        return wrench_to_rotor_command(wrench, self.params).T

    # ------------------------------------------------------------------ reset
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Reset all envs (or those in ``options["reset_mask"]``); returns ``(obs, info)``."""
        if seed is not None:
            self._np_random, self._np_random_seed = seeding.np_random(seed)
        mask = None if options is None else options.get("reset_mask")
        if mask is None:
            mask = np.ones(self.num_envs, dtype=bool)
        else:
            mask = np.asarray(mask)
            if mask.shape != (self.num_envs,) or mask.dtype != bool:
                raise ValueError(
                    f"options['reset_mask'] must be a bool array of shape ({self.num_envs},)"
                )
        self._reset_envs(mask)
        self._autoreset[mask] = False
        self._needs_reset = False
        obs = self._observe(self._rot())
        return obs, {}

    def _reset_envs(self, mask: np.ndarray) -> None:
        idx = np.flatnonzero(mask)
        k = idx.size
        if k == 0:
            return
        rng, cfg, p = self._np_random, self.cfg, self.params
        targets = core.sample_waypoints(rng, k, cfg)
        home = np.asarray(cfg.target_position_m, dtype=np.float64)[:, None]
        self._targets[:, :, idx] = targets
        self._X[:, idx] = core.sample_initial_state(rng, k, home, cfg.init, p)
        self._wp_index[idx] = 0
        self._steps[idx] = 0
        self._prev_action[:, idx] = 0.0
        if cfg.wind.enabled:
            self._air_mean[:, idx] = wind.sample_mean_wind(rng, k, cfg.wind)
            self._gust[:, idx] = wind.sample_gust(rng, k, cfg.wind)
            # The first step of the episode feels this episode's wind, not the last one's.
            if self._disturbance is None:
                self._disturbance = np.zeros((6, self.num_envs))
            Xk = self._X[:, idx]
            rot = core.rotation_rows(Xk[S.PHI], Xk[S.THETA], Xk[S.PSI])
            self._disturbance[:, idx] = wind.wind_disturbance(
                self._air_mean[:, idx] + self._gust[:, idx], core.world_velocity(Xk, rot, p),
                rot, cfg.wind,
            )  # fmt: skip
        if cfg.randomization.enabled:
            self._randomize(idx, rng)
        if cfg.observation.imu:
            self._imu_est[:, idx] = self._X[S.EULER][:, idx]
            self._last_gyro[:, idx] = self._X[S.BODY_RATES][:, idx]
            self._last_accel[:, idx] = 0.0
            self._last_accel[2, idx] = p.gravity_m_s2

    def _randomize(self, idx: np.ndarray, rng: np.random.Generator) -> None:
        """Draw per-env mass, inertia, K_f, K_M, tau_m around nominal (TaskConfig.randomization)."""
        r, p, n = self.cfg.randomization, self.plant, self.num_envs
        groups = {
            "mass": ("mass_kg",),
            "inertia": ("ixx_kg_m2", "iyy_kg_m2", "izz_kg_m2"),
            "k_f": ("k_f_N_s2",),
            "k_m": ("k_m_Nm_s2",),
            "tau_motor": ("tau_motor_s",),
        }
        for group, fields in groups.items():
            frac = getattr(r, group)
            if frac == 0:
                continue
            scale = 1.0 + frac * rng.uniform(-1.0, 1.0, size=idx.size)
            for name in fields:
                arr = self._rand.setdefault(name, np.full(n, float(getattr(p, name))))
                arr[idx] = getattr(p, name) * scale
        coeffs = Coefficients.from_params(p, **self._rand)
        if n == 1:
            coeffs = Coefficients(*(float(np.asarray(v).reshape(-1)[0]) for v in coeffs))
        self._coeffs = coeffs

    # ------------------------------------------------------------------ step
    def step(self, actions):
        """Step all N envs with ``actions`` ``(N, 4)`` in [-1, 1] (out-of-range is clipped)."""
        if self._needs_reset:
            raise RuntimeError("call reset() before step()")
        a = np.asarray(actions, dtype=np.float64)
        if a.shape != (self.num_envs, 4):
            if a.shape == (4,) and self.num_envs == 1:
                a = a[None]
            else:
                raise ValueError(
                    f"actions must have shape ({self.num_envs}, 4), got {np.shape(actions)}"
                )
        # A finite sum proves all entries finite; only otherwise look element by element.
        if not math.isfinite(a.sum()) and not np.isfinite(a).all():
            raise ValueError("actions contain NaN or inf")
        a = np.minimum(np.maximum(a.T, -1.0), 1.0)
        cfg, n = self.cfg, self.num_envs

        cmd = self.action_to_rotor_command(a)
        d = self._disturbance
        if n == 1:
            try:
                x = self.dynamics.step_scalar(
                    self._X[:, 0].tolist(), cmd[:, 0].tolist(),
                    None if d is None else d[:, 0].tolist(), self._coeffs,
                )  # fmt: skip
            except (ValueError, OverflowError):  # math.sin(inf): redo it as the N > 1 path does
                with np.errstate(invalid="ignore", over="ignore"):
                    x = self.dynamics.step_soa(self._X, cmd, d, self._coeffs)[:, 0].tolist()
            self._X[:, 0] = x
            finite = math.isfinite(sum(x))  # Python floats: inf - inf is nan, no warning
        else:
            # A non-finite state is reported as termination reason "nonfinite", not as warnings.
            with np.errstate(invalid="ignore", over="ignore"):
                self._X = self.dynamics.step_soa(self._X, cmd, d, self._coeffs)
                finite = math.isfinite(self._X.sum())
        self._steps += 1
        X = self._X
        nonfinite = None
        if not finite:
            nonfinite = ~np.isfinite(X).all(axis=0)
            X[:, nonfinite] = np.nan_to_num(X[:, nonfinite], nan=0.0, posinf=0.0, neginf=0.0)

        rot = self._rot()
        vel = core.world_velocity(X, rot, self.params)
        if cfg.wind.enabled:
            self._gust = wind.advance_gust(self._gust, self._np_random, self.dt, cfg.wind)
            d = wind.wind_disturbance(self._air_mean + self._gust, vel, rot, cfg.wind)
            self._disturbance = d
        if cfg.observation.imu:
            self._update_imu(d)

        err = X[S.POSITION] - self._current_target()
        dist = core.norm3(err)
        reached = None
        if cfg.task == "waypoint":
            reached = dist < cfg.waypoint.radius_m
            if reached.any():
                self._wp_index += reached
                err = X[S.POSITION] - self._current_target()
            else:
                reached = None
        code = core.termination_code(X, dist, rot[8], cfg.termination)
        if nonfinite is not None:
            code = np.zeros(n, dtype=np.int64) if code is None else code
            code[nonfinite] = core.NONFINITE
        crashed = None if code is None else code != core.FLYING
        truncated = self._steps >= self.max_steps
        terminated = np.zeros(n, dtype=bool) if crashed is None else crashed.copy()
        if reached is not None:
            completed = self._wp_index >= self.num_targets
            if crashed is not None:
                completed &= ~crashed
            if completed.any():
                code = np.zeros(n, dtype=np.int64) if code is None else code
                code[completed] = core.COMPLETED
                terminated |= completed
        truncated &= ~terminated

        rates = X[S.BODY_RATES]
        rew = core.reward(dist, core.norm3(vel), rot[8], core.wrap_angle(X[S.PSI]),
                          core.norm3(rates), a, self._prev_action, crashed, reached,
                          cfg.reward)  # fmt: skip
        self._prev_action = a
        obs = self._observe(rot, vel, err)

        infos: dict[str, Any] = {}
        done = terminated | truncated
        if done.any():
            infos = self._end_info(code, done, terminated, dist)
        mode = self.autoreset_mode
        if mode == AutoresetMode.NEXT_STEP:
            prev = self._autoreset
            if prev.any():
                self._reset_envs(prev)
                obs[prev] = self._observe(self._rot())[prev]
                rew[prev] = 0.0
                terminated[prev] = False
                truncated[prev] = False
                done &= ~prev
                infos = self._end_info(code, done, terminated, dist) if done.any() else {}
            self._autoreset = done
        elif mode == AutoresetMode.SAME_STEP and done.any():
            final_obs = np.full(n, None, dtype=object)
            for i in np.flatnonzero(done):
                final_obs[i] = obs[i].copy()
            self._reset_envs(done)
            obs[done] = self._observe(self._rot())[done]
            infos = {"final_obs": final_obs, "_final_obs": done.copy(),
                     "final_info": infos, "_final_info": done.copy()}  # fmt: skip
        return obs, rew, terminated, truncated, infos

    def _end_info(self, code, done, terminated, dist) -> dict[str, Any]:
        """Info entries of the envs whose episode ended (Gymnasium's ``_key`` mask layout)."""
        cfg = self.cfg
        if cfg.task == "waypoint":
            success = terminated & (code == core.COMPLETED) if code is not None else terminated
        else:
            success = ~terminated & (dist < cfg.termination.success_radius_m)
        reason = np.full(self.num_envs, "", dtype=object)
        for i in np.flatnonzero(done):
            reason[i] = core.REASONS[code[i]] if code is not None and code[i] else "time_limit"
        return {
            "reason": reason, "_reason": done.copy(),
            "is_success": success & done, "_is_success": done.copy(),
            "final_distance_m": np.where(done, dist, 0.0), "_final_distance_m": done.copy(),
        }  # fmt: skip

    def _current_target(self) -> np.ndarray:
        """Current target of each env, ``(3, N)``."""
        if self.num_targets == 1:
            return self._targets[0]
        idx = np.minimum(self._wp_index, self.num_targets - 1)
        return self._targets[idx, :, np.arange(self.num_envs)].T

    def _rot(self) -> tuple:
        return core.rotation_rows(self._X[S.PHI], self._X[S.THETA], self._X[S.PSI])

    def _update_imu(self, d) -> None:
        o, rng = self.cfg.observation, self._np_random
        n = self.num_envs
        gyro = self._X[S.BODY_RATES] + o.gyro_noise_std_rad_s * rng.standard_normal((3, n))
        acc = imu.accelerometer(self._X, d, self._coeffs)
        acc = acc + o.accel_noise_std_m_s2 * rng.standard_normal((3, n))
        self._imu_est = imu.complementary_update(self._imu_est, gyro, acc, self.dt,
                                                 o.complementary_alpha)  # fmt: skip
        self._last_gyro, self._last_accel = gyro, acc

    def _observe(self, rot: tuple, vel=None, err=None) -> np.ndarray:
        """Observation ``(N, D)`` float32 of the current state (layout: observation_names),
        clipped to the observation space bounds."""
        X, o = self._X, self.cfg.observation
        buf = self._obs_buf
        if vel is None:
            vel = core.world_velocity(X, rot, self.params)
        if err is None:
            err = X[S.POSITION] - self._current_target()
        buf[0:3] = err
        buf[3:6] = vel
        i = 6
        if o.imu:
            euler, rates = self._imu_est, self._last_gyro
            if o.attitude == "rotation_matrix":
                rot = core.rotation_rows(*euler)
        else:
            euler, rates = X[S.EULER], X[S.BODY_RATES]
        if o.attitude == "rotation_matrix":
            for k in range(9):
                buf[i + k] = rot[k]
            i += 9
        elif o.attitude == "quaternion":
            buf[i : i + 4] = core.quaternion_from_euler(*euler)
            i += 4
        else:
            for k in range(3):
                buf[i + 2 * k] = np.sin(euler[k])
                buf[i + 2 * k + 1] = np.cos(euler[k])
            i += 6
        buf[i : i + 3] = rates
        buf[i + 3 : i + 7] = (X[S.ROTORS] * self._rotor_obs_gain) - self._rotor_obs_offset
        i += 7
        if o.imu:
            buf[i : i + 3] = self._last_accel
            i += 3
        if o.previous_action:
            buf[i : i + 4] = self._prev_action
            i += 4
        if o.next_target:
            rows = np.arange(self.num_envs)
            nxt = self._targets[np.minimum(self._wp_index + 1, self.num_targets - 1), :, rows].T
            buf[i : i + 3] = nxt - self._current_target()
        obs = buf.T.astype(np.float32)
        np.minimum(obs, self._obs_high, out=obs)
        np.maximum(obs, self._obs_low, out=obs)
        return obs

    # ------------------------------------------------------------------ render / misc
    def render(self):
        """``rgb_array``: a tuple with one frame (environment 0), else None."""
        if self.render_mode != "rgb_array":
            return None
        from quadgym.envs.render import render_frame

        if self._renderer is None:
            self._renderer = {}
        return (render_frame(self._X[:, 0], self.target[0], self.params, self._renderer),)

    def close(self, **kwargs) -> None:
        """Release the renderer's figure."""
        if self._renderer:
            fig = self._renderer.get("fig")
            if fig is not None:
                import matplotlib.pyplot as plt

                plt.close(fig)
        self._renderer = None

    def __getstate__(self):
        state = self.__dict__.copy()
        state["_renderer"] = None
        return state

    def episode_time_s(self) -> np.ndarray:
        """Simulated time since each env's last reset, seconds ``(N,)``."""
        return self._steps * self.dt
