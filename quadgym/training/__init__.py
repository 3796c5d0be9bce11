"""PPO training of a quadgym task, in four parts.

* :mod:`~quadgym.training.settings` - the train config schema (``env``/``ppo``/``train``);
* :mod:`~quadgym.training.resume` - the config a resumed run trains with;
* :mod:`~quadgym.training.callbacks` - periodic evaluation (the one rollout of
  :mod:`quadgym.evaluation`), checkpoints, a clean stop;
* :mod:`~quadgym.training.loop` - :func:`train`, top to bottom.

The run directory it writes is :mod:`quadgym.runs` (shared with evaluation and export; its
names are re-exported here for ``train()`` callers); the contract and the interruption
guarantees are in ``docs/runs.md``.
"""

from quadgym.runs.provenance import RESUMABLE
from quadgym.runs.rundir import (
    RunDirError,
    RunLock,
    atomic_save_model,
    atomic_save_vecnormalize,
    find_resume_point,
    has_saved_model,
    latest_model,
    new_run_dir,
    saved_num_timesteps,
    write_json,
)
from quadgym.training.loop import Interrupted, TrainResult, exit_code, make_vec_env, train
from quadgym.training.policy import ACTIVATIONS, NetArchConfig, PolicyKwargsConfig
from quadgym.training.resume import resume_config
from quadgym.training.settings import (
    DEFAULT_CONFIG,
    PPOConfig,
    TrainConfig,
    TrainSettings,
    build_train_config,
    load_train_config,
    make_schedule,
)

__all__ = [
    "ACTIVATIONS",
    "DEFAULT_CONFIG",
    "RESUMABLE",
    "Interrupted",
    "NetArchConfig",
    "PPOConfig",
    "PolicyKwargsConfig",
    "RunDirError",
    "RunLock",
    "TrainConfig",
    "TrainResult",
    "TrainSettings",
    "atomic_save_model",
    "atomic_save_vecnormalize",
    "build_train_config",
    "exit_code",
    "find_resume_point",
    "has_saved_model",
    "latest_model",
    "load_train_config",
    "make_schedule",
    "make_vec_env",
    "new_run_dir",
    "resume_config",
    "saved_num_timesteps",
    "train",
    "write_json",
]
