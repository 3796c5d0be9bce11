"""The files of a run directory a reader needs: the model, its statistics and its config.

:func:`resolve_run` is how ``quadgym-evaluate --policy`` and ``quadgym-export`` find them
(the layout is in :mod:`quadgym.runs.rundir` and ``docs/runs.md``).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class RunFiles:
    """Files of one training run (the run-directory contract of ``quadgym-train``)."""

    run_dir: Path
    model: Path
    vecnormalize: Path | None
    config: Path | None
    best: bool


def resolve_run(path: str | Path, best: bool = False) -> RunFiles:
    """Locate model, normalization stats and config of a run.

    ``path`` may be the run directory (``model.zip``, or ``best/best_model.zip`` with
    ``best=True``), its ``best/`` subdirectory, or a ``.zip`` model file. ``config.yaml`` is
    looked up next to the model and one level up. Raises FileNotFoundError naming what is
    missing.
    """
    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(f"run directory {str(path)!r} does not exist")
    if p.is_file():
        if p.suffix != ".zip":
            raise FileNotFoundError(f"{str(path)!r} is neither a run directory nor a .zip model")
        model, model_dir = p, p.parent
        is_best = model_dir.name == "best"
    else:
        if best and p.name != "best":
            if not (p / "best").is_dir():
                raise FileNotFoundError(f"no best/ directory in run directory {str(path)!r}")
            p = p / "best"
        is_best = p.name == "best"
        names = ("best_model.zip", "model.zip") if is_best else ("model.zip",)
        found = [p / n for n in names if (p / n).is_file()]
        if not found:
            what = "best/best_model.zip" if best else "model.zip"
            raise FileNotFoundError(f"no {what} in run directory {str(path)!r}")
        model, model_dir = found[0], p
    run_dir = model_dir.parent if is_best else model_dir
    vecnorm = model_dir / "vecnormalize.pkl"
    if not vecnorm.is_file():
        vecnorm = None
        if is_best and (run_dir / "vecnormalize.pkl").is_file():
            vecnorm = run_dir / "vecnormalize.pkl"
            warnings.warn(
                f"{model_dir} has no vecnormalize.pkl; using the final statistics {vecnorm}",
                stacklevel=2,
            )
    config = next(
        (d / "config.yaml" for d in (model_dir, run_dir) if (d / "config.yaml").is_file()), None
    )
    return RunFiles(run_dir, model, vecnorm, config, is_best)
