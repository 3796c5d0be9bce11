"""The run's PPO model: a new one (:func:`new_model`, warm-started with ``train.init_from``),
one loaded at a resume point (:func:`load_model`), and where it writes its log
(:func:`set_output`)."""

from __future__ import annotations

import sys
from pathlib import Path

from quadgym.runs.rundir import RunDirError, load_vecnormalize
from quadgym.training.settings import TrainConfig, TrainSettings
from quadgym.training.warmstart import WarmStart, apply_warm_start


def algorithm(cfg: TrainConfig):
    """SB3's PPO, or :class:`~quadgym.training.rollouts.AsyncPPO` with
    ``train.async_collection`` (the same update on rollouts from a second process)."""
    if cfg.train.async_collection:
        from quadgym.training.rollouts import AsyncPPO

        return AsyncPPO
    from stable_baselines3 import PPO

    return PPO


def new_model(cfg: TrainConfig, train_env, run_dir: Path, warm: WarmStart | None, log):
    """A fresh PPO on ``train_env``; with ``warm`` its policy and statistics from the source."""
    t = cfg.train
    model = algorithm(cfg)(
        env=train_env,
        tensorboard_log=str(run_dir / "tb") if t.tensorboard else None,
        seed=t.seed,
        device=t.device,
        verbose=t.verbose,
        **cfg.ppo.to_sb3(),
    )
    if warm is not None:
        apply_warm_start(model, train_env, warm)
        log(f"policy and normalization from {warm.source} (train.init_from)")
    return model


def load_model(cfg: TrainConfig, point, train_env, run_dir: Path, allow_missing_vecnormalize):
    """PPO.load the resume point on ``train_env`` (its VecNormalize statistics restored)."""
    t = cfg.train
    if point.vecnormalize is not None:
        loaded = load_vecnormalize(point.vecnormalize, train_env.venv)
        loaded.training, loaded.norm_reward = True, t.normalize_reward
        train_env = loaded
    elif t.normalize_obs and not allow_missing_vecnormalize:
        raise RunDirError(
            f"{point.expected_vecnormalize} is missing: {point.model.name} was trained on "
            "normalized observations (train.normalize_obs: true) and would act on different "
            "inputs with fresh statistics; restore the file, or allow new statistics with "
            "--allow-missing-vecnormalize"
        )
    train_env.seed(t.seed + point.timesteps)  # fresh episodes, still reproducible
    try:
        return algorithm(cfg).load(
            str(point.model),
            env=train_env,
            device=t.device,
            tensorboard_log=str(run_dir / "tb") if t.tensorboard else None,
        )
    except Exception as exc:  # a damaged or foreign zip raises anything
        raise RunDirError(
            f"{point.model}: cannot load the model ({type(exc).__name__}: {exc})"
        ) from None


def set_output(model, t: TrainSettings) -> None:
    """``train.verbose`` on ``model``; without TensorBoard a logger that writes no files (SB3's
    own would make an empty ``$TMPDIR/SB3-<date>`` folder per run)."""
    model.verbose = t.verbose
    if t.tensorboard:
        return
    from stable_baselines3.common.logger import HumanOutputFormat, Logger

    formats = [HumanOutputFormat(sys.stdout)] if t.verbose else []
    model.set_logger(Logger(folder=None, output_formats=formats))


__all__ = ["load_model", "new_model", "set_output"]
