"""Set-ups several test files share: a calm start, the smallest quadgym-train run on the command
line and the files a finished run directory holds."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

from quadgym.tasks.sections import InitConfig

# A start exactly at rest on the first target: every range of the ``init`` section 0.
CALM = {f.name: 0.0 for f in dataclasses.fields(InitConfig)}

# The smallest PPO run of quadgym-train: 4 envs, one epoch of 32-step rollouts, 0.5 s episodes,
# an 8-unit policy.
TINY_TRAIN = {
    "train.num_envs": 4,
    "ppo.n_steps": 32,
    "ppo.batch_size": 32,
    "ppo.n_epochs": 1,
    "train.eval_episodes": 4,
    "env.episode_s": 0.5,
    "ppo.policy_kwargs.net_arch": "[8]",
}

# What a finished training run directory holds (docs/runs.md; quadgym/runs/rundir.py).
RUN_FILES = [
    "config.yaml",
    "model.zip",
    "vecnormalize.pkl",
    "checkpoints",
    "tb",
    "best/best_model.zip",
    "best/vecnormalize.pkl",
    "summary.json",
    "evaluations.json",
]


def tiny_train_args(changes: Mapping[str, Any]) -> list[str]:
    """``["--set", "key=value", ...]`` of :data:`TINY_TRAIN` with ``changes`` (dotted keys)."""
    return ["--set", *(f"{key}={value}" for key, value in {**TINY_TRAIN, **changes}.items())]
