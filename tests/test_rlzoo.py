"""rl-zoo3 trains quadgym/Hover-v0 from the shipped configs/rlzoo/ppo.yml (tiny budget)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import yaml

from quadgym.config import CONFIG_DIR, load_yaml
from quadgym.evaluation import PPOAgent, rollout
from quadgym.evaluation.agents import ObsNormalizer
from quadgym.training import load_train_config

ROOT = Path(__file__).resolve().parents[1]
ZOO_CONFIG = Path("configs") / "rlzoo" / "ppo.yml"  # as the docs write it, from the clone root


def zoo_hyperparams() -> dict:
    return yaml.safe_load((ROOT / ZOO_CONFIG).read_text())["quadgym/Hover-v0"]


def test_zoo_config_is_packaged_and_mirrors_hover_ppo():
    assert (ROOT / ZOO_CONFIG).resolve() == (CONFIG_DIR / "rlzoo" / "ppo.yml").resolve()
    zoo = zoo_hyperparams()
    cfg = load_train_config("hover_ppo")
    ppo = load_yaml(CONFIG_DIR / "hover_ppo.yaml")["ppo"]
    for key in (
        "batch_size",
        "n_epochs",
        "gamma",
        "gae_lambda",
        "clip_range",
        "ent_coef",
        "vf_coef",
        "max_grad_norm",
    ):
        assert zoo[key] == ppo[key], key
    assert float(zoo["learning_rate"].removeprefix("lin_")) == float(
        ppo["learning_rate"].removeprefix("lin_")
    )
    # Same transitions per update: rl-zoo3's n_envs x n_steps = hover_ppo's envs x steps.
    assert zoo["n_envs"] * zoo["n_steps"] == cfg.train.num_envs * cfg.ppo.n_steps
    norm = eval(zoo["normalize"])  # rl-zoo3 evaluates this string the same way
    assert norm["norm_obs"] is cfg.train.normalize_obs and norm["clip_obs"] == cfg.train.clip_obs
    assert "log_std_init=-1.0" in zoo["policy_kwargs"] and "nn.Tanh" in zoo["policy_kwargs"]
    import torch.nn as nn

    kwargs = eval(zoo["policy_kwargs"], {"nn": nn})  # as rl-zoo3 evaluates it
    assert kwargs["optimizer_kwargs"] == cfg.ppo.policy_kwargs.to_sb3()["optimizer_kwargs"]


def test_rl_zoo3_trains_and_saves_a_loadable_model(tmp_path):
    cmd = [
        sys.executable,
        "-m",
        "rl_zoo3.train",
        "--algo",
        "ppo",
        "--env",
        "quadgym/Hover-v0",
        "--gym-packages",
        "quadgym",
        "--conf-file",
        str(ZOO_CONFIG),
        "-n",
        "2000",
        "--hyperparams",
        "n_envs:2",
        "n_steps:64",
        "batch_size:64",
        "--log-folder",
        str(tmp_path / "logs"),
        "--seed",
        "0",
        "--eval-freq",
        "-1",
        "--device",
        "cpu",
    ]
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=180)
    assert proc.returncode == 0, proc.stderr[-3000:]
    exp = tmp_path / "logs" / "ppo" / "quadgym-Hover-v0_1"
    model = exp / "quadgym-Hover-v0.zip"
    stats = exp / "quadgym-Hover-v0" / "vecnormalize.pkl"
    assert model.is_file() and stats.is_file()
    # rl-zoo3 dumps the hyperparameters it used as a tagged OrderedDict (our own file).
    used = yaml.load((exp / "quadgym-Hover-v0" / "config.yml").read_text(), yaml.UnsafeLoader)
    assert used["n_envs"] == 2 and used["n_steps"] == 64 and used["gae_lambda"] == 0.98

    # The zoo's model and statistics fly in quadgym's evaluation like a quadgym-train run.
    from stable_baselines3 import PPO

    from quadgym.envs import load_task_config

    ppo = PPO.load(str(model), device="cpu")
    assert ppo.num_timesteps >= 2000
    agent = PPOAgent(ppo, ObsNormalizer.from_pickle(stats), load_task_config("hover"), "zoo")
    traj = rollout(agent, load_task_config("hover", episode_s=0.2), episodes=4, seed=0)
    assert traj.actions.shape == (10, 4, 4) and np.isfinite(traj.position).all()
