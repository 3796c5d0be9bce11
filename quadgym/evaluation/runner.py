"""Running a resolved evaluation (:class:`~quadgym.evaluation.experiment.Plan`).

Order, so that nothing measured is lost: the output directory is checked before any rollout;
``metrics.json``/``metrics.csv`` are rewritten after every cell (``"complete": false`` until
the last); the caller prints the tables (:func:`report`) and only then plots
(:func:`plot_results`), whose failures are reported without touching the metrics.

Every cell flies every agent on the same seeded episodes
(:func:`quadgym.evaluation.rollout.compare`). With ``retune`` the model-based baselines are
designed on the cell's simulated plant: an oracle, named ``<name>-retune-oracle``.
"""

from __future__ import annotations

import shutil
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from quadgym.config import ConfigError, check_writable, to_dict
from quadgym.evaluation import metrics as metrics_mod
from quadgym.evaluation.baselines import make_controller_agents
from quadgym.evaluation.experiment import (
    Condition,
    Plan,
    RequestError,
    keeps_cell_trajectories,
    one_line,
)
from quadgym.evaluation.grid import Grid
from quadgym.evaluation.metrics import evaluate_trajectories
from quadgym.evaluation.results import (
    format_table,
    format_winners,
    save_trajectories,
    winners,
    write_metrics,
)
from quadgym.evaluation.rollout import compare
from quadgym.files import unique_dir


@dataclass
class GridResult:
    """The outcome of one grid (or of the single nominal condition)."""

    grid: Grid | None
    out: Path
    conditions: list[Condition]
    rows: list[dict[str, Any]] = field(default_factory=list)
    winners: list[dict[str, Any]] = field(default_factory=list)
    files: list[Path] = field(default_factory=list)
    trajectories: dict[int, list] = field(default_factory=dict)  # cell index -> kept for plots
    errors: list[str] = field(default_factory=list)  # outputs that failed (videos)
    scenes: dict[int, list] = field(default_factory=dict)  # cell index -> report.html episodes

    @property
    def params(self) -> tuple[str, ...]:
        """The grid's axis names (empty without a grid)."""
        return self.grid.params if self.grid is not None else ()


def output_dir(plan: Plan) -> Path:
    """The output directory, ready and empty: ``--out`` (new or empty; with ``--overwrite``
    an earlier evaluation's folder, whose files are removed first), else a new
    ``evals/<task>-<time>`` (``-2``, ... when taken, as training's run directories)."""
    req = plan.request
    task = plan.conditions[0][0].config.task
    out = Path(req.out or Path("evals") / f"{task}-{time.strftime('%Y%m%d-%H%M%S')}")
    try:
        check_writable(out, "--out")
    except ConfigError as exc:
        raise RequestError("--out", one_line(exc).removeprefix("--out ")) from exc
    if not req.out:
        return unique_dir(out)
    if out.is_dir() and any(out.iterdir()):
        if not req.overwrite:
            raise RequestError(
                "--out",
                f"{out} is not empty; choose a new directory, or add --overwrite to replace "
                "the earlier evaluation in it",
            )
        if not _holds_evaluation(out):
            raise RequestError(
                "--overwrite",
                f"{out} holds no earlier evaluation (no metrics.json); its files are kept",
            )
        for child in out.iterdir():
            if child.is_dir() and not child.is_symlink():
                shutil.rmtree(child)
            else:
                child.unlink()
    out.mkdir(parents=True, exist_ok=True)
    return out


def _holds_evaluation(out: Path) -> bool:
    """An evaluation folder: metrics.json in it, or in each grid folder of a preset."""
    return (out / "metrics.json").is_file() or any(out.glob("*/metrics.json"))


def dir_name(label: str) -> str:
    """A file-system-safe directory name for a cell label."""
    return "".join(ch if ch.isalnum() or ch in "._=,-" else "_" for ch in label)


def run_plan(
    plan: Plan, command: list[str], log: Callable[[str], None] = print
) -> list[GridResult]:
    """Roll out every agent in every cell and write the metrics (module docstring)."""
    out = output_dir(plan)
    results = []
    for grid, conds in zip(plan.grids, plan.conditions):
        gout = out / grid.name if grid is not None and grid.name else out
        gout.mkdir(exist_ok=True)
        results.append(GridResult(grid, gout, conds))
    for result in results:
        _run_grid(plan, result, command, log)
    return results


def _run_grid(plan: Plan, result: GridResult, command: list[str], log) -> None:
    req = plan.request
    keep = keeps_cell_trajectories(plan.request, result.grid)
    for cond in result.conditions:
        design = cond.plant if (req.retune and cond.plant is not None) else cond.nominal
        agents = [
            *plan.policies,
            *make_controller_agents(
                plan.controllers, design, req.lqr_config, retuned=req.retune, dt=cond.config.dt
            ),
        ]
        t0 = time.perf_counter()
        trajs = compare(agents, cond.config, req.episodes, req.seed, cond.plant, cond.nominal)
        where = f"{cond.label}: " if cond.label else ""
        log(
            f"{where}{len(agents)} agents x {req.episodes} episodes in "
            f"{time.perf_counter() - t0:.1f} s"
        )
        result.rows += [_row(agent, tr, cond, result.grid, req) for agent, tr in zip(agents, trajs)]
        last = cond is result.conditions[-1]
        if last and result.grid is not None:
            result.winners = winners(result.rows)
        write_metrics(result.out, document(plan, result, command, last))  # first: never lost
        sub = result.out / dir_name(cond.label) if cond.label else result.out
        if req.save_trajectories:
            sub.mkdir(parents=True, exist_ok=True)
            save_trajectories(sub / "trajectories.npz", trajs)
            result.files.append(sub / "trajectories.npz")
        if req.video:
            _video(trajs, sub / "flights.mp4", req.video, result, log)
        if req.html:
            from quadgym.evaluation.report import cell_episodes

            result.scenes[cond.index] = cell_episodes(trajs, [a.name for a in agents], req.html)
        if keep:
            result.trajectories[cond.index] = trajs
    if req.html:
        from quadgym.evaluation.report import write_report

        doc = document(plan, result, command, True)
        result.files.append(write_report(result.out, doc, result.scenes, notes=plan.notes))


def _video(trajs, path: Path, episodes: int, result: GridResult, log) -> None:
    """flights.mp4 of one cell; a failure (a full disk, ...) is reported, the metrics stay."""
    from quadgym.evaluation.video import write_comparison_video

    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        write_comparison_video(trajs, path, episodes=episodes)
    except OSError as exc:
        result.errors.append(f"{path}: {one_line(exc)}")
        log(f"warning: {path} not written: {exc.strerror or one_line(exc)} (metrics are complete)")
        return
    result.files.append(path)


def _row(agent, traj, cond: Condition, grid: Grid | None, req) -> dict[str, Any]:
    metrics, _ = evaluate_trajectories(traj, req.settle_tol)
    row: dict[str, Any] = {
        "agent": metrics.pop("agent"),
        "kind": agent.kind,
        "observes": agent.observes,
        "oracle": bool(agent.oracle),
        "design_model": agent.design_model,
        "cell_index": cond.index,
        "cell": dict(cond.cell),
    }
    if grid is not None and grid.name:
        row["grid"] = grid.name
    return {**row, **metrics, "seed": req.seed}


def document(plan: Plan, result: GridResult, command: list[str], complete: bool) -> dict:
    """The ``metrics.json`` content of one grid."""
    req, grid = plan.request, result.grid
    cfg0 = result.conditions[0].config
    agents = [
        {
            "name": a.name,
            "kind": "ppo",
            "observes": "observation",
            "model": str(a.files.model),
            "vecnormalize": None if a.files.vecnormalize is None else str(a.files.vecnormalize),
        }
        for a in plan.policies
        if a.files is not None
    ]
    seen = {a["name"] for a in agents}
    for r in result.rows:
        if r["agent"] not in seen:
            seen.add(r["agent"])
            agents.append(
                {k: r[k] for k in ("kind", "observes", "oracle", "design_model")}
                | {"name": r["agent"]}
            )
    settings = {
        "episodes": req.episodes,
        "seed": req.seed,
        "settle_tol_m": req.settle_tol
        if req.settle_tol is not None
        else cfg0.termination.success_radius_m,
        "config_source": plan.source,
        "overrides": list(req.overrides),
        "retune": req.retune,
        "design_model": "cell_plant (oracle)" if req.retune else "nominal",
        "keep_randomization": req.keep_randomization,
        "notes": plan.notes,
        "agents": agents,
    }
    return {
        "command": command,
        "complete": complete,
        "settings": settings,
        "grid": None
        if grid is None
        else {
            "name": grid.name,
            "option": plan.flag,
            "params": list(grid.params),
            "shape": list(grid.shape),
            "axes": [
                {"param": a.param, "kind": a.kind, "values": list(a.values)} for a in grid.axes
            ],
        },
        "config": to_dict(cfg0),
        "cells": [c.record() for c in result.conditions],
        "metric_definitions": metrics_mod.__doc__,
        "rows": result.rows,
        "winners": result.winners,
    }


def report(result: GridResult) -> str:
    """The text report of one grid: the table, crash reasons, the winners."""
    params = result.params
    title = f"grid {result.grid.name}\n" if result.grid is not None and result.grid.name else ""
    parts = [title + format_table(result.rows, params)]
    crashes = [r for r in result.rows if r["crash_rate"] > 0]
    if crashes:
        lines = ["episode end reasons:"]
        for r in crashes:
            cell = ",".join(f"{p}={r['cell'][p]}" for p in params)
            where = f" ({cell})" if params else ""
            ends = ", ".join(f"{k} {v}" for k, v in r["reasons"].items() if v)
            lines.append(f"  {r['agent']}{where}: {ends}")
        parts.append("\n".join(lines))
    if result.winners and len({r["agent"] for r in result.rows}) > 1:
        parts.append(
            "best agent per cell (success, then median final error; ties '='):\n"
            + format_winners(result.winners, params)
        )
    return "\n\n".join(parts)


def plot_results(plan: Plan, result: GridResult, log: Callable[[str], None] = print) -> list[str]:
    """Write the plots of one grid; returns the errors (each also logged), never raises."""
    req, errors = plan.request, []
    if not req.plots:
        return errors
    try:
        from quadgym.evaluation import grid_plots, plots
    except Exception as exc:  # e.g. a bad MPLBACKEND: no plot, the metrics stay complete
        log(f"warning: no plots: {one_line(exc)} (metrics are complete)")
        return [f"plots: {one_line(exc)}"]

    def attempt(what: str, fn) -> None:
        try:
            made = fn()
            result.files += made if isinstance(made, list) else [made]
        except Exception as exc:  # a plot must never cost the results already written
            errors.append(f"{what}: {one_line(exc)}")
            log(f"warning: plot {what} failed: {one_line(exc)} (metrics are complete)")

    by_index = {c.index: c for c in result.conditions}
    for index, trajs in result.trajectories.items():
        cond = by_index[index]
        rows = [r for r in result.rows if r["cell_index"] == index]
        sub = result.out / dir_name(cond.label) if cond.label else result.out
        attempt(
            cond.label or "trajectories",
            lambda t=trajs, r=rows, d=sub, c=cond: plots.plot_all(
                t, r, d, req.samples, c.label, req.settle_tol
            ),
        )
    grid = result.grid
    if grid is not None and len(grid.axes) == 1:
        attempt(
            "sweep.png",
            lambda: grid_plots.plot_sweep(result.rows, grid.params[0], result.out / "sweep.png"),
        )
    if grid is not None and len(grid.axes) == 2:
        for agent in dict.fromkeys(r["agent"] for r in result.rows):
            attempt(
                f"heatmap {agent}",
                lambda a=agent: grid_plots.plot_heatmaps(
                    result.rows, grid, a, result.out / f"heatmap_{dir_name(a)}.png"
                ),
            )
        attempt(
            "winner.png",
            lambda: grid_plots.plot_winner(result.winners, grid, result.out / "winner.png"),
        )
    return errors
