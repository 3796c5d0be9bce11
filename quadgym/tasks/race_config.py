"""The ``race`` config section of ``quadgym/Race-v0`` (docs/racing.md, configs/task/race.yaml).

Keys equal the field names; bad values raise :class:`~quadgym.config.ConfigError` naming
``race.<field>`` and the allowed range, and a bad track file names ``race.track`` and the
track's own field (:func:`quadgym.geometry.load_track`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from functools import cached_property

from quadgym.config import ConfigError, check_number
from quadgym.geometry import GeneratorConfig, PerturbConfig, Track, load_track
from quadgym.tasks.config import TaskConfig, check, nonneg


@dataclass(frozen=True)
class RaceRewardConfig:
    """Weights of the race reward (:mod:`quadgym.tasks.race` docstring)."""

    progress: float = 1.0
    gate: float = 5.0
    collision: float = 10.0
    body_rate: float = 0.01
    beyond: float = 0.0  # extra progress distance per m past the next gate's plane

    def __post_init__(self) -> None:
        nonneg(*((f"race.reward.{k}", v) for k, v in vars(self).items()))


@dataclass(frozen=True)
class RaceConfig:
    """The ``race`` section: track, laps, level, vehicle sphere, observation, reward."""

    track: str = "loop4"
    laps: int = 0  # 0: the track file's laps
    level: int = 0
    vehicle_radius_m: float = 0.4
    next_gates: int = 2
    obstacles: int = 2
    obstacle_range_m: float = 10.0
    range_rays: int = 0
    range_max_m: float = 5.0
    observation_frame: str = "world"  # or "body": no world position, velocity or heading
    exact_clearance: bool = False  # contacts are exact either way; see geometry.contacts
    max_clearance_m: float = 1.0
    perturbation: PerturbConfig = field(default_factory=PerturbConfig)
    generator: GeneratorConfig = field(default_factory=GeneratorConfig)
    random_pool: int = 64
    random_seed: int = 0
    random_start: float = 0.0  # training only (evaluation sets 0): the share of leg starts
    random_start_speed_m_s: float = 0.0  # training only: leg starts fly at up to this speed
    random_start_path: str = "line"  # or "curve": leg starts on a curve along the gate normals
    reward: RaceRewardConfig = field(default_factory=RaceRewardConfig)

    def __post_init__(self) -> None:
        for key, low, high in (
            ("laps", 0, 100),
            ("level", 0, 3),
            ("next_gates", 1, 10),
            ("obstacles", 0, 10),
            ("range_rays", 0, 256),
            ("random_pool", 1, 100000),
        ):
            value = getattr(self, key)
            ok = isinstance(value, int) and not isinstance(value, bool) and low <= value <= high
            check(ok, f"race.{key}", f"an integer in [{low}, {high}]", value)
        frames = ("world", "body")
        check(
            self.observation_frame in frames,
            "race.observation_frame",
            f"one of {frames}",
            self.observation_frame,
        )
        paths = ("line", "curve")
        check(
            self.random_start_path in paths,
            "race.random_start_path",
            f"one of {paths}",
            self.random_start_path,
        )
        check_number("race.random_start", self.random_start, ge=0.0, le=1.0)
        check_number("race.random_start_speed_m_s", self.random_start_speed_m_s, ge=0.0)
        for key in ("vehicle_radius_m", "obstacle_range_m", "range_max_m", "max_clearance_m"):
            value = getattr(self, key)
            check(math.isfinite(value) and value > 0, f"race.{key}", "a finite number > 0", value)

    @cached_property
    def nominal_track(self) -> Track:
        """The track file, validated (ConfigError naming ``race.track`` and the field)."""
        try:
            track = load_track(self.track)
        except ConfigError as exc:
            raise ConfigError(f"race.track = {self.track!r}: {exc}", "race.track") from None
        return dataclasses.replace(track, laps=self.laps) if self.laps else track


@dataclass(frozen=True)
class RaceTaskConfig(TaskConfig):
    """TaskConfig with the ``race`` section."""

    training_only = ("race.random_start", "race.random_start_speed_m_s", "race.random_start_path")

    race: RaceConfig = field(default_factory=RaceConfig)

    def __post_init__(self) -> None:
        super().__post_init__()
        self.race.nominal_track  # noqa: B018 - a bad track file fails at load, naming it
