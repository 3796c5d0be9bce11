"""The config a resumed run trains with: its stored config.yaml plus what a resume applies."""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from quadgym.config import ConfigError, deep_merge, load_yaml, to_dict
from quadgym.runs.provenance import RESUMABLE, unresumable
from quadgym.training.settings import TrainConfig, build_train_config


def resume_config(run_dir: str | os.PathLike, overrides: Mapping[str, Any]) -> TrainConfig:
    """The stored ``config.yaml`` of a run with the overrides a resume applies
    (:data:`~quadgym.runs.provenance.RESUMABLE`); any other change is refused, naming it."""
    run_dir = Path(run_dir)
    path = run_dir / "config.yaml"
    if not run_dir.is_dir():
        raise ConfigError(f"--resume {run_dir}: no such run directory")
    if not path.is_file():
        raise ConfigError(
            f"--resume {run_dir}: no config.yaml there (not a quadgym run, or its set-up never "
            "finished: start it afresh with --run-dir)"
        )
    stored = build_train_config(load_yaml(path))
    cfg = build_train_config(deep_merge(to_dict(stored), overrides))
    changed = unresumable(to_dict(stored), to_dict(cfg))
    if changed:
        key, old, new = changed[0]
        raise ConfigError(
            f"{key}: a resume cannot change it ({old!r} -> {new!r}: the run was "
            f"trained with {old!r}); a resume changes only {', '.join(RESUMABLE)}",
            key,
        )
    return cfg
