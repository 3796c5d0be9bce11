"""The run directory: layout, exclusive lock, atomic saves, the newest intact model, resume.

Layout (a contract with ``quadgym-evaluate``; see ``docs/runs.md``)::

    run.lock             flock'ed by the process that trains in the directory (holds its pid)
    config.yaml          the resolved config, written once set-up has succeeded
    model.zip            the final (or interrupted) model, ``PPO.load``-able
    vecnormalize.pkl     its observation/reward normalization, ``VecNormalize.load``-able
    checkpoints/         rl_model_<steps>_steps.zip + rl_model_vecnormalize_<steps>_steps.pkl
    tb/                  TensorBoard logs (PPO_1/)
    best/                best_model.zip, vecnormalize.pkl and best.json (its evaluation row)
    summary.json         see :mod:`quadgym.training.loop`
    evaluations.json     every periodic evaluation row so far (rewritten at each one)

A directory *holds a run* once it has a saved model (``model.zip``, a checkpoint or
``best/best_model.zip``); one without
(set-up failed, or killed before the first save) may be started again or resumed from scratch.
"""

from __future__ import annotations

import contextlib
import fcntl
import io
import json
import os
import pickle
import re
import time
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from quadgym.files import atomic_write_bytes, atomic_write_text, unique_dir

LOCK_FILE = "run.lock"
EVALUATIONS = "evaluations.json"
_CKPT = re.compile(r"rl_model_(\d+)_steps\.zip")


class RunDirError(Exception):
    """A run directory cannot be used as asked (in use, not a run, corrupt files, ...)."""


# ---------------------------------------------------------------------------------- saves
def atomic_save_model(model, path: str | os.PathLike) -> None:
    """``model.save`` to ``path`` atomically (serialized in memory, then temp file + rename)."""
    buf = io.BytesIO()
    model.save(buf)
    atomic_write_bytes(path, buf.getvalue())


def atomic_save_vecnormalize(vecnorm, path: str | os.PathLike) -> None:
    """``VecNormalize.save`` to ``path`` atomically (same pickle, loadable by ``load``)."""
    atomic_write_bytes(path, pickle.dumps(vecnorm))


def write_json(path: str | os.PathLike, obj: Any) -> None:
    """Atomic pretty JSON."""
    atomic_write_text(path, json.dumps(obj, indent=2, default=_json_default) + "\n")


def read_json(path: str | os.PathLike) -> dict[str, Any]:
    """A JSON object from ``path``; {} if it is missing or unreadable (never raises)."""
    with contextlib.suppress(OSError, ValueError):
        data = json.loads(Path(path).read_text())
        if isinstance(data, dict):
            return data
    return {}


def _json_default(obj):
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(f"not JSON serializable: {type(obj)}")


def saved_num_timesteps(model_zip: str | os.PathLike) -> int:
    """``num_timesteps`` stored in an SB3 zip (read from its ``data`` JSON, no model load)."""
    with zipfile.ZipFile(model_zip) as zf:
        return int(json.loads(zf.read("data"))["num_timesteps"])


def check_model_zip(path: str | os.PathLike) -> str | None:
    """None if ``path`` is an intact SB3 zip (CRCs checked), else why not (one phrase)."""
    try:
        with zipfile.ZipFile(path) as zf:
            bad = zf.testzip()
            if bad is not None:
                return f"member {bad} fails its CRC check"
            names = set(zf.namelist())
            if not {"data", "policy.pth"} <= names:
                return "not an SB3 model (no data/policy.pth inside)"
            int(json.loads(zf.read("data"))["num_timesteps"])
    except (OSError, zipfile.BadZipFile, EOFError) as exc:
        return f"truncated or not a zip file ({exc})"
    except (KeyError, ValueError, TypeError) as exc:
        return f"its data entry is unreadable ({exc!r})"
    return None


# ---------------------------------------------------------------------------------- lock
class RunLock:
    """Exclusive ``fcntl.flock`` on ``<run_dir>/run.lock`` for the life of a run.

    The kernel drops the lock when the holder dies (even by SIGKILL), so a stale file never
    blocks. The file is kept (removing it would race with a process opening it).
    """

    def __init__(self, run_dir: str | os.PathLike) -> None:
        self.run_dir = Path(run_dir)
        self.path = self.run_dir / LOCK_FILE
        self._fd: int | None = None

    def acquire(self) -> RunLock:
        """Take the lock or raise RunDirError naming the holder's pid."""
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 64, 0).decode(errors="replace").strip() or "?"
            os.close(fd)
            raise RunDirError(f"run {self.run_dir} is in use by pid {holder}") from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        self._fd = fd
        return self

    def release(self) -> None:
        """Drop the lock (idempotent)."""
        if self._fd is not None:
            fcntl.flock(self._fd, fcntl.LOCK_UN)
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> RunLock:
        return self.acquire() if self._fd is None else self

    def __exit__(self, *exc) -> None:
        self.release()


def new_run_dir(cfg, when: float | None = None, create: bool = True) -> Path:
    """``<run_root>/<task>__ppo__<seed>__<YYYYmmdd-HHMMSS>`` (``-2``... if taken), created."""
    stamp = time.strftime("%Y%m%d-%H%M%S", time.localtime(when))
    base = Path(cfg.train.run_root) / f"{cfg.env.task}__ppo__{cfg.train.seed}__{stamp}"
    return unique_dir(base, create)


# ---------------------------------------------------------------------------------- resume
@dataclass(frozen=True)
class ResumePoint:
    """The newest intact saved model of a run and what was skipped on the way."""

    model: Path
    vecnormalize: Path | None
    timesteps: int
    skipped: list[tuple[Path, str]] = field(default_factory=list)
    expected_vecnormalize: Path | None = None  # where the statistics belong (even if missing)


def _candidates(run_dir: Path) -> list[tuple[int, int, Path, Path]]:
    """(steps or -1 if unreadable, tie rank, zip, vecnormalize) of every saved model.

    ``model.zip`` wins a tie, then a checkpoint, then ``best/best_model.zip`` (a full save
    too: a run killed after its first evaluation but before its first checkpoint resumes
    from it).
    """
    out = []
    for rank, zp in ((2, run_dir / "model.zip"), (0, run_dir / "best" / "best_model.zip")):
        if zp.is_file():
            try:
                steps = saved_num_timesteps(zp)
            except Exception:  # any damage: judged by check_model_zip later
                steps = -1
            out.append((steps, rank, zp, zp.with_name("vecnormalize.pkl")))
    for zp in (run_dir / "checkpoints").glob("rl_model_*_steps.zip"):
        m = _CKPT.fullmatch(zp.name)
        if m:
            steps = int(m.group(1))
            out.append((steps, 1, zp, zp.with_name(f"rl_model_vecnormalize_{steps}_steps.pkl")))
    return out


def has_saved_model(run_dir: str | os.PathLike) -> bool:
    """True once the directory holds a saved model (model.zip, a checkpoint or best/)."""
    return bool(_candidates(Path(run_dir)))


def find_resume_point(run_dir: str | os.PathLike) -> ResumePoint | None:
    """The newest intact model (most timesteps; ties: model.zip); None if none was saved.

    A damaged file (e.g. a truncated ``model.zip``) is skipped and reported in ``skipped``;
    if every saved model is damaged, RunDirError names them.
    """
    run_dir = Path(run_dir)
    cands = sorted(_candidates(run_dir), key=lambda c: (c[0], c[1]), reverse=True)
    if not cands:
        return None
    # An unreadable zip has unknown steps: it may be the newest, so it is always reported.
    skipped = [(zp, check_model_zip(zp) or "unreadable") for steps, _, zp, _ in cands if steps < 0]
    for steps, _, zp, vn in (c for c in cands if c[0] >= 0):
        why = check_model_zip(zp)
        if why is None:
            return ResumePoint(zp, vn if vn.is_file() else None, steps, skipped, vn)
        skipped.append((zp, why))
    detail = "; ".join(f"{p} is corrupt: {why}" for p, why in skipped)
    raise RunDirError(f"{detail}; no intact checkpoint to fall back on")


def latest_model(run_dir: str | os.PathLike) -> tuple[Path, Path | None, int]:
    """The newest intact model of a run: ``(model_zip, vecnormalize_pkl or None, timesteps)``.

    Candidates are ``model.zip`` (+ ``vecnormalize.pkl``), every checkpoint
    ``checkpoints/rl_model_<steps>_steps.zip`` (+ ``rl_model_vecnormalize_<steps>_steps.pkl``)
    and ``best/best_model.zip`` (+ ``best/vecnormalize.pkl``); the one with the most timesteps
    wins (ties: model.zip, then a checkpoint); damaged files are skipped.
    """
    point = find_resume_point(run_dir)
    if point is None:
        raise FileNotFoundError(f"{run_dir}: no model.zip and no checkpoints/ to resume from")
    return point.model, point.vecnormalize, point.timesteps


def load_vecnormalize(path: Path, venv):
    """``VecNormalize.load(path, venv)``; a damaged or mismatching file raises RunDirError."""
    from stable_baselines3.common.vec_env import VecNormalize

    try:
        vn = VecNormalize.load(str(path), venv)
    except Exception as exc:  # unpickling raises anything
        raise RunDirError(
            f"{path} is corrupt (cannot unpickle the normalization statistics: "
            f"{type(exc).__name__}: {exc})"
        ) from None
    if not isinstance(vn, VecNormalize):
        raise RunDirError(f"{path} is corrupt: it holds a {type(vn).__name__}, not VecNormalize")
    rms = getattr(vn, "obs_rms", None)
    shape = venv.observation_space.shape
    if vn.norm_obs and getattr(rms, "mean", np.zeros(0)).shape != shape:
        raise RunDirError(
            f"{path}: statistics of shape {getattr(rms, 'mean', None).shape} do not match "
            f"the observation shape {shape}"
        )
    return vn


def clear_unsaved_attempt(run_dir: Path) -> list[str]:
    """Remove what an attempt that never saved a model left (best/, summary.json,
    evaluations.json, tb/);
    ``config.yaml`` is rewritten by the new attempt."""
    import shutil

    removed = []
    for name in ("summary.json", EVALUATIONS):
        if (run_dir / name).is_file():
            (run_dir / name).unlink()
            removed.append(name)
    for name in ("best", "tb"):
        if (run_dir / name).is_dir():
            shutil.rmtree(run_dir / name)
            removed.append(f"{name}/")
    return removed


__all__ = [
    "EVALUATIONS",
    "LOCK_FILE",
    "ResumePoint",
    "RunDirError",
    "RunLock",
    "atomic_save_model",
    "atomic_save_vecnormalize",
    "check_model_zip",
    "clear_unsaved_attempt",
    "find_resume_point",
    "has_saved_model",
    "latest_model",
    "load_vecnormalize",
    "new_run_dir",
    "read_json",
    "saved_num_timesteps",
    "write_json",
]
