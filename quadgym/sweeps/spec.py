"""Sweep files: a base train config, a grid over dotted keys, seeds, an optional search.

A sweep file (``configs/sweeps/hover_seeds.yaml``)::

    name: hover_seeds            # default: the file's stem
    base: hover_ppo              # train config: packaged name, path, or an inline mapping
    set:                         # dotted overrides of the base, for every trial
      train.total_timesteps: 2000000
    grid:                        # the cross product of these values (dotted train-config keys)
      env.randomization.mass: [0.0, 0.3]
    seeds: 5                     # a count (seeds 0..4) or a list [0, 7, 9]
    resources: {cpus_per_trial: 1, max_concurrent_trials: 0}   # 0: as many as fit
    max_failures: 3              # retries of a trial whose worker dies (from its checkpoint)
    target: {success_rate: 0.95, final_error_median_m: 0.02}   # steps/time to target
    search:                      # instead of a grid: Optuna samples the space
      space:
        ppo.learning_rate: {loguniform: [1.0e-4, 2.0e-3]}
        ppo.n_epochs: {randint: [3, 11]}          # Ray Tune: upper bound exclusive
        ppo.policy_kwargs.activation_fn: {choice: [tanh, relu]}
      metric: success_rate       # one of METRICS
      mode: max                  # default: the metric's natural direction
      num_samples: 20
      algorithm: optuna          # or random
      scheduler: {type: asha, grace_period: 500000, reduction_factor: 3}   # or null
      start_points: [{...}]      # values of every space key, tried first (optuna)

Everything here is checked, and every trial's :class:`~quadgym.training.TrainConfig` is built,
before Ray starts: errors are :class:`~quadgym.config.ConfigError` naming the key. Ray is not
imported by this module.
"""

from __future__ import annotations

import itertools
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from quadgym.config import (
    ConfigError,
    deep_merge,
    load_yaml,
    nested,
    parse_overrides,
    resolve_config_path,
    to_dict,
)
from quadgym.sweeps.space import (
    METRICS,
    Search,
    Target,
    check_int,
    parse_search,
    parse_target,
    space_corners,
)
from quadgym.training import TrainConfig, load_train_config

SWEEP_KEYS = (
    "name",
    "base",
    "set",
    "grid",
    "seeds",
    "search",
    "target",
    "resources",
    "max_failures",
)
_SAFE = re.compile(r"[^A-Za-z0-9._=,+-]+")


@dataclass(frozen=True)
class Resources:
    """Ray resources of one trial; ``max_concurrent_trials`` 0 = as many as the CPUs allow."""

    cpus_per_trial: int = 1
    max_concurrent_trials: int = 0


@dataclass(frozen=True)
class TrialSpec:
    """One grid trial: its run-directory name, grid point, seed and resolved config."""

    name: str
    point: str
    seed: int
    overrides: dict[str, Any]
    config: dict[str, Any]  # to_dict(TrainConfig), rebuilt on the worker


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep file (see the module docstring)."""

    name: str
    base: dict[str, Any]
    grid: tuple[tuple[str, tuple], ...] = ()
    seeds: tuple[int, ...] = (0,)
    search: Search | None = None
    target: Target = field(default_factory=Target)
    resources: Resources = field(default_factory=Resources)
    max_failures: int = 3
    trials: tuple[TrialSpec, ...] = ()
    base_config: TrainConfig | None = None

    def to_yaml_dict(self) -> dict[str, Any]:
        """The sweep file as written to ``<sweep dir>/sweep.yaml`` (base inlined)."""
        out: dict[str, Any] = {"name": self.name, "base": self.base}
        if self.grid:
            out["grid"] = {k: list(v) for k, v in self.grid}
        out["seeds"] = list(self.seeds)
        if self.search is not None:
            s = self.search
            out["search"] = {
                "space": {k: {d: list(a)} for k, (d, a) in s.space.items()},
                "metric": s.metric,
                "mode": s.mode,
                "num_samples": s.num_samples,
                "algorithm": s.algorithm,
                "scheduler": None if s.scheduler is None else to_dict(s.scheduler),
                "start_points": [dict(p) for p in s.start_points],
            }
        out["target"] = to_dict(self.target)
        out["resources"] = to_dict(self.resources)
        out["max_failures"] = self.max_failures
        return out


def _label(point: Mapping[str, Any]) -> str:
    """Readable grid-point label: ``mass=0.3,gamma=0.99`` (last key part unless ambiguous)."""
    if not point:
        return "base"
    tails = [k.rsplit(".", 1)[-1] for k in point]
    names = [t if tails.count(t) == 1 else k for k, t in zip(point, tails)]
    return ",".join(f"{n}={_SAFE.sub('_', str(v))}" for n, v in zip(names, point.values()))


def _seeds(value: Any, default: int) -> tuple[int, ...]:
    if value is None:
        return (default,)
    if isinstance(value, (list, tuple)):
        if not value:
            raise ConfigError("seeds: empty list; give a count or a list of integers >= 0")
        seeds = tuple(check_int(s, f"seeds[{i}]", 0) for i, s in enumerate(value))
        if len(set(seeds)) != len(seeds):
            raise ConfigError(f"seeds: repeated seed in {list(value)}")
        return seeds
    return tuple(range(check_int(value, "seeds", 1)))


def _grid(value: Any) -> tuple[tuple[str, tuple], ...]:
    if value is None:
        return ()
    if not isinstance(value, Mapping) or not value:
        raise ConfigError(
            f"grid: expected a non-empty mapping of dotted keys to value lists, got {value!r}"
        )
    out = []
    for key, values in value.items():
        if not isinstance(values, (list, tuple)) or not values:
            raise ConfigError(f"grid.{key}: expected a non-empty list of values, got {values!r}")
        out.append((str(key), tuple(values)))
    return tuple(out)


def _base_mapping(base: Any, set_: Any, overrides: Mapping[str, Any]) -> dict[str, Any]:
    if base is None:
        raise ConfigError("base: missing; name a train config (hover_ppo, a path, or a mapping)")
    if isinstance(base, Mapping):
        data = dict(base)
    elif isinstance(base, (str, Path)):
        data = load_yaml(resolve_config_path(base))
    else:
        raise ConfigError(f"base: expected a config name, a path or a mapping, got {base!r}")
    if set_ is not None and not isinstance(set_, Mapping):
        raise ConfigError(f"set: expected a mapping of dotted keys to values, got {set_!r}")
    return deep_merge(deep_merge(data, nested(set_ or {})), overrides)


def trial_config(base: Mapping[str, Any], values: Mapping[str, Any], where: str) -> TrainConfig:
    """``base`` with dotted ``values`` applied, validated (``where`` prefixes the error)."""
    try:
        return load_train_config(dict(base), nested(values))
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None


def _resources(value: Any) -> Resources:
    """The ``resources`` section (None: one CPU per trial, as many at once as fit)."""
    from quadgym.config import from_dict

    res = value or {}
    if not isinstance(res, Mapping):
        raise ConfigError(f"resources: expected a mapping, got {res!r}")
    resources = from_dict(Resources, res, prefix="resources")
    check_int(resources.cpus_per_trial, "resources.cpus_per_trial", 1)
    check_int(resources.max_concurrent_trials, "resources.max_concurrent_trials", 0)
    return resources


def build_sweep(data: Mapping[str, Any], name: str, overrides: Sequence[str] = ()) -> SweepSpec:
    """Validate a sweep mapping and build every grid trial's config (``--set`` in overrides:
    ``env.``/``ppo.``/``train.`` keys change the base, other keys the sweep file)."""
    if not isinstance(data, Mapping):
        raise ConfigError(f"sweep file: top level must be a mapping, got {data!r}")
    parsed = parse_overrides(overrides)
    train_over = {k: v for k, v in parsed.items() if k in ("env", "ppo", "train")}
    data = deep_merge(dict(data), {k: v for k, v in parsed.items() if k not in train_over})
    for key in data:
        if key not in SWEEP_KEYS:
            raise ConfigError(f"unknown sweep key {key!r}; allowed keys: {list(SWEEP_KEYS)}")
    base = _base_mapping(data.get("base"), data.get("set"), train_over)
    base_cfg = trial_config(base, {}, "base")
    resources = _resources(data.get("resources"))
    # One trial = cpus_per_trial cores: torch gets as many threads, no progress bar.
    base = deep_merge(
        base, {"train": {"torch_threads": resources.cpus_per_trial, "progress_bar": False}}
    )
    grid = _grid(data.get("grid", None)) if "grid" in data else ()
    if "grid" in data and data["grid"] is None:
        raise ConfigError("grid: empty; give dotted keys with value lists, or leave grid out")
    search = parse_search(data.get("search"), bool(grid))
    seeds = _seeds(data.get("seeds"), base_cfg.train.seed)
    if search is not None and len(seeds) != 1:
        raise ConfigError(
            "seeds: a search trains each sample with one seed; give one seed "
            "(then sweep the best config over seeds with a grid sweep)"
        )
    trials = []
    if search is None:
        keys = [k for k, _ in grid]
        for pi, combo in enumerate(itertools.product(*(v for _, v in grid))):
            point = dict(zip(keys, combo))
            label = _label(point)
            for seed in seeds:
                tname = f"p{pi}__{label}__seed{seed}" if grid else f"seed{seed}"
                cfg = trial_config(base, {**point, "train.seed": seed}, f"grid point {label}")
                trials.append(TrialSpec(tname, label, seed, point, to_dict(cfg)))
    else:
        base = deep_merge(base, {"train": {"seed": seeds[0]}})
        for corner in space_corners(search.space):
            trial_config(base, corner, "search.space")
    return SweepSpec(
        name=_SAFE.sub("_", str(data.get("name") or name)),
        base=base,
        grid=grid,
        seeds=seeds,
        search=search,
        target=parse_target(data.get("target")),
        resources=resources,
        max_failures=check_int(data.get("max_failures", 3), "max_failures", 0),
        trials=tuple(trials),
        base_config=trial_config(base, {}, "base"),
    )


def load_sweep(path: str | Path, overrides: Sequence[str] = ()) -> SweepSpec:
    """Read and validate a sweep file (a path, or a name in ``configs/sweeps/``)."""
    p = resolve_config_path(path, "sweeps")
    return build_sweep(load_yaml(p), Path(p).stem, overrides)


__all__ = [
    "METRICS",
    "Resources",
    "SweepSpec",
    "TrialSpec",
    "build_sweep",
    "load_sweep",
    "trial_config",
]
