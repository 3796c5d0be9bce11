"""What a run directory promises: its config.yaml describes its model, by value.

* :func:`config_record`: the resolved config, as ``config.yaml`` stores it and as every saved
  ``model.zip`` carries it (``quadgym_config`` in SB3's ``data``), vehicle included;
* :data:`RESUMABLE`: the settings a resume really applies;
  :func:`quadgym.training.resume.resume_config` refuses any other change, naming it (it would
  be recorded in config.yaml and not take effect);
* :func:`check_config_matches_model`: a config.yaml that disagrees with its model (edited by
  hand) is refused by resume, evaluate and export alike.
"""

from __future__ import annotations

import json
import os
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from quadgym.config import to_dict
from quadgym.runs.rundir import RunDirError

# What a resume really applies (docs/runs.md "Resume"); any other change of a run's config
# would be recorded in config.yaml but not take effect (the saved model, its normalization
# statistics, the vehicle and the task stay), so it is refused.
RESUMABLE = (
    "train.total_timesteps",
    "train.eval_freq",
    "train.eval_episodes",
    "train.eval_seed",
    "train.checkpoint_freq",
    "train.normalize_reward",
    "train.torch_threads",
    "train.update_threads",
    "train.async_collection",
    "train.device",
    "train.progress_bar",
    "train.tensorboard",
    "train.verbose",
)


def differences(old: Any, new: Any, prefix: str = "") -> list[tuple[str, Any, Any]]:
    """``(dotted key, old, new)`` of every leaf where two plain config dicts differ.

    A key ``old`` lacks is an option added after ``old`` was recorded: not a difference (an
    option is added with the default that keeps the earlier behaviour, so a model trained
    before it stays resumable, evaluable and exportable).
    """
    if isinstance(old, Mapping) and isinstance(new, Mapping):
        out = []
        for key in dict.fromkeys([*old, *new]):
            if key not in old:
                continue
            dotted = f"{prefix}.{key}" if prefix else str(key)
            out += differences(old.get(key), new.get(key), dotted)
        return out
    if isinstance(old, (list, tuple)) and isinstance(new, (list, tuple)):
        old, new = list(old), list(new)
    return [] if old == new else [(prefix, old, new)]


def unresumable(old: Mapping[str, Any], new: Mapping[str, Any]) -> list[tuple[str, Any, Any]]:
    """The differences of two config dicts that a resume does not apply."""
    return [d for d in differences(old, new) if d[0] not in RESUMABLE]


def config_record(cfg) -> dict[str, Any]:
    """The resolved config as config.yaml and every saved model record it (by value)."""
    data = to_dict(cfg)
    if not data["curriculum"]:  # written only when there is one
        del data["curriculum"]
    return data


def saved_config(model_zip: str | os.PathLike) -> dict[str, Any] | None:
    """The train config a model was saved with (``quadgym_config`` in its ``data`` JSON, set
    by :func:`quadgym.training.train`), or None for a model saved without one."""
    with zipfile.ZipFile(model_zip) as zf:
        value = json.loads(zf.read("data")).get("quadgym_config")
    return value if isinstance(value, dict) else None


def check_config_matches_model(config: Mapping[str, Any], model_zip, where: str) -> None:
    """Raise RunDirError if ``config`` (a run's config.yaml, as a plain dict) differs from
    the config ``model_zip`` was trained with, other than in what a resume may change."""
    try:
        saved = saved_config(model_zip)
    except (OSError, KeyError, ValueError, zipfile.BadZipFile):
        return  # a damaged zip is reported by whoever loads it
    if saved is None:
        return
    changed = unresumable(saved, dict(config))
    if changed:
        key, old, new = changed[0]
        raise RunDirError(
            f"{where}: {key} is {new!r} but {Path(model_zip).name} was trained with {old!r} "
            "(was config.yaml edited?); restore it: a run's config.yaml must describe its model"
        )
