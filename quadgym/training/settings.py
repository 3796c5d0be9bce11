"""The train config schema: ``env`` (the task), ``ppo`` (SB3 PPO keywords), ``train`` (the rest).

A train config (``configs/hover_ppo.yaml``) has three sections:

* ``env``: :class:`~quadgym.tasks.config.TaskConfig` fields, resolved by the one task-config
  resolver :func:`quadgym.envs.load_task_config` (merged onto the packaged YAML of ``env.task``);
* ``ppo``: Stable-Baselines3 ``PPO`` keyword arguments under SB3's own names
  (:class:`PPOConfig`, with ``policy_kwargs`` as
  :class:`~quadgym.training.policy.PolicyKwargsConfig`);
* ``train``: everything around the algorithm (:class:`TrainSettings`);
* ``curriculum`` (optional): easier stages trained before the task proper
  (:class:`CurriculumStage`; README "Curricula").

Unknown keys and bad values (including inf/NaN) raise :class:`~quadgym.config.ConfigError`
naming the dotted key, before anything is created on disk.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

from quadgym.config import (
    ConfigError,
    check,
    check_number,
    deep_merge,
    from_dict,
    load_yaml,
    parse_overrides,
    resolve_config_path,
)
from quadgym.dynamics import QuadrotorParams
from quadgym.tasks.config import (
    TaskConfig,
    check_episode_steps,
    for_evaluation,
    resolve_vehicle_section,
)
from quadgym.training import curriculum
from quadgym.training.curriculum import CurriculumStage
from quadgym.training.policy import PolicyKwargsConfig

DEFAULT_CONFIG = "hover_ppo"
_LINEAR = re.compile(r"^lin_([0-9.eE+-]+)$")


def _schedule_start(value: float | str, key: str) -> float:
    """Initial value of a constant (number) or linear (``"lin_<start>"``) schedule."""
    if isinstance(value, str):
        m = _LINEAR.match(value)
        try:
            start = float(m.group(1)) if m else math.nan
        except ValueError:
            start = math.nan
        check(
            m is not None and math.isfinite(start),
            key,
            "a number or 'lin_<start>' (linear decay to 0)",
            value,
        )
        return start
    return float(value)


def make_schedule(value: float | str):
    """A number -> itself; ``"lin_<start>"`` -> SB3 linear schedule from start to 0."""
    if isinstance(value, str):
        from stable_baselines3.common.utils import LinearSchedule

        return LinearSchedule(_schedule_start(value, "schedule"), 0.0, 1.0)
    return float(value)


# ---------------------------------------------------------------------------------- config
@dataclass(frozen=True)
class PPOConfig:
    """Keyword arguments of SB3 ``PPO`` (same names and meaning).

    ``learning_rate`` and ``clip_range`` are numbers or ``"lin_<start>"`` (linear decay to 0
    over ``train.total_timesteps``). ``n_steps`` is per environment: a rollout holds
    ``n_steps * train.num_envs`` transitions, which ``batch_size`` must divide.
    """

    policy: Literal["MlpPolicy"] = "MlpPolicy"
    learning_rate: float | str = 3e-4
    n_steps: int = 2048
    batch_size: int = 64
    n_epochs: int = 10
    gamma: float = 0.99
    gae_lambda: float = 0.95
    clip_range: float | str = 0.2
    clip_range_vf: float | None = None
    normalize_advantage: bool = True
    ent_coef: float = 0.0
    vf_coef: float = 0.5
    max_grad_norm: float = 0.5
    use_sde: bool = False
    sde_sample_freq: int = -1
    target_kl: float | None = None
    stats_window_size: int = 100
    policy_kwargs: PolicyKwargsConfig = field(default_factory=PolicyKwargsConfig)

    def __post_init__(self) -> None:
        lr = _schedule_start(self.learning_rate, "ppo.learning_rate")
        check(math.isfinite(lr) and lr > 0, "ppo.learning_rate", "> 0", self.learning_rate)
        clip = _schedule_start(self.clip_range, "ppo.clip_range")
        check(math.isfinite(clip) and clip > 0, "ppo.clip_range", "> 0", self.clip_range)
        check(self.n_steps >= 1, "ppo.n_steps", "an integer >= 1", self.n_steps)
        check(self.batch_size >= 2, "ppo.batch_size", "an integer >= 2", self.batch_size)
        check(self.n_epochs >= 1, "ppo.n_epochs", "an integer >= 1", self.n_epochs)
        check(0 < self.gamma <= 1, "ppo.gamma", "in (0, 1]", self.gamma)
        check(0 <= self.gae_lambda <= 1, "ppo.gae_lambda", "in [0, 1]", self.gae_lambda)
        if self.clip_range_vf is not None:
            check(self.clip_range_vf > 0, "ppo.clip_range_vf", "> 0 or null", self.clip_range_vf)
        for key in ("ent_coef", "vf_coef"):
            check_number(f"ppo.{key}", getattr(self, key), ge=0)
        check(self.max_grad_norm > 0, "ppo.max_grad_norm", "> 0", self.max_grad_norm)
        if self.target_kl is not None:
            check(self.target_kl > 0, "ppo.target_kl", "> 0 or null", self.target_kl)
        check(self.sde_sample_freq >= -1, "ppo.sde_sample_freq", ">= -1", self.sde_sample_freq)
        check(self.stats_window_size >= 1, "ppo.stats_window_size", ">= 1", self.stats_window_size)

    def to_sb3(self) -> dict[str, Any]:
        """Keyword arguments for ``stable_baselines3.PPO`` (minus env and logging)."""
        kwargs = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        kwargs["learning_rate"] = make_schedule(self.learning_rate)
        kwargs["clip_range"] = make_schedule(self.clip_range)
        kwargs["policy_kwargs"] = self.policy_kwargs.to_sb3()
        return kwargs


@dataclass(frozen=True)
class TrainSettings:
    """Everything around the algorithm. Frequencies are in environment steps (all envs)."""

    num_envs: int = 64
    total_timesteps: int = 1_000_000
    seed: int = 0
    normalize_obs: bool = True
    normalize_reward: bool = True
    clip_obs: float = 10.0
    clip_reward: float = 10.0
    eval_freq: int = 100_000
    eval_episodes: int = 100
    eval_seed: int | None = None  # None: seed + 1000
    checkpoint_freq: int = 500_000
    torch_threads: int = 1
    update_threads: int | None = None  # torch threads of the gradient updates; None: the same
    device: Literal["cpu", "cuda", "auto"] = "cpu"
    run_root: str = "runs"
    progress_bar: bool = True
    tensorboard: bool = True
    verbose: int = 0
    init_from: str | None = None  # a run dir or .zip whose policy starts this run (warmstart.py)
    # true: each rollout collected in a second process, one update behind, while the previous
    # one trains (quadgym/training/rollouts.py); uses a second core
    async_collection: bool = False

    def __post_init__(self) -> None:
        check(self.num_envs >= 1, "train.num_envs", "an integer >= 1", self.num_envs)
        check(
            self.total_timesteps >= 1,
            "train.total_timesteps",
            "an integer >= 1",
            self.total_timesteps,
        )
        check(self.seed >= 0, "train.seed", "an integer >= 0", self.seed)
        check(self.clip_obs > 0, "train.clip_obs", "> 0", self.clip_obs)
        check(self.clip_reward > 0, "train.clip_reward", "> 0", self.clip_reward)
        check(self.eval_freq >= 0, "train.eval_freq", "an integer >= 0 (0 = off)", self.eval_freq)
        check(self.eval_episodes >= 1, "train.eval_episodes", "an integer >= 1", self.eval_episodes)
        if self.eval_seed is not None:
            check(self.eval_seed >= 0, "train.eval_seed", "an integer >= 0 or null", self.eval_seed)
        check(
            self.checkpoint_freq >= 0,
            "train.checkpoint_freq",
            "an integer >= 0 (0 = off)",
            self.checkpoint_freq,
        )
        check(self.torch_threads >= 1, "train.torch_threads", "an integer >= 1", self.torch_threads)
        if self.update_threads is not None:
            check(
                self.update_threads >= 1,
                "train.update_threads",
                "an integer >= 1 or null (= train.torch_threads)",
                self.update_threads,
            )
        check(bool(self.run_root), "train.run_root", "a non-empty path", self.run_root)
        if self.init_from is not None:
            check(
                bool(self.init_from),
                "train.init_from",
                "a run directory, a .zip or null",
                self.init_from,
            )

    @property
    def resolved_eval_seed(self) -> int:
        """Seed of the evaluation env (differs from the training env's)."""
        return self.seed + 1000 if self.eval_seed is None else self.eval_seed


@dataclass(frozen=True)
class TrainConfig:
    """A whole training run: ``env`` (the task), ``ppo`` (the algorithm), ``train`` (the rest),
    ``curriculum`` (stages of the training env before ``env``, in increasing
    ``until_timesteps``), ``vehicle`` (the QuadrotorParams flown, by value: ``env.vehicle``
    only names where it was read from)."""

    env: TaskConfig = field(default_factory=TaskConfig)
    ppo: PPOConfig = field(default_factory=PPOConfig)
    train: TrainSettings = field(default_factory=TrainSettings)
    curriculum: tuple[CurriculumStage, ...] = ()
    vehicle: QuadrotorParams = field(default_factory=QuadrotorParams)

    def stage_at(self, timesteps: int) -> int:
        """Index of the curriculum stage in force at ``timesteps`` (``len(curriculum)``: env)."""
        return curriculum.stage_at(self.curriculum, timesteps)

    def env_at(self, timesteps: int) -> TaskConfig:
        """The training env's task config at ``timesteps`` total steps."""
        return curriculum.env_at(self.env, self.curriculum, timesteps)

    @property
    def eval_env(self) -> TaskConfig:
        """The task config the periodic and final evaluations fly: ``env`` with its
        training-only options at their defaults (:func:`~quadgym.tasks.config.for_evaluation`)."""
        return for_evaluation(self.env)

    def __post_init__(self) -> None:
        rollout = self.ppo.n_steps * self.train.num_envs
        check(
            rollout % self.ppo.batch_size == 0,
            "ppo.batch_size",
            f"a divisor of ppo.n_steps * train.num_envs = {self.ppo.n_steps} * "
            f"{self.train.num_envs} = {rollout}",
            self.ppo.batch_size,
        )
        check(
            not (self.train.async_collection and self.curriculum),
            "train.async_collection",
            "false with a curriculum (the collector's envs keep the first stage's task)",
            self.train.async_collection,
        )


def env_error(exc: ConfigError) -> ConfigError:
    """A task-config error with its key put under ``env.`` (``reward.x`` -> ``env.reward.x``)."""
    return exc.under("env")


def resolve_env(section: Any) -> TaskConfig:
    """``env`` section -> TaskConfig via :func:`quadgym.envs.load_task_config`."""
    from quadgym.envs import load_task_config

    if section is None:
        section = {}
    if not isinstance(section, Mapping):
        raise ConfigError(f"env: expected a mapping of TaskConfig fields, got {section!r}")
    fields = dict(section)
    task = fields.pop("task", "hover")
    check(isinstance(task, str) and bool(task), "env.task", "a task name", task)
    try:
        cfg = load_task_config(task, None, **fields)
    except ConfigError as exc:
        raise env_error(exc) from None
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"env: {exc}") from None
    try:
        check_episode_steps(cfg)
    except ConfigError as exc:
        raise env_error(exc) from None
    return cfg


def build_train_config(data: Mapping[str, Any]) -> TrainConfig:
    """Mapping with ``env``/``ppo``/``train`` sections -> validated TrainConfig."""
    if not isinstance(data, Mapping):
        raise ConfigError(f"train config: top level must be a mapping, got {data!r}")
    known = {f.name for f in dataclasses.fields(TrainConfig)}
    for key in data:
        if key not in known:
            raise ConfigError(f"unknown config key {key!r}; allowed keys: {sorted(known)}")
    for key in ("ppo", "train"):
        if data.get(key) is not None and not isinstance(data[key], Mapping):
            raise ConfigError(f"{key}: expected a mapping, got {data[key]!r}")
    env = resolve_env(data.get("env"))
    cfg = TrainConfig(
        env=env,
        ppo=from_dict(PPOConfig, data.get("ppo") or {}, prefix="ppo"),
        train=from_dict(TrainSettings, data.get("train") or {}, prefix="train"),
        curriculum=curriculum.parse_stages(data.get("curriculum")),
        vehicle=resolve_vehicle_section(data.get("vehicle"), env),
    )
    curriculum.check_stages(cfg.env, cfg.curriculum, cfg.vehicle)
    return cfg


def load_train_config(
    config: str | os.PathLike | Mapping[str, Any] | None = None,
    overrides: Iterable[str] | Mapping[str, Any] = (),
) -> TrainConfig:
    """Load a train config (path, packaged name such as ``"hover_ppo"``, or mapping) and apply
    overrides (``["ppo.n_steps=64", ...]`` or a nested mapping); raises ConfigError.

    A path (separator or ``.yaml`` suffix) must exist; only a bare name is a packaged config.
    """
    if config is None:
        config = DEFAULT_CONFIG
    data = dict(config) if isinstance(config, Mapping) else load_yaml(resolve_config_path(config))
    if not isinstance(overrides, Mapping):
        overrides = parse_overrides(overrides)
    return build_train_config(deep_merge(data, overrides))


__all__ = [
    "DEFAULT_CONFIG",
    "CurriculumStage",
    "PPOConfig",
    "PolicyKwargsConfig",
    "TrainConfig",
    "TrainSettings",
    "build_train_config",
    "load_train_config",
    "make_schedule",
    "resolve_env",
]
