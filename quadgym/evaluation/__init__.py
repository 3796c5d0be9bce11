"""Evaluation of controllers on quadgym tasks: agents, rollouts, metrics, grids, results, plots.

``quadgym-evaluate`` (:mod:`quadgym.cli.evaluate`) is the command-line front end; its whole
work is :func:`resolve` (an :class:`EvalRequest` into a checked plan), :func:`run_plan` and
:func:`report`. See docs/evaluation.md.
"""

from quadgym.evaluation.agents import Agent, ObsNormalizer, PPOAgent
from quadgym.evaluation.baselines import (
    CONTROLLERS,
    ControllerAgent,
    ControllerSpec,
    make_controller_agents,
)
from quadgym.evaluation.experiment import EvalRequest, RequestError, resolve
from quadgym.evaluation.grid import PRESETS, Grid, parse_axis, parse_grid
from quadgym.evaluation.metrics import episode_metrics, evaluate_trajectories, summarize
from quadgym.evaluation.rollout import Trajectories, compare, make_env, rollout
from quadgym.evaluation.runner import plot_results, report, run_plan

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
