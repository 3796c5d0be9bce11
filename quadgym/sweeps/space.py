"""Search spaces of a sweep file: Ray Tune distributions over dotted train-config keys.

``search.space`` maps a dotted key to one distribution, ``{name: [arguments]}`` with the
arguments of ``ray.tune.<name>``: ``uniform``/``loguniform`` ``[low, high]``, ``quniform``/
``qloguniform`` ``[low, high, q]``, ``randint``/``lograndint`` ``[low, high)`` (integers),
``qrandint`` ``[low, high, q]``, ``choice`` ``[values...]``. Checked without Ray.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from quadgym.config import ConfigError, check_number, from_dict

#: Metrics a trial reports to Ray Tune on every periodic evaluation, with their natural mode.
METRICS = {
    "success_rate": "max",
    "mean_reward": "max",
    "final_error_median_m": "min",
    "final_error_mean_m": "min",
    "steps_to_95_success": "min",
    "steps_to_target": "min",
    "time_to_target_s": "min",
}
#: Metrics measured against the sweep's ``target``; a search trial stops when it reaches it.
TARGET_METRICS = ("steps_to_target", "time_to_target_s")
#: Search distributions (``ray.tune.<name>``) -> number of arguments (None: a list).
DISTRIBUTIONS = {
    "uniform": 2,
    "quniform": 3,
    "loguniform": 2,
    "qloguniform": 3,
    "randint": 2,
    "qrandint": 3,
    "lograndint": 2,
    "choice": None,
}
SEARCH_KEYS = (
    "space",
    "metric",
    "mode",
    "num_samples",
    "algorithm",
    "scheduler",
    "start_points",
)


@dataclass(frozen=True)
class Scheduler:
    """ASHA early stopping on the periodic evaluations (``time_attr`` = ``timesteps``)."""

    type: str = "asha"
    grace_period: int = 0  # 0: 2 x train.eval_freq
    reduction_factor: float = 3.0


@dataclass(frozen=True)
class Target:
    """What ``steps_to_target`` / ``time_to_target_s`` wait for: the first periodic evaluation
    with ``success_rate`` at least this and (unless None) a median final error at most
    ``final_error_median_m``."""

    success_rate: float = 0.95
    final_error_median_m: float | None = None

    def shortfall(self, row: Mapping[str, Any]) -> float:
        """How far the evaluation ``row`` (a ``summary.json`` evaluation) is from the target,
        0 when it meets it: the missing success rate plus the decades of median final error
        above the bound."""
        out = max(0.0, self.success_rate - float(row.get("success_rate") or 0.0))
        if self.final_error_median_m is not None:
            err = row.get("final_error_median_m")
            err = math.inf if err is None or not math.isfinite(err) else max(float(err), 1e-12)
            out += max(0.0, math.log10(min(err, 1e12) / self.final_error_median_m))
        return out

    def reached(self, row: Mapping[str, Any]) -> bool:
        """True when the evaluation ``row`` meets the target."""
        return self.shortfall(row) == 0.0


@dataclass(frozen=True)
class Search:
    """A hyperparameter search: ``space`` maps dotted keys to ``(distribution, args)``."""

    space: dict[str, tuple[str, tuple]]
    metric: str
    mode: str
    num_samples: int
    algorithm: str = "optuna"
    scheduler: Scheduler | None = None
    start_points: tuple[dict[str, Any], ...] = ()  # tried first (Optuna's points_to_evaluate)


def check_int(value: Any, key: str, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or value != int(value):
        raise ConfigError(f"{key} must be an integer >= {low}, got {value!r}")
    if int(value) < low:
        raise ConfigError(f"{key} must be an integer >= {low}, got {value!r}")
    return int(value)


def _space_entry(key: str, entry: Any) -> tuple[str, tuple]:
    where = f"search.space.{key}"
    if not isinstance(entry, Mapping) or len(entry) != 1:
        raise ConfigError(
            f"{where}: expected one distribution, e.g. {{loguniform: [1e-4, 1e-3]}}; "
            f"allowed: {sorted(DISTRIBUTIONS)}, got {entry!r}"
        )
    ((dist, args),) = entry.items()
    if dist not in DISTRIBUTIONS:
        raise ConfigError(
            f"{where}: unknown distribution {dist!r}; allowed: {sorted(DISTRIBUTIONS)}"
        )
    if not isinstance(args, (list, tuple)) or not args:
        raise ConfigError(f"{where}.{dist}: expected a non-empty list, got {args!r}")
    if dist == "choice":
        return dist, tuple(args)
    if len(args) != DISTRIBUTIONS[dist]:
        raise ConfigError(f"{where}.{dist}: expected {DISTRIBUTIONS[dist]} numbers, got {args!r}")
    try:
        nums = tuple(float(a) for a in args)
    except (TypeError, ValueError):
        raise ConfigError(f"{where}.{dist}: expected numbers, got {args!r}") from None
    low, high = nums[0], nums[1]
    if not (math.isfinite(low) and math.isfinite(high) and low < high):
        raise ConfigError(f"{where}.{dist}: need finite low < high, got {args!r}")
    if dist.startswith(("log", "qlog")) and low <= 0:
        raise ConfigError(f"{where}.{dist}: a log distribution needs low > 0, got {args!r}")
    if "randint" in dist:
        if not all(float(a).is_integer() for a in nums):
            raise ConfigError(f"{where}.{dist}: expected integers, got {args!r}")
        return dist, tuple(int(a) for a in nums)
    return dist, nums


def space_corners(space: Mapping[str, tuple[str, tuple]]) -> list[dict[str, Any]]:
    """Configs to validate a search space: all lows, all highs, and each choice value."""

    def ends(dist: str, args: tuple) -> list[Any]:
        if dist == "choice":
            return list(args)
        high = args[1] - 1 if "randint" in dist else args[1]  # randint: upper bound exclusive
        return [args[0], high]

    ranges = {k: ends(*v) for k, v in space.items()}
    corners = [{k: r[0] for k, r in ranges.items()}, {k: r[-1] for k, r in ranges.items()}]
    for key, values in ranges.items():
        for v in values[1:-1]:
            corners.append({**corners[0], key: v})
    return corners


def _scheduler(sched: Any) -> Scheduler | None:
    if sched is None:
        return None
    if not isinstance(sched, Mapping):
        raise ConfigError(f"search.scheduler: expected a mapping or null, got {sched!r}")
    scheduler = from_dict(Scheduler, sched, prefix="search.scheduler")
    if scheduler.type != "asha":
        raise ConfigError(f"search.scheduler.type: {scheduler.type!r}; only asha is allowed")
    check_int(scheduler.grace_period, "search.scheduler.grace_period", 0)
    if not scheduler.reduction_factor > 1:
        raise ConfigError(
            f"search.scheduler.reduction_factor must be > 1, got {scheduler.reduction_factor!r}"
        )
    return scheduler


def parse_target(value: Any) -> Target:
    """The sweep's ``target`` section (None: 95 % success, no error bound)."""
    if value is None:
        return Target()
    if not isinstance(value, Mapping):
        raise ConfigError(f"target: expected a mapping, got {value!r}")
    target = from_dict(Target, value, prefix="target")
    check_number("target.success_rate", target.success_rate, ge=0.0, le=1.0)
    if target.final_error_median_m is not None:
        check_number("target.final_error_median_m", target.final_error_median_m, gt=0.0)
    return target


def _start_points(value: Any, space: Mapping[str, Any]) -> tuple[dict[str, Any], ...]:
    if value is None:
        return ()
    if not isinstance(value, (list, tuple)) or not all(isinstance(p, Mapping) for p in value):
        raise ConfigError(f"search.start_points: expected a list of mappings, got {value!r}")
    for i, point in enumerate(value):
        if set(point) != set(space):
            raise ConfigError(
                f"search.start_points[{i}]: needs exactly the keys of search.space "
                f"{sorted(space)}, got {sorted(point)}"
            )
    return tuple(dict(p) for p in value)


def parse_search(value: Any, grid_given: bool) -> Search | None:
    """The ``search`` section (None: no search); raises ConfigError naming the key."""
    if value is None:
        return None
    if not isinstance(value, Mapping):
        raise ConfigError(f"search: expected a mapping with keys {list(SEARCH_KEYS)}")
    for key in value:
        if key not in SEARCH_KEYS:
            raise ConfigError(f"unknown sweep key 'search.{key}'; allowed: {list(SEARCH_KEYS)}")
    if grid_given:
        raise ConfigError(
            "grid: cannot be combined with search (put the values in search.space as a choice)"
        )
    space = value.get("space")
    if not isinstance(space, Mapping) or not space:
        raise ConfigError(f"search.space: expected a non-empty mapping, got {space!r}")
    metric = value.get("metric", "success_rate")
    if metric not in METRICS:
        raise ConfigError(
            f"search.metric: {metric!r} is not allowed; choose one of {list(METRICS)}"
        )
    mode = value.get("mode", METRICS[metric])
    if mode not in ("max", "min"):
        raise ConfigError(f"search.mode: {mode!r} is not allowed; choose max or min")
    algorithm = value.get("algorithm", "optuna")
    if algorithm not in ("optuna", "random"):
        raise ConfigError(
            f"search.algorithm: {algorithm!r} is not allowed; choose optuna or random"
        )
    parsed = {str(k): _space_entry(str(k), v) for k, v in space.items()}
    return Search(
        start_points=_start_points(value.get("start_points"), parsed),
        space=parsed,
        metric=metric,
        mode=mode,
        num_samples=check_int(value.get("num_samples", 10), "search.num_samples", 1),
        algorithm=algorithm,
        scheduler=_scheduler(value.get("scheduler")),
    )


__all__ = [
    "DISTRIBUTIONS",
    "METRICS",
    "TARGET_METRICS",
    "Scheduler",
    "Search",
    "Target",
    "check_int",
    "parse_search",
    "parse_target",
    "space_corners",
]
