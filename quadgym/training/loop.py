"""The training loop: :func:`train` reads top to bottom (set up, lock, load or create, learn, save).

``summary.json``: ``timesteps`` (trained so far), ``total_timesteps`` (the target),
``wall_time_s`` (all segments: set-up, training, periodic evaluation;
``wall_time_is_lower_bound`` when a damaged summary.json lost the earlier segments' exact
figure), ``steps_per_s`` (last segment), ``eval_time_s``, ``interrupted``,
``interrupted_by`` (``SIGINT``/``SIGTERM`` or null), ``resumed_from_timesteps`` (null on a
fresh run), ``stopped_early_at`` (the timesteps at which ``on_eval`` stopped training, e.g.
ASHA in a sweep; else null), ``final_eval`` (the final model, deterministic,
``train.eval_episodes`` episodes on the eval seed: ``episodes``, ``success_rate``,
``final_error_mean_m``, ``final_error_median_m``, ``mean_reward``, ``std_reward``,
``mean_length``), ``best`` (the evaluation row of ``best/best_model.zip``) and
``evaluations`` (one row per periodic evaluation: ``timesteps``, ``wall_time_s`` (at its end),
``train_time_s`` (when it started, the earlier evaluations of the segment left out: the time
it took to train that policy),
``success_rate``, ``mean_reward``, ``final_error_mean_m``, ``final_error_median_m``; the
names of :mod:`quadgym.evaluation.metrics`), plus ``task``, ``algo``, ``seed``.
``evaluations.json`` (``{"evaluations": [...]}``) is rewritten at every periodic evaluation,
so a SIGKILL loses no row; a resume continues it.

Interruptions (``docs/runs.md``): SIGINT and SIGTERM stop training after the current step and
save like the end of a run; a second SIGINT stops at once (and still saves). Before training
starts either signal raises :class:`Interrupted` (a ``KeyboardInterrupt``); nothing but
``run.lock`` has been written by then. Handlers are installed only in the main thread.
"""

from __future__ import annotations

import errno
import os
import signal
import time
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from quadgym.config import check_writable, dump_yaml
from quadgym.files import atomic_write_text
from quadgym.runs.provenance import check_config_matches_model, config_record
from quadgym.runs.rundir import (
    EVALUATIONS,
    RunDirError,
    RunLock,
    clear_unsaved_attempt,
    find_resume_point,
    has_saved_model,
    new_run_dir,
    read_json,
    write_json,
)
from quadgym.training import segment
from quadgym.training.model import load_model, new_model, set_output
from quadgym.training.settings import TrainConfig
from quadgym.training.signals import Interrupted, StopSignals
from quadgym.training.warmstart import load_warm_start


@dataclass
class TrainResult:
    """What :func:`train` returns: the run directory, the summary dict and the model."""

    run_dir: Path
    summary: dict[str, Any]
    model: Any = None
    history: list[dict[str, Any]] = field(default_factory=list)


def make_vec_env(cfg: TrainConfig, num_envs: int, seed: int, training: bool = True):
    """``SB3VecEnv`` -> ``VecMonitor`` -> ``VecNormalize`` (eval: frozen stats, raw reward).

    A training env starts on the curriculum's first stage (a resume switches it, ``_set_up``);
    an eval env flies ``env``.
    """
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from quadgym.envs.sb3 import SB3VecEnv

    t = cfg.train
    task_cfg = cfg.env_at(0) if training else cfg.env
    venv = SB3VecEnv(num_envs=num_envs, task=cfg.env.task, config=task_cfg, vehicle=cfg.vehicle)
    venv.seed(seed)
    venv = VecMonitor(venv, info_keywords=("is_success", "final_error_m"))
    return VecNormalize(
        venv,
        training=training,
        norm_obs=t.normalize_obs,
        norm_reward=t.normalize_reward and training,
        clip_obs=t.clip_obs,
        clip_reward=t.clip_reward,
        gamma=cfg.ppo.gamma,
    )


def _open_run_dir(cfg: TrainConfig, run_dir, resume: bool) -> tuple[Path, RunLock]:
    """Create (if needed) and lock the run directory; refuse one that holds another run."""
    if run_dir is None:
        run_dir = new_run_dir(cfg)
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    lock = RunLock(run_dir).acquire()
    if not resume and has_saved_model(run_dir):
        lock.release()
        raise RunDirError(
            f"{run_dir} already holds a run (a saved model); continue it with --resume"
        )
    return run_dir, lock


@dataclass
class _Run:
    """A run being trained: its directory (locked), envs, model and what it resumes from."""

    dir: Path
    lock: RunLock
    train_env: Any
    eval_env: Any
    model: Any = None
    point: Any = None  # ResumePoint or None (a fresh start)
    prev: dict[str, Any] = field(default_factory=dict)  # the previous summary.json
    prev_rows: list[dict[str, Any]] = field(default_factory=list)  # its evaluations <= start
    best: dict[str, Any] | None = None
    steps0: int = 0  # model.num_timesteps when this segment's learn started
    stopped_early: int | None = None  # timesteps at which on_eval asked to stop
    collector: Any = None  # the rollout collector process (train.async_collection) or None
    exit_after_save: bool = False  # on_eval raised SystemExit: re-raised once saved

    @property
    def start(self) -> int:
        """Timesteps already trained (0 on a fresh start)."""
        return self.point.timesteps if self.point else 0

    @property
    def prev_wall_s(self) -> float:
        """Wall time of the earlier segments."""
        return float(self.prev.get("wall_time_s") or 0.0)

    def close(self) -> None:
        """Release the lock, end the collector and close the envs."""
        self.lock.release()
        if self.collector is not None:
            self.collector.close()
        self.train_env.close()
        self.eval_env.close()


def train(
    cfg: TrainConfig,
    run_dir: str | os.PathLike | None = None,
    resume: bool = False,
    progress_bar: bool | None = None,
    log=print,
    extra_callbacks: Iterable[Any] = (),
    on_eval=None,
    allow_missing_vecnormalize: bool = False,
) -> TrainResult:
    """Train (or, with ``resume``, continue) PPO on ``cfg``; writes the run directory.

    ``run_dir`` None creates ``<run_root>/<task>__ppo__<seed>__<stamp>``; with ``resume`` it is
    the run to continue from its newest intact model and its VecNormalize statistics until
    ``cfg.train.total_timesteps`` steps in total (a directory with no saved model yet starts
    from scratch). SIGINT/SIGTERM stop training cleanly: model, stats and summary
    (``interrupted: true``) are written, so the run can be resumed. ``on_eval(row)`` is called
    with every periodic evaluation row (the ``summary.json`` ``evaluations`` format); when it
    returns False (or raises SystemExit, as Ray Tune's ``tune.report`` does when a scheduler
    such as ASHA stops a trial) training stops there and the run is saved as usual, with
    ``stopped_early_at`` in the summary; the SystemExit is re-raised after the save.
    Raises RunDirError (in use, holds a run, unwritable, damaged files) before training.
    """
    t0 = time.perf_counter()  # wall time counts torch's import, set-up, training, evaluation
    import torch

    log = log or (lambda *_a, **_k: None)
    torch.set_num_threads(cfg.train.torch_threads)
    segment.check_resources(cfg)
    with StopSignals(log) as signals:
        run = _set_up(cfg, run_dir, resume, log, allow_missing_vecnormalize, _collector(cfg))
        try:
            signals.phase = "learn"
            eval_cb = _learn(cfg, run, t0, signals, log, extra_callbacks, on_eval, progress_bar)
            signals.phase = "save"
            summary = _save(cfg, run, t0, signals, eval_cb, resume, log)
        except OSError as exc:
            if exc.errno not in (errno.ENOSPC, errno.EDQUOT):
                raise
            raise segment.disk_full(run.dir, exc) from None
        finally:
            run.close()
    if run.exit_after_save:
        raise SystemExit(0)  # saved; now end as the caller (Ray Tune) asked
    return TrainResult(run.dir, summary, run.model, summary["evaluations"])


def _collector(cfg: TrainConfig):
    """With ``train.async_collection``, the collector process, started first so that its
    imports and envs overlap the set-up here (:mod:`quadgym.training.rollouts`)."""
    if not cfg.train.async_collection:
        return None
    from quadgym.training.rollouts import Collector

    return Collector(cfg)


def _set_up(cfg: TrainConfig, run_dir, resume: bool, log, allow_missing_vn: bool, collector):
    """Envs, lock, resume point, model; then config.yaml (nothing but run.lock before it).
    ``collector`` (or None) belongs to the run from here on (closed with it)."""
    from quadgym.evaluation.rollout import make_env

    t = cfg.train
    train_env = eval_env = None
    try:
        if run_dir is None and resume:
            raise ValueError("resume needs the run directory")
        check_writable(t.run_root if run_dir is None else run_dir, "run directory")
        # Set-up errors (a bad vehicle, ...) happen here, before the directory is touched.
        train_env = make_vec_env(cfg, t.num_envs, t.seed)
        eval_env = make_env(cfg.eval_env, t.eval_episodes, vehicle=cfg.vehicle)
        # a bad source fails before the run dir (a resume loads it only if it starts anew)
        warm = None if resume else _warm_start(cfg, train_env)
        run_dir, lock = _open_run_dir(cfg, run_dir, resume)
    except BaseException:
        for env in (train_env, eval_env, collector):
            if env is not None:
                env.close()
        raise
    run = _Run(run_dir, lock, train_env, eval_env, collector=collector)
    try:
        run.point = find_resume_point(run_dir) if resume else None
        for path, why in run.point.skipped if run.point else ():
            log(f"{path} is corrupt ({why}); falling back to {run.point.model}")
        if run.point is None and (removed := clear_unsaved_attempt(run_dir)):
            log(f"{run_dir}: no saved model yet; starting from scratch (removed {removed})")
        if run.point is not None:
            _resume(cfg, run, log, allow_missing_vn)
        else:  # a new run, or a resume with nothing saved yet: both start from init_from
            warm = warm or _warm_start(cfg, train_env)
            run.model = new_model(cfg, train_env, run_dir, warm, log)
        data = config_record(cfg)
        run.model.quadgym_config = data  # saved inside every model.zip (SB3 keeps attributes)
        set_output(run.model, t)
        text, path = dump_yaml(data), run_dir / "config.yaml"
        if not (path.is_file() and path.read_text() == text):  # a no-op resume keeps it
            atomic_write_text(path, text)
    except BaseException:
        run.close()
        raise
    return run


def _warm_start(cfg: TrainConfig, train_env):
    """``train.init_from``'s weights and statistics for ``train_env`` (None without it)."""
    source = cfg.train.init_from
    if source is None:
        return None
    return load_warm_start(source, train_env, cfg.ppo.to_sb3()["policy_kwargs"])


def _resume(cfg: TrainConfig, run: _Run, log, allow_missing_vn: bool) -> None:
    """Load the earlier segments' rows and summary, the model at ``run.point`` and the score
    of ``best/`` into ``run``; the training env moves to the curriculum stage in force."""
    run_dir = run.dir
    run.prev = read_json(run_dir / "summary.json")
    # evaluations.json has every row up to the last evaluation, even after a SIGKILL
    rows = read_json(run_dir / EVALUATIONS).get("evaluations") or run.prev.get("evaluations", [])
    run.prev_rows = [r for r in rows if r.get("timesteps", 0) <= run.start]
    if "wall_time_s" not in run.prev:
        run.prev = segment.recovered_summary(run_dir, run.prev_rows)
    check_config_matches_model(config_record(cfg), run.point.model, str(run_dir / "config.yaml"))
    run.model = load_model(cfg, run.point, run.train_env, run_dir, allow_missing_vn)
    run.best = segment.best_so_far(run_dir, run.prev, cfg, run.eval_env, log)
    log(f"resuming {run_dir} from {run.point.model.name} at {run.start} steps")
    if cfg.stage_at(run.start) != 0:  # built on stage 0, before any reset
        run.train_env.env_method("set_task_config", cfg.env_at(run.start))


def _learn(cfg, run: _Run, t0: float, signals, log, extra_callbacks, on_eval, progress_bar):
    """``model.learn`` up to ``total_timesteps``; returns the evaluation callback (or None)."""
    from quadgym.training import callbacks as cb

    t = cfg.train

    def report(row: dict[str, Any]) -> bool:
        log(segment.format_eval(row))
        write_json(run.dir / EVALUATIONS, {"evaluations": run.prev_rows + eval_cb.history})
        if on_eval is not None and on_eval(row) is False:
            run.stopped_early = int(row["timesteps"])
            return False
        return True

    eval_cb = None
    callbacks: list[Any] = [cb.StopWhen(lambda: signals.received is not None)]
    if t.eval_freq > 0:
        eval_cb = cb.PeriodicEval(
            cfg.eval_env,
            t.eval_freq,
            t.eval_episodes,
            t.resolved_eval_seed,
            run.dir / "best",
            t0 - run.prev_wall_s,
            report,
            run.best,
            run.eval_env,
        )
        callbacks.append(eval_cb)
    if t.checkpoint_freq > 0:
        callbacks.append(cb.PeriodicCheckpoint(t.checkpoint_freq, run.dir / "checkpoints"))
    if cfg.curriculum:
        callbacks.append(cb.Curriculum(cfg, log))
    if t.update_threads is not None and t.update_threads != t.torch_threads:
        callbacks.append(cb.UpdateThreads(t.torch_threads, t.update_threads))
    callbacks.extend(extra_callbacks)
    run.steps0 = run.model.num_timesteps
    if run.collector is not None:
        run.model.collector = run.collector
    segment.say_rounding(t.total_timesteps, run.start, cfg.ppo.n_steps * t.num_envs)
    if t.total_timesteps <= run.start:
        log(f"{run.dir}: already at {run.start} >= total_timesteps {t.total_timesteps}")
        return eval_cb
    try:
        run.model.learn(
            total_timesteps=t.total_timesteps - run.start,
            callback=callbacks,
            progress_bar=t.progress_bar if progress_bar is None else progress_bar,
            reset_num_timesteps=run.point is None,
            tb_log_name="PPO",
        )
    except KeyboardInterrupt as exc:  # a second Ctrl-C, or raised by a callback
        signals.received = signals.received or getattr(exc, "signum", signal.SIGINT)
    except SystemExit:  # raised by on_eval: Ray Tune ending a trial (ASHA) at its report
        run.exit_after_save = True
        run.stopped_early = int(run.model.num_timesteps)
    finally:
        if run.collector is not None:  # its core is free for the final evaluation
            run.collector.close()
    return eval_cb


def _save(cfg, run: _Run, t0: float, signals, eval_cb, resume: bool, log) -> dict[str, Any]:
    """Save model + statistics, evaluate the final model, write and return summary.json."""
    from quadgym.training import callbacks as cb

    t, model = cfg.train, run.model
    interrupted = signals.received is not None
    if interrupted:
        log(f"\ninterrupted at {model.num_timesteps} steps; saving (resume with --resume)")
    wall = time.perf_counter() - t0
    seg_steps = model.num_timesteps - run.steps0
    if seg_steps > 0 or run.point is None or run.point.model != run.dir / "model.zip":
        cb.save_policy(model, run.dir, "model.zip")
    final = cb.evaluate_policy(
        model, cfg.eval_env, t.eval_episodes, t.resolved_eval_seed, run.eval_env
    )
    history = run.prev_rows + (eval_cb.history if eval_cb is not None else [])
    write_json(run.dir / EVALUATIONS, {"evaluations": history})
    summary = {
        "task": cfg.env.task,
        "algo": "ppo",
        "seed": t.seed,
        "timesteps": int(model.num_timesteps),
        "total_timesteps": int(t.total_timesteps),
        "wall_time_s": round(run.prev_wall_s + wall, 3),
        "wall_time_is_lower_bound": bool(run.prev.get("wall_time_is_lower_bound", False)),
        "steps_per_s": round(seg_steps / wall, 1) if wall > 0 else None,
        "eval_time_s": round(
            float(run.prev.get("eval_time_s") or 0.0) + (eval_cb.eval_time_s if eval_cb else 0.0), 3
        ),
        "interrupted": interrupted,
        "interrupted_by": signal.Signals(signals.received).name if interrupted else None,
        "resumed_from_timesteps": int(run.start) if resume else None,
        "stopped_early_at": run.stopped_early,
        "final_eval": final,
        "best": eval_cb.best if eval_cb is not None else run.best,
        "evaluations": history,
    }
    write_json(run.dir / "summary.json", summary)
    log(
        f"{'interrupted' if interrupted else 'done'}: {summary['timesteps']} steps in "
        f"{wall:.1f} s ({summary['steps_per_s']} steps/s); final eval: success "
        f"{100 * final['success_rate']:.1f}%, median final error "
        f"{100 * final['final_error_median_m']:.1f} cm -> {run.dir}"
    )
    return summary


def exit_code(result: TrainResult) -> int:
    """0 when the run finished, 128 + signal number when a signal stopped it (130, 143)."""
    name = result.summary.get("interrupted_by")
    if not result.summary.get("interrupted"):
        return 0
    return 128 + (signal.Signals[name].value if name else signal.SIGINT.value)


__all__ = ["Interrupted", "StopSignals", "TrainResult", "exit_code", "make_vec_env", "train"]
