"""Helpers of the export tests (test_export.py, test_c_export.py): tiny trained runs, a policy's
rollout observations and edited copies of a run's model (the shared ``hover_run`` fixture is in
conftest.py)."""

from __future__ import annotations

import shutil
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

TINY = [
    "train.num_envs=4",
    "ppo.n_steps=64",
    "ppo.batch_size=64",
    "ppo.n_epochs=2",
    "train.checkpoint_freq=0",
    "train.tensorboard=false",
    "train.eval_episodes=4",
]


def tiny_run(out: Path, extra: Sequence[str] = (), steps: int = 2048) -> Path:
    """A hover run directory (model.zip, vecnormalize.pkl, config.yaml, best/) of ``steps``."""
    from quadgym.training import load_train_config, train

    cfg = load_train_config(
        "hover_ppo",
        [*TINY, f"train.total_timesteps={steps}", f"train.eval_freq={steps // 2}", *extra],
    )
    train(cfg, run_dir=out, progress_bar=False, log=None)
    return out


def rollout_observations(agent, n_envs: int = 100, steps: int = 10) -> np.ndarray:
    """``n_envs * steps`` raw observations of the policy flying (autoreset on)."""
    from quadgym.envs import QuadVectorEnv

    env = QuadVectorEnv(num_envs=n_envs, config=agent.task_config)
    obs, _ = env.reset(seed=11)
    out = []
    for _ in range(steps):
        out.append(obs)
        obs, *_ = env.step(agent.act(obs, env))
    return np.concatenate(out)


def edit_model(run: Path, edit: Callable, copy_to: Path | None = None) -> Path:
    """``run`` (or a copy of it made at ``copy_to``) with ``edit(model)`` applied to its PPO
    model.zip under ``torch.no_grad`` and saved again; returns the edited run directory."""
    import torch
    from stable_baselines3 import PPO

    if copy_to is not None:
        run = Path(shutil.copytree(run, copy_to))
    model = PPO.load(str(run / "model.zip"), device="cpu")
    with torch.no_grad():
        edit(model)
    model.save(str(run / "model.zip"))
    return run


def push_actions_out(model) -> None:
    """Mean actions beyond [-1, 1] (a0 > 1, a1 < -1): what the exported clipping must catch."""
    import torch

    model.policy.action_net.bias += torch.tensor([3.0, -3.0, 0.0, 0.0])
