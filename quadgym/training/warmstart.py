"""Warm starts: a new run whose policy begins as another run's (``train.init_from``).

``train.init_from`` names a run directory (its ``model.zip``; ``RUN/best`` for its best
model) or a ``.zip`` model. The new run's policy and value networks start from its weights
and its observation and return normalization from the source's ``vecnormalize.pkl`` (and
keep updating); the optimizer, the step count, the schedules and the run directory are new,
and the run's own ``ppo`` and ``env`` sections apply. The source must share the observation
and action shapes and the network (``net_arch``, ``activation_fn``) with the new run: checked
by :func:`load_warm_start` before the run directory is made, one line naming
``train.init_from``. E.g. a swap policy trained with 4 drones starting the 8-drone swap
(docs/fleets.md): with the same ``fleet.neighbours`` each drone observes the same layout.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from quadgym.config import ConfigError, check
from quadgym.runs.files import resolve_run

KEY = "train.init_from"


@dataclass(frozen=True)
class WarmStart:
    """What a run takes from its source: weights, normalization and where they came from."""

    source: Path
    policy_state: dict[str, Any]
    normalization: Any | None  # the source's VecNormalize (unpickled), None without one


def _network(policy_kwargs: dict[str, Any]) -> tuple[Any, Any]:
    """``(net_arch, activation name)`` of SB3 policy kwargs (SB3's defaults where absent)."""
    activation = policy_kwargs.get("activation_fn")
    return policy_kwargs.get("net_arch"), getattr(activation, "__name__", activation)


def load_warm_start(source: str, train_env, policy_kwargs: dict[str, Any]) -> WarmStart:
    """The weights and statistics of ``source`` for a run on ``train_env`` (a VecNormalize)
    with SB3 ``policy_kwargs``; ConfigError naming ``train.init_from`` if they do not fit."""
    from stable_baselines3 import PPO

    from quadgym.runs.rundir import RunDirError, load_vecnormalize

    try:
        files = resolve_run(source)
        model = PPO.load(str(files.model), device="cpu")
    except FileNotFoundError as exc:
        raise ConfigError(f"{KEY}: {exc}", KEY) from None
    except Exception as exc:  # zipfile, pickle, torch: a corrupt or foreign model file
        raise ConfigError(
            f"{KEY}: cannot load {source} ({type(exc).__name__}: {exc})", KEY
        ) from None
    for what, space in (("observation", "observation_space"), ("action", "action_space")):
        ours, theirs = getattr(train_env, space).shape, getattr(model, space).shape
        check(theirs == ours, KEY, f"a policy of this run's {what} shape {ours}", theirs)
    ours, theirs = _network(policy_kwargs), _network(model.policy_kwargs)
    check(theirs == ours, KEY, f"a policy of this run's network {ours}", theirs)
    normalization = None
    if files.vecnormalize is not None:
        try:
            normalization = load_vecnormalize(files.vecnormalize, train_env.venv)
        except RunDirError as exc:
            raise ConfigError(f"{KEY}: {exc}", KEY) from None
    elif train_env.norm_obs:
        raise ConfigError(
            f"{KEY}: {files.run_dir} has no vecnormalize.pkl, so its policy's inputs are "
            "unknown; this run normalizes observations (train.normalize_obs)",
            KEY,
        )
    return WarmStart(files.model, model.policy.state_dict(), normalization)


def apply_warm_start(model, train_env, warm: WarmStart) -> None:
    """Load ``warm``'s weights into ``model``'s policy and its statistics into ``train_env``."""
    model.policy.load_state_dict(warm.policy_state)
    if warm.normalization is not None:
        train_env.obs_rms = copy.deepcopy(warm.normalization.obs_rms)
        train_env.ret_rms = copy.deepcopy(warm.normalization.ret_rms)


__all__ = ["WarmStart", "apply_warm_start", "load_warm_start"]
