"""What an evaluation compares: the request, its agents and its grid of conditions.

:class:`~quadgym.evaluation.request.EvalRequest` holds the options of ``quadgym-evaluate``;
:func:`resolve` checks all of it before anything runs (bad input raises
:class:`RequestError` naming the option) and returns a :class:`Plan`: the policies, the
controller names and, per grid, the :class:`Condition` of every cell.
:mod:`quadgym.evaluation.runner` runs a plan.

Fairness rules applied here:

* Every cell is a fixed, explicit condition: training-time domain randomization (the task's
  ``randomization.*``) is switched off unless ``keep_randomization`` or set explicitly by
  ``--set``/a grid axis, so ``mass=1.0`` really is the nominal vehicle.
* A vehicle change alters the simulated plant only (:mod:`quadgym.evaluation.rollout`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from quadgym.config import (
    ConfigError,
    deep_merge,
    load_yaml,
    nested,
    parse_overrides,
    resolve_config_path,
    to_dict,
)
from quadgym.dynamics import QuadrotorParams
from quadgym.envs import load_task_config
from quadgym.evaluation.grid import (
    Grid,
    apply_vehicle_changes,
    parse_grid,
    preset_grids,
    split_vehicle_overrides,
)
from quadgym.evaluation.request import EvalRequest
from quadgym.options import check_options
from quadgym.tasks.config import (
    TaskConfig,
    check_episode_steps,
    packaged_defaults,
    training_only_changes,
)

BYTES_PER_SAMPLE = (4 * 3 + 2 * 4 + 1) * 8  # recorded numbers per env and step (Trajectories)


class RequestError(ConfigError):
    """A bad evaluation input; ``option`` names it in ``quadgym-evaluate`` spelling."""

    def __init__(self, option: str, message: str) -> None:
        super().__init__(f"{option}: {message}")
        self.option = option
        self.detail = message


@dataclass(frozen=True)
class Condition:
    """One grid cell: the task config and vehicle every agent flies in it."""

    index: int
    cell: dict[str, Any]  # {axis param: value}; {} without a grid
    label: str
    config: TaskConfig
    nominal: QuadrotorParams  # the env interface and the nominal design model
    plant: QuadrotorParams | None  # the simulated vehicle when it differs from nominal

    def record(self) -> dict[str, Any]:
        """The cell's exact settings for ``metrics.json``."""
        return {
            "cell_index": self.index,
            "cell": dict(self.cell),
            "label": self.label,
            "plant": to_dict(self.plant or self.nominal),
            "plant_differs_from_nominal": self.plant is not None,
            "task": to_dict(self.config),
        }


@dataclass
class Plan:
    """A resolved request: agents, grids and their conditions."""

    request: EvalRequest
    policies: list
    controllers: list[str]
    source: str
    grids: list[Grid | None]
    conditions: list[list[Condition]]
    flag: str  # the option that defined the grid(s)
    notes: list[str] = field(default_factory=list)


def one_line(exc: BaseException) -> str:
    """An exception message on one line (YAML errors span several)."""
    return " ".join(str(exc).split())


def _config_file(option: str, name: str, subdir: str) -> Path:
    """Resolve a config name or path (a path must exist) and prove it is readable YAML."""
    try:
        path = resolve_config_path(name, subdir)
        load_yaml(path)  # unreadable, non-UTF-8, bad YAML, duplicate keys: ConfigError
    except ConfigError as exc:
        raise RequestError(option, one_line(exc)) from exc
    return path


def _grids(req: EvalRequest) -> tuple[list[Grid | None], str]:
    given = [
        f for f, v in (("--grid", req.grid), ("--sweep", req.sweep), ("--preset", req.preset)) if v
    ]
    if len(given) > 1:
        raise RequestError(given[1], f"cannot be combined with {given[0]}")
    try:
        if req.grid:
            return [parse_grid(req.grid)], "--grid"
        if req.sweep:
            return [parse_grid([req.sweep])], "--sweep"
        if req.preset:
            return list(preset_grids(req.preset)), "--preset"
    except ConfigError as exc:
        raise RequestError(given[0], str(exc)) from exc
    return [None], "--grid"


def _check_overlap(grids, set_vehicle: dict[str, Any], flag: str) -> None:
    """A vehicle field is set by ``--set`` or by a grid axis, not both."""
    for grid in grids:
        for axis in grid.axes if grid is not None else ():
            both = sorted(set(axis.vehicle_fields()) & set(set_vehicle))
            if both:
                raise RequestError(
                    flag, f"axis {axis.param!r} and --set vehicle.{both[0]} change the same field"
                )


def load_policies(req: EvalRequest, warn: Callable[[str], None]) -> list:
    """Load every ``--policy`` run (unique names); RequestError on a bad run."""
    import warnings

    from quadgym.evaluation.agents import PPOAgent

    agents = []
    for path in req.policy:
        try:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                agent = PPOAgent.from_run(path, req.best, allow_unnormalized=req.allow_unnormalized)
            for w in caught:
                warn(f"--policy {path}: {w.message}")
        except FileNotFoundError as exc:
            raise RequestError("--policy", one_line(exc)) from exc
        except (ValueError, OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
            raise RequestError("--policy", f"{path}: {one_line(exc)}") from exc
        agents.append(agent)
    names = [a.name for a in agents]
    for i, agent in enumerate(agents):
        if names.count(agent.name) > 1:
            agent.name = f"{agent.name}-{i + 1}"
    return agents


def base_config(req: EvalRequest, policies, warn) -> tuple[dict[str, Any], str, Any]:
    """The task config mapping before ``--set``/grids, where it came from, and the vehicle
    by value when it is a run's (its config.yaml; else None: read from ``vehicle``)."""
    vehicle = None
    if req.config is not None:
        base, source = load_yaml(_config_file("--config", req.config, "task")), req.config
    else:
        with_env = [a for a in policies if "env" in a.run_config]
        if with_env:
            base, source = dict(with_env[0].run_config["env"]), f"{with_env[0].files.config}"
            vehicle = with_env[0].vehicle
            others = [a.name for a in with_env[1:] if a.run_config["env"] != base]
            if others:
                warn(
                    f"--policy runs {others} were trained on other task configs; "
                    f"evaluating all on {source}"
                )
        else:
            task = req.task or "hover"
            base, source = packaged_defaults(task), f"the {task} task's defaults"
    if req.task is not None:
        base = {**base, "task": req.task}
    return base, source, vehicle


def _zeroed(value):
    if isinstance(value, dict):
        return {k: _zeroed(v) for k, v in value.items()}
    if isinstance(value, bool):
        return False
    if isinstance(value, (int, float)):
        return type(value)(0)
    if isinstance(value, list):  # a randomization factor range [low, high]
        return 0.0
    return value


def _without_randomization(base, set_task, req, note) -> dict[str, Any]:
    """``base`` with every ``randomization.*`` value off (unless kept or set explicitly)."""
    try:
        cfg = load_task_config(config=deep_merge(base, set_task))
        check_episode_steps(cfg)
    except (ConfigError, ValueError, TypeError, OverflowError, OSError, yaml.YAMLError) as exc:
        option = "--set" if set_task else ("--config" if req.config else "--policy")
        raise RequestError(option, one_line(exc)) from exc
    rnd = to_dict(cfg.randomization)
    off = _zeroed(rnd)
    training_only = training_only_changes(cfg)
    asked = set_task.get("randomization", {})  # a dict (cfg loaded); --set values stay set
    was = [f"{k}={v}" for k, v in rnd.items() if v != off[k] and k not in asked]
    was += [f"{k}={value}" for k, (value, _) in training_only.items()]
    if req.keep_randomization or not was:
        return base
    off_now = ", ".join(was)
    note(f"training-time randomization switched off ({off_now}); --keep-randomization keeps it")
    defaults = nested({k: default for k, (_, default) in training_only.items()})
    return deep_merge(base, {"randomization": off} | defaults)


def _nominal(cfg: TaskConfig, base: dict[str, Any], run_vehicle) -> QuadrotorParams:
    """The run's vehicle (by value) while ``vehicle`` is still the run's, else read now."""
    if run_vehicle is not None and cfg.vehicle == base.get("vehicle"):
        return run_vehicle
    return QuadrotorParams.from_yaml(cfg.vehicle)


def _condition(index, grid, cell, base, set_task, set_vehicle, flag, note, run_vehicle=None):
    """The :class:`Condition` of one grid cell (RequestError naming the option)."""
    task_ch: dict[str, Any] = {}
    vehicle = dict(set_vehicle)
    label = grid.label(cell) if grid is not None else ""
    for axis in grid.axes if grid is not None else ():
        t, v = axis.changes(cell[axis.param])
        task_ch, vehicle = deep_merge(task_ch, t), vehicle | v
        wind_key = (
            axis.kind == "task" and axis.key.startswith("wind.") and axis.key != "wind.enabled"
        )
        explicit = "enabled" in set_task.get("wind", {}) or any(
            a.key == "wind.enabled" for a in grid.axes
        )
        if (
            wind_key
            and not explicit
            and not deep_merge(base, set_task).get("wind", {}).get("enabled")
        ):
            task_ch = deep_merge(task_ch, {"wind": {"enabled": True}})
            note(f"{flag} {axis.param}: wind.enabled set to true")
    where = f"{grid.name + ': ' if grid is not None and grid.name else ''}{label}"
    try:
        cfg = load_task_config(config=deep_merge(deep_merge(base, set_task), task_ch))
        check_episode_steps(cfg)
        nominal = _nominal(cfg, base, run_vehicle)
        plant = apply_vehicle_changes(nominal, vehicle) if vehicle else None
    except (ConfigError, ValueError, TypeError, OverflowError, OSError, yaml.YAMLError) as exc:
        option = flag if grid is not None else "--set"
        raise RequestError(option, f"{where + ': ' if where else ''}{one_line(exc)}") from exc
    return Condition(index, dict(cell), label, cfg, nominal, plant)


def _check_agents(plan: Plan) -> None:
    from quadgym.evaluation.baselines import make_controller_agents
    from quadgym.evaluation.rollout import make_env

    req = plan.request
    seen: set[int] = set()
    for cond in (c for conds in plan.conditions for c in conds):
        key = hash(repr(to_dict(cond.config)))
        if key in seen:
            continue
        seen.add(key)
        env = make_env(cond.config, 1, vehicle=cond.nominal)
        try:
            for agent in plan.policies:
                agent.check(env)
        except ValueError as exc:
            raise RequestError("--policy", one_line(exc)) from exc
        try:
            agents = make_controller_agents(
                plan.controllers, cond.nominal, req.lqr_config, dt=cond.config.dt
            )
            for agent in agents:
                agent.check(env)
        except (ConfigError, ValueError) as exc:
            option = "--lqr-config" if req.lqr_config else "--controller"
            raise RequestError(option, one_line(exc)) from exc
        finally:
            env.close()


def keeps_cell_trajectories(req: EvalRequest, grid: Grid | None) -> bool:
    """Whether every cell's trajectories are kept for per-cell plots (drawn after the table)."""
    return req.plots and (grid is None or len(grid.axes) == 1 or req.cell_plots)


def estimate_memory_bytes(plan: Plan) -> int:
    """Peak bytes of recorded trajectories: one cell (all agents at once), or every cell of
    a grid whose trajectories are kept for plotting."""
    agents = len(plan.policies) + len(plan.controllers)
    peak = 0
    for grid, conds in zip(plan.grids, plan.conditions):
        per_cell = [agents * plan.request.episodes * (c.config.max_steps + 1) for c in conds]
        keep = keeps_cell_trajectories(plan.request, grid)
        peak = max(peak, sum(per_cell) if keep else max(per_cell))
    return peak * BYTES_PER_SAMPLE


def resolve(req: EvalRequest, warn: Callable[[str], None] = print) -> Plan:
    """Check a request completely and resolve it (RequestError names the bad option)."""
    controllers = _check_options(req)
    grids, flag = _grids(req)
    if req.config is not None:
        _config_file("--config", req.config, "task")
    if req.lqr_config is not None:
        _config_file("--lqr-config", req.lqr_config, "controller")
    set_task, set_vehicle = _overrides(req, grids, flag)
    notes: list[str] = []

    def note(text: str) -> None:
        if text not in notes:
            notes.append(text)
            warn(f"note: {text}")

    policies = load_policies(req, warn)
    base, source, run_vehicle = base_config(req, policies, warn)
    base = _without_randomization(base, set_task, req, note)
    conditions = [
        [
            _condition(i, g, cell, base, set_task, set_vehicle, flag, note, run_vehicle)
            for i, cell in enumerate(g.cells() if g is not None else [{}])
        ]
        for g in grids
    ]
    plan = Plan(req, policies, controllers, source, grids, conditions, flag, notes)
    _check_agents(plan)
    _check_memory(plan)
    return plan


def _check_options(req: EvalRequest) -> list[str]:
    """The option values on their own (ranges, the video extra); returns the controllers."""
    from quadgym.evaluation.baselines import expand_controllers

    try:
        check_options(req)
    except ConfigError as exc:
        raise RequestError(exc.key, str(exc).removeprefix(f"{exc.key}: ")) from exc
    if req.video:  # before any rollout: the MP4s come after the metrics of each cell
        from quadgym.extras import MissingExtra, require

        try:
            require("video", "--video", ("imageio", "imageio_ffmpeg"))
        except MissingExtra as exc:
            raise RequestError("--video", str(exc).removeprefix("--video ")) from None
    if not 0 <= req.video <= req.episodes:
        raise RequestError(
            "--video", f"expected 0 <= K <= --episodes ({req.episodes}), got {req.video}"
        )
    try:
        return expand_controllers(req.controller or ([] if req.policy else ["lqr"]))
    except ValueError as exc:
        raise RequestError("--controller", str(exc)) from exc


def _overrides(req: EvalRequest, grids: list[Grid | None], flag: str) -> tuple[dict, dict]:
    """``(task, vehicle)`` overrides of ``--set`` and ``--num-drones``, checked against the
    grid axes and ``--task``."""
    try:
        sets = list(req.overrides)
        if req.num_drones is not None:
            sets.append(f"fleet.num_drones={req.num_drones}")
        set_task, set_vehicle = split_vehicle_overrides(parse_overrides(sets))
    except ConfigError as exc:
        raise RequestError("--set", one_line(exc)) from exc
    _check_overlap(grids, set_vehicle, flag)
    if req.task is not None and set_task.get("task", req.task) != req.task:
        raise RequestError("--set", f"task={set_task['task']} contradicts --task {req.task}")
    return set_task, set_vehicle


def _check_memory(plan: Plan) -> None:
    """The recorded trajectories must fit ``--max-memory-gb``."""
    req, need = plan.request, estimate_memory_bytes(plan)
    if need > req.max_memory_gb * 2**30:
        raise RequestError(
            "--episodes",
            f"{req.episodes} episodes need about {need / 2**30:.3g} GB of trajectory memory, "
            f"above the limit of {req.max_memory_gb:g} GB (--max-memory-gb); use "
            "fewer episodes, a shorter episode_s or --no-plots (keeps no cell for plotting)",
        )
