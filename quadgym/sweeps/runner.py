"""Run a sweep on Ray Tune: an embedded local Ray, or a running cluster (``address``).

Layout of a sweep directory ``<storage>/<name>__<YYYYmmdd-HHMMSS>/``::

    sweep.yaml          the validated sweep file, base config inlined (what --resume reads)
    trials/<name>/      one quadgym run directory per trial (quadgym-train contract)
    tune/               Ray Tune's experiment (tuner.pkl, experiment state, one dir per trial
                        with result.json and the trial's Tune checkpoint)
    results.json, results.csv, trials.csv, learning_curves.png, best_config.yaml (search)

Each trial asks Ray for ``resources.cpus_per_trial`` CPUs, so a cluster with C CPUs runs
``C // cpus_per_trial`` trials at once (fewer with ``resources.max_concurrent_trials``).
"""

from __future__ import annotations

import dataclasses
import logging
import os
import signal
import time
from pathlib import Path
from typing import Any

from quadgym.config import ConfigError, load_yaml
from quadgym.files import atomic_write_text
from quadgym.sweeps.space import TARGET_METRICS
from quadgym.sweeps.spec import SweepSpec, build_sweep
from quadgym.sweeps.trial import run_trial, trial_name

INSTALL_HINT = "a sweep needs the 'sweep' extra (Ray Tune, Optuna): pip install 'quadgym[sweep]'"


def require_ray(embedded: bool = False) -> None:
    """Import Ray Tune and Optuna, or raise ImportError with the install command.

    ``embedded``: the local Ray will be started here; it then binds to the loopback address
    only (Ray's own switch; by default Ray binds to the machine's network address).
    """
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    if embedded:
        os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"
    try:
        import optuna  # noqa: F401
        import ray  # noqa: F401
        from ray import tune  # noqa: F401
    except ImportError as exc:
        raise ImportError(f"{INSTALL_HINT} ({exc})") from exc


def start_ray(address: str | None = None) -> int:
    """``ray.init``: embedded local Ray (no dashboard, quiet, all cores) or a cluster at
    ``address`` (``auto`` or ``HOST:PORT``). Returns the cluster's CPU count."""
    import ray

    os.environ.setdefault("RAY_AIR_NEW_OUTPUT", "0")
    os.environ.setdefault("TUNE_WARN_EXCESSIVE_EXPERIMENT_CHECKPOINT_SYNC_THRESHOLD_S", "0")
    quiet = {"logging_level": logging.WARNING, "log_to_driver": False}
    if not ray.is_initialized():
        if address is None:
            ray.init(address="local", num_cpus=os.cpu_count(), include_dashboard=False, **quiet)
        else:
            ray.init(address=address, **quiet)
    return int(ray.cluster_resources().get("CPU", 0))


def check_cpus(spec: SweepSpec, cpus: int) -> None:
    """ConfigError unless one trial fits on ``cpus`` CPUs (else Ray would wait forever)."""
    need = spec.resources.cpus_per_trial
    if need > cpus:
        raise ConfigError(
            f"resources.cpus_per_trial: {need} CPUs per trial, but Ray has {cpus}; no trial could "
            f"ever start (use at most {cpus}, or --address a larger cluster)",
            "resources.cpus_per_trial",
        )


def new_sweep_dir(storage: str | os.PathLike, name: str) -> Path:
    """Create ``<storage>/<name>__<YYYYmmdd-HHMMSS>`` (``-2``... if taken)."""
    base = Path(storage).resolve() / f"{name}__{time.strftime('%Y%m%d-%H%M%S')}"
    path, k = base, 1
    while True:
        try:
            path.mkdir(parents=True, exist_ok=False)
            return path
        except FileExistsError:
            k += 1
            path = base.with_name(f"{base.name}-{k}")


def load_sweep_dir(sweep_dir: str | os.PathLike) -> SweepSpec:
    """The sweep stored in a sweep directory (for ``--resume``)."""
    path = Path(sweep_dir) / "sweep.yaml"
    if not path.is_file() or not (Path(sweep_dir) / "tune").is_dir():
        raise ConfigError(f"--resume {sweep_dir}: no sweep.yaml and tune/ there (not a sweep)")
    return build_sweep(load_yaml(path), Path(sweep_dir).name.split("__")[0])


def _dirname(trial) -> str:
    return trial_name(trial.config, trial.trial_id)


def _tune_dist(dist: str, args: tuple):
    from ray import tune

    return tune.choice(list(args)) if dist == "choice" else getattr(tune, dist)(*args)


def _trainable(spec: SweepSpec, sweep_dir: Path):
    from ray import tune

    s = spec.search
    fn = tune.with_parameters(
        run_trial,
        sweep_dir=str(sweep_dir),
        base=spec.base,
        target=spec.target,
        stop_at_target=s is not None and s.metric in TARGET_METRICS,
    )
    return tune.with_resources(fn, {"cpu": spec.resources.cpus_per_trial})


def _search_config(spec: SweepSpec) -> dict[str, Any]:
    """TuneConfig arguments of a search: Optuna (or random) and the ASHA scheduler."""
    from ray.tune.schedulers import ASHAScheduler
    from ray.tune.search.optuna import OptunaSearch

    s = spec.search
    out: dict[str, Any] = {"num_samples": s.num_samples}
    if s.algorithm == "optuna":
        out["search_alg"] = OptunaSearch(
            metric=s.metric,
            mode=s.mode,
            seed=spec.seeds[0],
            # Tune hands Optuna the flattened param space: "search/<dotted key>"
            points_to_evaluate=[{f"search/{k}": v for k, v in p.items()} for p in s.start_points]
            or None,
        )
    else:
        out.update(metric=s.metric, mode=s.mode)
    if s.scheduler is not None:
        t = spec.base_config.train
        grace = s.scheduler.grace_period or 2 * max(t.eval_freq, 1)
        out["scheduler"] = ASHAScheduler(
            time_attr="timesteps",
            metric=None if "search_alg" not in out else s.metric,
            mode=None if "search_alg" not in out else s.mode,
            max_t=t.total_timesteps + 1,  # reaching the total is not a stop: the final report
            grace_period=min(grace, t.total_timesteps),
            reduction_factor=s.scheduler.reduction_factor,
        )
    return out


def make_tuner(spec: SweepSpec, sweep_dir: Path, callbacks=()):
    """A ``tune.Tuner`` for ``spec`` writing to ``sweep_dir/tune``."""
    from ray import tune

    if spec.search is None:
        param_space = {"trial": tune.grid_search([dataclasses.asdict(t) for t in spec.trials])}
        extra: dict[str, Any] = {"num_samples": 1}
    else:
        param_space = {"search": {k: _tune_dist(*v) for k, v in spec.search.space.items()}}
        extra = _search_config(spec)
    return tune.Tuner(
        _trainable(spec, sweep_dir),
        param_space=param_space,
        tune_config=tune.TuneConfig(
            max_concurrent_trials=spec.resources.max_concurrent_trials or None,
            reuse_actors=True,  # a trial reuses a worker: no second torch import
            trial_dirname_creator=_dirname,
            trial_name_creator=_dirname,
            **extra,
        ),
        run_config=tune.RunConfig(
            name="tune",
            storage_path=str(sweep_dir),
            failure_config=tune.FailureConfig(max_failures=spec.max_failures),
            checkpoint_config=tune.CheckpointConfig(num_to_keep=1),
            verbose=0,
            callbacks=list(callbacks),
        ),
    )


class _Interrupt:
    """SIGINT/SIGTERM handler: the first signal asks Ray Tune for its graceful stop (Tune's
    SIGUSR1 handler: save the experiment state, end the trials), a second one raises
    KeyboardInterrupt. ``count`` tells whether the sweep was interrupted."""

    def __init__(self) -> None:
        self.count = 0

    def __call__(self, signum, frame) -> None:
        self.count += 1
        tune_handler = signal.getsignal(signal.SIGUSR1)
        if self.count == 1 and callable(tune_handler):
            tune_handler(signum, frame)
        else:
            raise KeyboardInterrupt

    def install(self) -> dict:
        """Install for SIGINT and SIGTERM (main thread only); returns the old handlers."""
        try:
            old = {s: signal.signal(s, self) for s in (signal.SIGINT, signal.SIGTERM)}
        except ValueError:  # not the main thread: Tune's own handling applies
            return {}
        os.environ["TUNE_DISABLE_SIGINT_HANDLER"] = "1"  # ours calls Tune's graceful stop
        return old


def run_tuner(spec: SweepSpec, sweep_dir: Path, resume: bool, callbacks=()):
    """Fit (or restore and fit) the sweep; returns ``(ResultGrid, interrupted)``."""
    from ray import tune

    tune_dir = sweep_dir / "tune"
    if resume:
        tuner = tune.Tuner.restore(
            str(tune_dir),
            _trainable(spec, sweep_dir),
            resume_unfinished=True,
            resume_errored=True,
        )
    else:
        atomic_write_text(sweep_dir / "sweep.yaml", _yaml(spec.to_yaml_dict()))
        tuner = make_tuner(spec, sweep_dir, callbacks)
    interrupt = _Interrupt()
    old = interrupt.install()
    try:
        grid = tuner.fit()
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)
    return grid, interrupt.count > 0


def _yaml(obj: Any) -> str:
    import yaml

    return yaml.safe_dump(obj, sort_keys=False)


__all__ = [
    "INSTALL_HINT",
    "load_sweep_dir",
    "make_tuner",
    "new_sweep_dir",
    "require_ray",
    "run_tuner",
    "start_ray",
]
