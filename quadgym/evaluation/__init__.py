"""Evaluation of controllers on quadgym tasks: agents, rollouts, metrics, grids, results, plots.

``quadgym-evaluate`` (:mod:`quadgym.cli.evaluate`) is the command-line front end; its whole
work is :func:`resolve` (an :class:`EvalRequest` into a checked plan), :func:`run_plan` and
:func:`report`. See docs/evaluation.md.

The names below are imported on first use (PEP 562): a training run needs only
:mod:`quadgym.evaluation.rollout`, and importing the package must not pull in the classical
controllers (SciPy) and the plotting for it.
"""

from __future__ import annotations

import importlib
from typing import Any

# Eager: what training uses, and ``rollout`` names both a submodule and its function (the
# function wins, as the package attribute).
from quadgym.evaluation.rollout import Trajectories, compare, make_env, rollout

_WHERE = {
    "Agent": "agents",
    "ObsNormalizer": "agents",
    "PPOAgent": "agents",
    "CONTROLLERS": "baselines",
    "ControllerAgent": "baselines",
    "ControllerSpec": "baselines",
    "make_controller_agents": "baselines",
    "EvalRequest": "experiment",
    "RequestError": "experiment",
    "resolve": "experiment",
    "PRESETS": "grid",
    "Grid": "grid",
    "parse_axis": "grid",
    "parse_grid": "grid",
    "episode_metrics": "metrics",
    "evaluate_trajectories": "metrics",
    "summarize": "metrics",
    "plot_results": "runner",
    "report": "runner",
    "run_plan": "runner",
}

__all__ = [
    "CONTROLLERS",
    "PRESETS",
    "Agent",
    "ControllerAgent",
    "ControllerSpec",
    "EvalRequest",
    "Grid",
    "ObsNormalizer",
    "PPOAgent",
    "RequestError",
    "Trajectories",
    "compare",
    "episode_metrics",
    "evaluate_trajectories",
    "make_controller_agents",
    "make_env",
    "parse_axis",
    "parse_grid",
    "plot_results",
    "report",
    "resolve",
    "rollout",
    "run_plan",
    "summarize",
]


def __getattr__(name: str) -> Any:
    """The public name ``name`` from its submodule, imported now (then cached here)."""
    if name not in _WHERE:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{_WHERE[name]}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
