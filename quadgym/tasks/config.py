"""Task configuration: frozen dataclasses whose field names are the YAML keys.

:class:`TaskConfig` holds what every task shares (vehicle, rates, reward, termination,
observation, and the feature layers' sections: wind, randomization, latency, ...). A task
with a section of its own subclasses it in its module (``WaypointTaskConfig`` adds
``waypoint``, ``TrackTaskConfig`` adds ``track``) and names the subclass as its
``config_class``; :func:`load_task_config` builds the right one. Packaged defaults, where a
task has them, live in ``configs/task/<task>.yaml``.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal

from quadgym.config import (
    CONFIG_DIR,
    ConfigError,
    check,
    deep_merge,
    from_dict,
    load_yaml,
    nested,
    resolve_config_path,
    to_dict,
)
from quadgym.disturbances.wind import WindConfig
from quadgym.dynamics.attitude_control import AttitudeControlGains, VelocityControlGains
from quadgym.dynamics.params import QuadrotorParams
from quadgym.dynamics.rate_control import RateControlGains
from quadgym.tasks import registry
from quadgym.tasks.sections import (
    MAX_LATENCY_STEPS,
    AsymmetryConfig,
    InitConfig,
    LatencyConfig,
    ObservationConfig,
    RandomizationConfig,
    RewardConfig,
    TerminationConfig,
    nonneg,
    randomizes,
)


@dataclass(frozen=True)
class TaskConfig:
    """Everything that defines a quadgym task (``task`` names one in the task registry).

    Build it with :func:`load_task_config`, which picks the task's own ``config_class``.
    """

    task: str = "hover"
    vehicle: str = "iron_drone"
    # None: the vehicle preset's own default (its control_hz / physics_substeps), filled in by
    # load_task_config, so a Crazyflie flies at 100 Hz unless the config says otherwise.
    control_hz: float | None = None
    physics_substeps: int | None = None
    integrator: Literal["rk4", "euler"] = "rk4"
    episode_s: float = 10.0
    target_position_m: tuple[float, float, float] = (0.0, 0.0, -2.0)
    action_mode: Literal["rotor", "wrench", "ctbr", "attitude", "velocity"] = "rotor"
    init: InitConfig = field(default_factory=InitConfig)
    reward: RewardConfig = field(default_factory=RewardConfig)
    termination: TerminationConfig = field(default_factory=TerminationConfig)
    observation: ObservationConfig = field(default_factory=ObservationConfig)
    wind: WindConfig = field(default_factory=WindConfig)
    randomization: RandomizationConfig = field(default_factory=RandomizationConfig)
    rate_control: RateControlGains = field(default_factory=RateControlGains)  # loop modes
    attitude_control: AttitudeControlGains = field(default_factory=AttitudeControlGains)
    velocity_control: VelocityControlGains = field(default_factory=VelocityControlGains)
    latency: LatencyConfig = field(default_factory=LatencyConfig)
    asymmetry: AsymmetryConfig = field(default_factory=AsymmetryConfig)
    # dotted keys of the options that shape training episodes only; an evaluation flies
    # them at their defaults (for_evaluation); a task's config class names its own
    training_only: ClassVar[tuple[str, ...]] = ()

    def __post_init__(self) -> None:
        own = registry.get_task(self.task).config_class  # names the registered tasks if unknown
        if not isinstance(self, own):
            raise ConfigError(
                f"task {self.task!r} has its own config section: build it with "
                f"load_task_config({self.task!r}, ...) or {own.__name__}"
            )
        hz, substeps = self.control_hz, self.physics_substeps
        check(hz is None or hz > 0, "control_hz", "> 0", hz)
        check(
            substeps is None or (isinstance(substeps, int) and substeps >= 1),
            "physics_substeps",
            "an integer >= 1",
            substeps,
        )
        check(self.integrator in ("rk4", "euler"), "integrator", "rk4 or euler", self.integrator)
        check(self.episode_s > 0, "episode_s", "> 0", self.episode_s)
        check(
            self.action_mode in ("rotor", "wrench", "ctbr", "attitude", "velocity"),
            "action_mode",
            "rotor, wrench, ctbr, attitude or velocity",
            self.action_mode,
        )
        check(
            self.target_position_m[2] < self.termination.ground_z_m,
            "target_position_m",
            "above the ground (z < termination.ground_z_m, NED)",
            self.target_position_m,
        )

    @property
    def dt(self) -> float:
        """Control period in seconds."""
        return 1.0 / self.control_hz

    @property
    def max_steps(self) -> int:
        """Control steps per episode (time limit -> truncation)."""
        return max(1, round(self.episode_s * self.control_hz))


def _section(cfg: TaskConfig, dotted: str) -> tuple[Any, str]:
    """The config section holding a dotted key and the key's last name."""
    *path, name = dotted.split(".")
    for part in path:
        cfg = getattr(cfg, part)
    return cfg, name


def training_only_changes(cfg: TaskConfig) -> dict[str, tuple[Any, Any]]:
    """The ``training_only`` options of ``cfg`` not at their defaults: ``{dotted key:
    (value, default)}`` (``{"race.random_start": (0.5, 0.0)}``)."""
    out: dict[str, tuple[Any, Any]] = {}
    for key in type(cfg).training_only:
        section, name = _section(cfg, key)
        default = {f.name: f.default for f in dataclasses.fields(section)}[name]
        if getattr(section, name) != default:
            out[key] = (getattr(section, name), default)
    return out


def for_evaluation(cfg: TaskConfig) -> TaskConfig:
    """``cfg`` with its training-only options at their defaults (the env an evaluation flies,
    during training and in ``quadgym-evaluate``)."""

    def put(obj, update: Mapping[str, Any]):
        changes = {
            k: put(getattr(obj, k), v) if isinstance(v, Mapping) else v for k, v in update.items()
        }
        return dataclasses.replace(obj, **changes)

    update = {k: default for k, (_, default) in training_only_changes(cfg).items()}
    return put(cfg, nested(update)) if update else cfg


def load_task_config(task: str = "hover", config: Any = None, **overrides) -> TaskConfig:
    """The one task-config resolver.

    Args:
        task: registered task name; its packaged ``configs/task/<task>.yaml`` (if it has one)
            is the base when ``config`` is None, else the task's defaults.
        config: a TaskConfig, a mapping of TaskConfig fields, or a YAML name/path (a path must
            exist; a bare name is a packaged config).
        **overrides: TaskConfig fields merged on top (nested dicts for sub-sections).

    Returns:
        An instance of the task's ``config_class`` (TaskConfig or the task's subclass).

    Raises:
        ConfigError: unknown task (naming the registered ones), key or value.
    """
    if isinstance(config, TaskConfig):
        if not overrides:
            return with_vehicle_rates(config)
        base = to_dict(config)
    elif config is None:
        registry.get_task(task)
        base = packaged_defaults(task)
    elif isinstance(config, (str, os.PathLike)):
        base = load_yaml(resolve_config_path(config, "task"))
    elif isinstance(config, Mapping):
        base = dict(config)
    else:
        raise TypeError(f"config must be a TaskConfig, mapping or path, got {type(config)}")
    base.setdefault("task", task)
    merged = deep_merge(base, overrides)
    name = merged.get("task", task)
    return with_vehicle_rates(from_dict(registry.get_task(name).config_class, merged))


def with_vehicle_rates(cfg: TaskConfig) -> TaskConfig:
    """``cfg`` with an unset ``control_hz`` / ``physics_substeps`` taken from its vehicle."""
    if cfg.control_hz is not None and cfg.physics_substeps is not None:
        return cfg
    try:
        params = QuadrotorParams.from_yaml(cfg.vehicle)
    except ConfigError as exc:
        message = str(exc)
        raise ConfigError(
            message if message.startswith("vehicle") else f"vehicle: {message}", "vehicle"
        ) from None
    return dataclasses.replace(
        cfg,
        control_hz=params.control_hz if cfg.control_hz is None else cfg.control_hz,
        physics_substeps=(
            params.physics_substeps if cfg.physics_substeps is None else cfg.physics_substeps
        ),
    )


def packaged_defaults(task: str) -> dict:
    """``configs/task/<task>.yaml`` as a dict, or {} where the task ships none."""
    path = CONFIG_DIR / "task" / f"{task}.yaml"
    return load_yaml(path) if path.is_file() else {}


def resolve_vehicle(value: Any, base: QuadrotorParams | str, key: str = "vehicle"):
    """A QuadrotorParams from a QuadrotorParams, a vehicle name or YAML path, or a dict of
    QuadrotorParams fields (applied on top of ``base``: a QuadrotorParams or vehicle name)."""
    if isinstance(value, QuadrotorParams):
        return value
    if isinstance(value, (str, os.PathLike)):
        return QuadrotorParams.from_yaml(value)
    if isinstance(value, Mapping):
        if isinstance(base, QuadrotorParams):
            fields = to_dict(base)
        else:
            fields = load_yaml(resolve_config_path(base, "vehicle"))
        return from_dict(QuadrotorParams, deep_merge(fields, dict(value)), prefix=key)
    raise ConfigError(
        f"{key} must be a vehicle name, a YAML path, a dict of QuadrotorParams fields or a "
        f"QuadrotorParams, got {type(value).__name__}"
    )


def resolve_vehicle_section(section: Any, env: TaskConfig) -> QuadrotorParams:
    """The vehicle of a train config or run by value: a complete ``vehicle`` section (as a
    run's config.yaml stores it) as it is, else its fields (``--set vehicle.mass_kg=2``) over
    the file named by ``env.vehicle``, which is read now, once; ``env.vehicle`` stays as
    provenance."""
    if section is None:
        section = {}
    if not isinstance(section, Mapping):
        raise ConfigError(
            f"vehicle: expected a mapping of QuadrotorParams fields, got {section!r}", "vehicle"
        )
    if {f.name for f in dataclasses.fields(QuadrotorParams)} <= set(section):
        return from_dict(QuadrotorParams, section, prefix="vehicle")
    try:
        base = QuadrotorParams.from_yaml(env.vehicle)
    except (ValueError, OSError) as exc:
        raise ConfigError(f"env.vehicle: {exc}", "env.vehicle") from None
    return resolve_vehicle(section, base)


MAX_EPISODE_STEPS = 10_000_000  # control steps; an episode's arrays are allocated per step


def check_episode_steps(cfg: TaskConfig) -> None:
    """The episode must be a finite, allocatable number of control steps."""
    steps = cfg.episode_s * cfg.control_hz
    check(
        math.isfinite(steps) and 1 <= steps <= MAX_EPISODE_STEPS,
        "episode_s",
        f"between 1 and {MAX_EPISODE_STEPS} control steps long (episode_s x control_hz = "
        f"{cfg.episode_s:g} x {cfg.control_hz:g})",
        cfg.episode_s,
    )


__all__ = [
    "MAX_EPISODE_STEPS",
    "MAX_LATENCY_STEPS",
    "AsymmetryConfig",
    "InitConfig",
    "LatencyConfig",
    "ObservationConfig",
    "RandomizationConfig",
    "RewardConfig",
    "TaskConfig",
    "TerminationConfig",
    "check_episode_steps",
    "for_evaluation",
    "load_task_config",
    "nonneg",
    "packaged_defaults",
    "randomizes",
    "resolve_vehicle",
    "resolve_vehicle_section",
    "training_only_changes",
    "with_vehicle_rates",
]
