"""The one native vector env: every quadgym environment steps through :class:`QuadVectorEnv`.

It is a shell around the task core (:mod:`quadgym.tasks`): it keeps the RNG, validates
actions, runs autoreset, builds spaces and renders; the task's pure functions do the rest.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from quadgym.config import ConfigError
from quadgym.dynamics import QuadrotorParams
from quadgym.envs.render import check_display, render_modes
from quadgym.tasks import get_task
from quadgym.tasks.config import load_task_config, resolve_vehicle
from quadgym.tasks.state import TaskState
from quadgym.tasks.switch import check_switch

_AUTORESET = {m.value.lower(): m for m in AutoresetMode} | {
    "next_step": AutoresetMode.NEXT_STEP,
    "same_step": AutoresetMode.SAME_STEP,
    "disabled": AutoresetMode.DISABLED,
}
RESET_OPTIONS = ("reset_mask",)

__all__ = ["QuadVectorEnv", "load_task_config"]


def _check_arguments(num_envs, render_mode) -> None:
    """ValueError for a bad ``num_envs`` or ``render_mode`` (a missing display included)."""
    if not (isinstance(num_envs, (int, np.integer)) and num_envs >= 1):
        raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
    if render_mode not in (None, "rgb_array", "human"):
        raise ValueError(f"render_mode must be None, 'rgb_array' or 'human', got {render_mode!r}")
    if render_mode == "human":
        check_display()  # fail at construction, not at the first step


def _configure(task: str, config, vehicle, plant, overrides: dict):
    """``(task config, interface vehicle, simulated vehicle)`` of the constructor's arguments."""
    if isinstance(vehicle, (str, os.PathLike)):
        overrides = {**overrides, "vehicle": str(vehicle)}
    cfg = load_task_config(task, config, **overrides)
    if vehicle is None:
        params = QuadrotorParams.from_yaml(cfg.vehicle)
    else:
        params = resolve_vehicle(vehicle, cfg.vehicle)
    return cfg, params, params if plant is None else resolve_vehicle(plant, params, "plant")


def _autoreset_mode(value) -> AutoresetMode:
    if isinstance(value, AutoresetMode):
        return value
    mode = _AUTORESET.get(str(value).lower())
    if mode is None:
        raise ValueError(
            f"autoreset_mode must be one of next_step, same_step, disabled; got {value!r}"
        )
    return mode


def _step_limit(config_steps: int, max_episode_steps) -> int:
    """Steps per episode: the config's, or ``max_episode_steps`` if that is smaller."""
    if max_episode_steps is None:
        return config_steps
    if not (isinstance(max_episode_steps, (int, np.integer)) and max_episode_steps >= 1):
        raise ValueError(f"max_episode_steps must be an integer >= 1, got {max_episode_steps!r}")
    return min(config_steps, int(max_episode_steps))


class QuadVectorEnv(gym.vector.VectorEnv):
    """N quadrotors stepped at once (struct-of-arrays NumPy) on a registered task.

    See :class:`quadgym.envs.QuadEnv` for the task description (observation, action, reward,
    episode end). This class is the only stepping code; ``QuadEnv`` is it with ``num_envs=1``.

    Args:
        num_envs: number of environments N.
        task: a registered task name (``quadgym.tasks.task_names()``; selects its defaults).
        config: a TaskConfig, a mapping, or a YAML path/name; ``None`` = packaged default.
        render_mode: ``None``, ``"rgb_array"`` (frames of ``render_envs``) or ``"human"``
            (a live window of ``render_envs``, drawn by each ``render()`` call).
        autoreset_mode: ``"next_step"`` (Gymnasium's default), ``"same_step"`` (final
            observation in ``info["final_obs"]``) or ``"disabled"`` (reset with
            ``options={"reset_mask": mask}``).
        vehicle: the interface vehicle (action/observation scales and, by default, the
            physics): a vehicle name or YAML path (recorded as ``cfg.vehicle``), a dict of
            QuadrotorParams fields over the config's vehicle, or a QuadrotorParams.
        plant: the vehicle actually simulated, if it differs (robustness studies: the agent
            keeps the nominal interface); same forms, a dict applies to ``vehicle``.
            Randomization draws around it.
        max_episode_steps: optional step limit below the config's ``episode_s`` (what
            ``gym.make_vec(..., max_episode_steps=K)`` passes).
        render_envs: env indices ``render()`` draws (default ``[0]``; ``"all"`` for every env).
        **overrides: TaskConfig fields (sub-sections as dicts), e.g. ``wind={"enabled": True}``.
    """

    metadata = {
        "render_modes": ["rgb_array", "human"],
        "render_fps": 50,
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        num_envs: int = 1,
        task: str = "hover",
        config: Any = None,
        render_mode: str | None = None,
        autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
        vehicle: Any = None,
        plant: Any = None,
        max_episode_steps: int | None = None,
        render_envs: Sequence[int] | str = (0,),
        **overrides,
    ) -> None:
        _check_arguments(num_envs, render_mode)
        mode = _autoreset_mode(autoreset_mode)
        self.cfg, self.params, self.plant = _configure(task, config, vehicle, plant, overrides)
        self.num_envs = int(num_envs)
        self.render_mode = render_mode
        self.autoreset_mode = mode
        self.metadata = {
            **self.metadata,
            "autoreset_mode": mode,
            "render_fps": int(round(self.cfg.control_hz)),
        }
        self.metadata["render_modes"] = render_modes()  # "human" where a display exists
        self.task_core = get_task(self.cfg.task)(self.cfg, self.params, self.plant)
        rows = self.task_core.episode_rows(self.cfg)
        if self.num_envs % rows:  # a fleet: K rows (drones) per env group
            raise ConfigError(
                f"num_envs must be a multiple of fleet.num_drones = {rows} (one row per "
                f"drone), got {self.num_envs}"
            )
        self.dynamics = self.task_core.dynamics
        self.dt = self.cfg.dt
        self._max_episode_steps = max_episode_steps
        self.max_steps = _step_limit(self.cfg.max_steps, max_episode_steps)
        self.num_targets = self.task_core.num_targets
        self._set_spaces(self.task_core.layout)
        self.render_envs = render_envs
        self._state: TaskState | None = None  # None before reset
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        self._np_random, self._np_random_seed = seeding.np_random()
        self._renderer = None

    def _set_spaces(self, layout) -> None:
        """Observation layout and the single and batched spaces (actions in [-1, 1])."""
        self.observation_layout = layout
        self.observation_names = list(layout.names)
        self.single_observation_space = gym.spaces.Box(
            layout.low, layout.high, (layout.dim,), np.float32
        )
        self.single_action_space = gym.spaces.Box(-1.0, 1.0, (4,), np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)

    # ------------------------------------------------------------------ public state
    @property
    def task_state(self) -> TaskState:
        """The current :class:`~quadgym.tasks.state.TaskState` (immutable; replace it whole)."""
        if self._state is None:
            raise RuntimeError("call reset() first")
        return self._state

    @task_state.setter
    def task_state(self, value: TaskState) -> None:
        if not isinstance(value, TaskState) or value.num_envs != self.num_envs:
            raise TypeError(f"task_state must be a TaskState of {self.num_envs} envs")
        self._state = value

    @property
    def state(self) -> np.ndarray:
        """Copy of the simulator state, ``(N, 16)`` (docs/model.md order)."""
        return self.task_state.x.T.copy()

    @property
    def target(self) -> np.ndarray:
        """Current target of each env, ``(N, 3)`` NED metres."""
        s = self.task_state
        i = np.minimum(s.target_index, self.num_targets - 1)
        return s.targets[i, :, np.arange(self.num_envs)].copy()

    @property
    def disturbance(self) -> np.ndarray:
        """Body-frame disturbance d applied in the next step, ``(N, 6)``."""
        d = None if self._state is None else self._state.disturbance
        return np.zeros((self.num_envs, 6)) if d is None else d.T.copy()

    def rotor_command_to_action(self, omega_cmd) -> np.ndarray:
        """Rotor-speed commands ``(N, 4)`` rad/s -> the action that produces them (rotor mode),
        or the wrench action that maps back to them (wrench mode); clipped to [-1, 1]."""
        a = self.task_core.actions.action(np.asarray(omega_cmd, dtype=np.float64))
        return np.clip(a, -1.0, 1.0).astype(np.float32)

    def action_to_rotor_command(self, actions) -> np.ndarray:
        """Clipped actions ``(4, N)`` -> rotor-speed commands ``(4, N)`` rad/s."""
        return self.task_core.actions.command(np.asarray(actions, dtype=np.float64))

    def episode_time_s(self) -> np.ndarray:
        """Simulated time since each env's last reset, seconds ``(N,)``."""
        return self.task_state.steps * self.dt

    def set_task_config(self, config: Any = None, **overrides) -> None:
        """Switch this env to another config of its task in place (a curriculum stage).

        ``config`` and ``overrides`` as in the constructor (None = the current config). Running
        episodes go on: the reward, termination and per-step terms apply from the next step;
        starts, randomization draws and the mean wind from each env's next reset. The new
        config may change values, not the interface: the same task, control rate, action
        mode, vehicle, observation space and task state (which features are on, their sizes).

        Raises:
            ConfigError: a bad key or value. ValueError: the interface would change (names
                what differs).
        """
        cfg = load_task_config(self.cfg.task, self.cfg if config is None else config, **overrides)
        core = get_task(cfg.task)(cfg, self.params, self.plant)
        check_switch(self.task_core, core)  # before anything changes
        self.cfg, self.task_core, self.dynamics = cfg, core, core.dynamics
        self.max_steps = _step_limit(cfg.max_steps, self._max_episode_steps)

    # ------------------------------------------------------------------ reset
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Reset all envs (or those in ``options["reset_mask"]``); returns ``(obs, info)``."""
        if seed is not None:
            self._np_random, self._np_random_seed = seeding.np_random(seed)
        mask = self._reset_mask(options)
        if self._state is None and not mask.all():
            raise ValueError("the first reset() must reset every env (no reset_mask)")
        first = self._reset_envs(mask)
        self._autoreset[mask] = False
        if first is not None and len(first) == self.num_envs:  # every env starts anew
            return first, {}
        return self.task_core.observation(self._state), {}

    def _reset_mask(self, options) -> np.ndarray:
        if options is None:
            options = {}
        if not isinstance(options, Mapping):
            raise TypeError(f"options must be a dict or None, got {type(options).__name__}")
        unknown = sorted(set(options) - set(RESET_OPTIONS))
        if unknown:
            raise ValueError(f"unknown reset option(s) {unknown}; allowed: {list(RESET_OPTIONS)}")
        mask = options.get("reset_mask")
        if mask is None:
            return np.ones(self.num_envs, dtype=bool)
        mask = np.asarray(mask)
        if mask.shape != (self.num_envs,) or mask.dtype != bool:
            raise ValueError(
                f"options['reset_mask'] must be a bool array of shape ({self.num_envs},)"
            )
        return mask

    def _reset_envs(self, mask: np.ndarray) -> np.ndarray | None:
        """Start new episodes in ``mask``; returns their first observations ``(k, D)``."""
        idx = np.flatnonzero(mask)
        if idx.size == 0:
            return None
        fresh = self.task_core.initial(self._np_random, idx.size)
        if idx.size == self.num_envs:
            self._state = fresh
        else:
            self._state = self.task_core.reset_envs(self._state, idx, fresh)
        return self.task_core.observation(fresh)

    # ------------------------------------------------------------------ step
    def _check_actions(self, actions) -> np.ndarray:
        """``(N, 4)`` (or ``(4,)`` when N = 1) real, finite -> clipped float64 ``(4, N)``."""
        arr = np.asarray(actions)
        if arr.dtype.kind not in "biuf":
            raise ValueError(f"actions must be real numbers, got dtype {arr.dtype}")
        if arr.shape != (self.num_envs, 4):
            if arr.shape == (4,) and self.num_envs == 1:
                arr = arr[None]
            else:
                raise ValueError(
                    f"actions must have shape ({self.num_envs}, 4), got {np.shape(actions)}"
                )
        if self.num_envs == 1:  # four Python floats: NumPy's per-call cost is most of it here
            values = arr.reshape(4).tolist()
            if not all(map(math.isfinite, values)):
                raise ValueError("actions contain NaN or inf")
            clipped = [-1.0 if v < -1.0 else 1.0 if v > 1.0 else v for v in values]
            return np.array(clipped, dtype=np.float64).reshape(4, 1)
        a = arr.T.astype(np.float64)
        if not np.isfinite(a).all():
            raise ValueError("actions contain NaN or inf")
        return np.minimum(np.maximum(a, -1.0), 1.0)

    def step(self, actions):
        """Step all N envs with ``actions`` ``(N, 4)`` in [-1, 1] (out-of-range is clipped)."""
        if self._state is None:
            raise RuntimeError("call reset() before step()")
        core = self.task_core
        res = core.step(self._state, self._check_actions(actions), self._np_random)
        self._state, obs, rew, code = res
        terminated = code.astype(bool)  # code != FLYING (0), without a Python-int operand
        truncated = (self._state.steps >= self.max_steps) & ~terminated
        done = terminated | truncated
        mode = self.autoreset_mode
        # count_nonzero, not any(): the same answer without a ufunc reduction's call overhead
        restart = mode == AutoresetMode.NEXT_STEP and np.count_nonzero(self._autoreset) > 0
        if restart:
            # Envs that ended last step start their next episode now; this step's results of
            # theirs are dropped (reward 0, no flags), as Gymnasium's NEXT_STEP defines.
            prev = self._autoreset
            terminated[prev] = False
            truncated[prev] = False
            done &= ~prev
            rew[prev] = 0.0
        ended = np.count_nonzero(done) > 0
        infos = core.info(self._state, code, done) if ended else {}
        if mode == AutoresetMode.NEXT_STEP:
            if restart:
                obs[prev] = self._reset_envs(prev)
            self._autoreset = done
        elif mode == AutoresetMode.SAME_STEP and ended:
            obs, infos = self._same_step_reset(obs, infos, done)
        return obs, rew, terminated, truncated, infos

    def _same_step_reset(self, obs, infos, done):
        """SAME_STEP: the final observations move to ``infos``; ``obs`` starts anew."""
        final_obs = np.full(self.num_envs, None, dtype=object)
        for i in np.flatnonzero(done):
            final_obs[i] = obs[i].copy()
        obs[done] = self._reset_envs(done)
        return obs, {
            "final_obs": final_obs,
            "_final_obs": done.copy(),
            "final_info": infos,
            "_final_info": done.copy(),
        }

    # ------------------------------------------------------------------ render / misc
    @property
    def render_envs(self) -> list[int]:
        """Indices of the envs :meth:`render` draws (set a list, or ``"all"``)."""
        return self._render_envs

    @render_envs.setter
    def render_envs(self, value: Sequence[int] | str) -> None:
        if isinstance(value, str) and value == "all":
            value = range(self.num_envs)
        elif isinstance(value, (str, bytes)) or not isinstance(value, Sequence | range):
            raise ValueError(f"render_envs must be a list of env indices or 'all', got {value!r}")
        idx = list(value)
        bad = [i for i in idx if not isinstance(i, (int, np.integer)) or not 0 <= i < self.num_envs]
        if bad or not idx:
            raise ValueError(
                f"render_envs must be a non-empty list of indices in [0, {self.num_envs}), "
                f"got {list(value)!r}"
            )
        self._render_envs = [int(i) for i in idx]

    def render(self):
        """``rgb_array``: a tuple with one frame per env in ``render_envs``, else None;
        ``human``: draws them in the window (paced at ``metadata["render_fps"]``)."""
        if self.render_mode not in ("rgb_array", "human"):
            return None
        from quadgym.envs.render import render_frame, show_human

        if self.render_mode == "human":
            return show_human(self)
        if self._renderer is None:
            self._renderer = {}
        x, target = self.task_state.x, self.target
        return tuple(
            render_frame(x[:, i], target[i], self.params, self._renderer) for i in self._render_envs
        )

    def close(self, **kwargs) -> None:
        """Release the renderer's figure; close the human window."""
        from quadgym.envs.render import close_renderer

        close_renderer(self._renderer)
        self._renderer = None

    def __getstate__(self):
        state = self.__dict__.copy()
        state["_renderer"] = None
        return state
