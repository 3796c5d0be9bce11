"""Evaluation of controllers on quadgym tasks: agents, vectorized rollouts, metrics, plots.

``quadgym-evaluate`` (:mod:`quadgym.cli.evaluate`) is the command-line front end.
"""

from quadgym.evaluation.agents import Agent, LQRAgent, PPOAgent, make_lqr_agents, resolve_run
from quadgym.evaluation.metrics import episode_metrics, evaluate_trajectories, summarize
from quadgym.evaluation.rollout import Trajectories, compare, make_env, rollout

__all__ = [
    "Agent",
    "LQRAgent",
    "PPOAgent",
    "Trajectories",
    "compare",
    "episode_metrics",
    "evaluate_trajectories",
    "make_env",
    "make_lqr_agents",
    "resolve_run",
    "rollout",
    "summarize",
]
