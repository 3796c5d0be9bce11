"""One sweep trial, run by Ray Tune in a worker process: a normal quadgym run directory.

The trial trains with :func:`quadgym.training.train` into ``<sweep dir>/trials/<name>/`` (the
``quadgym-train`` contract) and reports every periodic evaluation to Ray Tune
(``tune.report``). When the run directory holds a new checkpoint, the report carries a small
Tune checkpoint (``run.json``: the run directory and its newest model) so Tune knows where the
trial can resume. A retried trial (its worker died; ``FailureConfig``) or a restored sweep
(``Tuner.restore``) resumes the run directory from its newest checkpoint, not from zero.

Reported metrics: ``kind`` (``eval`` or ``final``), the evaluation row (``timesteps``,
``wall_time_s``, ``success_rate``, ``mean_reward``, ``final_error_mean_m``,
``final_error_median_m``), ``steps_to_95_success`` (the first evaluation at >= 95% success;
``2 * train.total_timesteps`` while not reached, so it can be minimized), ``steps_to_target``
and ``time_to_target_s`` (the first evaluation meeting the search's ``target``: its
timesteps and its ``train_time_s``, the wall time without the evaluations; while not reached
``UNREACHED_S`` s and ``2 * train.total_timesteps`` steps, each times ``1 + shortfall`` of the
latest evaluation (:meth:`~quadgym.sweeps.space.Target.shortfall`), so every trial that
reached it ranks first and ASHA and Optuna rank the others by how close they came) and, in
the final
report (``kind: final``), the final evaluation of ``summary.json`` under the same names and
``resumed_from_timesteps``;
``node_id`` is the Ray node the trial ran on.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from quadgym.sweeps.space import Target
from quadgym.sweeps.spec import trial_config
from quadgym.training import TrainConfig, build_train_config, latest_model, train

SUCCESS_LEVEL = 0.95
UNREACHED_S = 1.0e4  # time_to_target_s of a trial that has not reached the target (x 1 + gap)
STOP_SAVE_TIMEOUT_S = 120


def trial_name(config: Mapping[str, Any], trial_id: str) -> str:
    """Run-directory name of a trial: the grid trial's name, or ``search__<trial id>``."""
    if "trial" in config:
        return str(config["trial"]["name"])
    return f"search__{trial_id}"


def _resumable(run_dir: Path) -> bool:
    """True when ``run_dir`` holds a model to resume; a run dir without one is removed."""
    try:
        latest_model(run_dir)
        return True
    except FileNotFoundError:
        if run_dir.exists():  # killed before its first checkpoint: start afresh
            shutil.rmtree(run_dir)
        return False


def read_rows(tune_trial_dir: Path) -> tuple[list[dict[str, Any]], dict[str, Any] | None]:
    """Reported rows of a trial: periodic evaluations (one per timesteps, the last report
    wins after a retry) and the final report (or None)."""
    path = Path(tune_trial_dir) / "result.json"
    evals: dict[int, dict[str, Any]] = {}
    final = None
    if path.is_file():
        for line in path.read_text().splitlines():
            if not line.strip():
                continue
            row = json.loads(line)
            if row.get("kind") == "final":
                final = row
            elif row.get("kind") == "eval":
                evals[int(row["timesteps"])] = row
    return [evals[k] for k in sorted(evals)], final


def _ended(summary: Mapping[str, Any]) -> bool:
    """True when ``summary`` (a run's summary.json, or {}) is of a run that ended: it trained
    to its total (or a scheduler stopped it) and was not interrupted. Such a run is not
    trained again: resuming it would re-evaluate and rewrite a finished run."""
    if not summary or summary.get("interrupted") or "final_eval" not in summary:
        return False
    done = int(summary.get("timesteps", 0)) >= int(summary.get("total_timesteps", 1))
    return done or summary.get("stopped_early_at") is not None


def _node_id() -> str:
    """The Ray node this trial runs on (reported, so a cluster user sees where it ran)."""
    import ray

    return ray.get_runtime_context().get_node_id()


class _Reporter:
    """``on_eval`` of :func:`train`: each evaluation row -> ``tune.report``."""

    def __init__(
        self,
        run_dir: Path,
        cfg: TrainConfig,
        state: Mapping[str, Any],
        target: Target | None = None,
        stop_at_target: bool = False,
    ) -> None:
        self.run_dir = run_dir
        self.total = cfg.train.total_timesteps
        self.wall0 = float(state.get("wall_time_s", 0.0))  # wall time of earlier segments
        self.first95 = state.get("steps_to_95_success")
        self.target = target or Target()
        self.stop_at_target = stop_at_target
        self.hit = state.get("target")  # {"timesteps", "train_time_s"} of the first hit
        self.last_train = self.wall0
        self.shortfall = 1.0 + self.target.success_rate  # before the first evaluation
        self.ckpt_steps = int(state.get("checkpoint_timesteps", -1))
        self.last_wall = self.wall0
        self.node_id = _node_id()

    def _state(self, steps: int) -> dict[str, Any]:
        return {
            "run_dir": str(self.run_dir),
            "checkpoint_timesteps": steps,
            "wall_time_s": self.last_wall,
            "steps_to_95_success": self.first95,
            "target": self.hit,
        }

    def _to_target(self) -> dict[str, Any]:
        if self.hit is not None:
            return {
                "steps_to_target": self.hit["timesteps"],
                "time_to_target_s": self.hit["train_time_s"],
            }
        gap = 1.0 + self.shortfall
        return {"steps_to_target": 2 * self.total * gap, "time_to_target_s": UNREACHED_S * gap}

    def _checkpoint(self, force: bool = False):
        """A Tune checkpoint (``run.json``) when the run dir has a newer model, else None."""
        from ray import tune

        try:
            _, _, steps = latest_model(self.run_dir)
        except FileNotFoundError:
            return None, None
        if steps <= self.ckpt_steps and not force:
            return None, None
        self.ckpt_steps = steps
        tmp = Path(tempfile.mkdtemp(prefix="quadgym-ckpt-"))
        (tmp / "run.json").write_text(json.dumps(self._state(steps)))
        return tune.Checkpoint.from_directory(str(tmp)), tmp

    def report(self, metrics: dict[str, Any], force_checkpoint: bool = False) -> None:
        from ray import tune

        ckpt, tmp = self._checkpoint(force_checkpoint)
        try:
            tune.report({**metrics, "node_id": self.node_id}, checkpoint=ckpt)
        finally:
            if tmp is not None:
                shutil.rmtree(tmp, ignore_errors=True)

    def on_eval(self, row: Mapping[str, Any]) -> bool:
        """Report ``row``; False (stop training) once the target is reached, if asked to."""
        self.last_wall = round(self.wall0 + float(row["wall_time_s"]), 3)
        success = row.get("success_rate") or 0.0
        if self.first95 is None and success >= SUCCESS_LEVEL:
            self.first95 = int(row["timesteps"])
        self.last_train = round(self.wall0 + float(row.get("train_time_s", 0.0)), 3)
        self.shortfall = self.target.shortfall(row)
        if self.hit is None and self.target.reached(row):
            self.hit = {"timesteps": int(row["timesteps"]), "train_time_s": self.last_train}
        metrics = {k: v for k, v in row.items() if v is not None}
        metrics.update(kind="eval", wall_time_s=self.last_wall, success_rate=float(success))
        metrics["steps_to_95_success"] = (
            self.first95 if self.first95 is not None else 2 * self.total
        )
        metrics.update(self._to_target())
        self.report(metrics)
        return not (self.stop_at_target and self.hit is not None)

    def final(self, summary: Mapping[str, Any], segment_wall_s: float) -> None:
        final = summary["final_eval"]
        self.last_wall = round(self.wall0 + segment_wall_s, 3)
        metrics = {
            "kind": "final",
            "timesteps": int(summary["timesteps"]),
            "wall_time_s": self.last_wall,
            "success_rate": float(final["success_rate"]),
            "mean_reward": float(final["mean_reward"]),
            "final_error_mean_m": float(final["final_error_mean_m"]),
            "final_error_median_m": float(final["final_error_median_m"]),
            "steps_to_95_success": self.first95 if self.first95 is not None else 2 * self.total,
            **self._to_target(),
            "resumed_from_timesteps": summary.get("resumed_from_timesteps"),
            "interrupted": bool(summary.get("interrupted")),
        }
        metrics.update({k: v for k, v in final.items() if k not in metrics})  # episodes, ...
        self.report({k: v for k, v in metrics.items() if v is not None}, force_checkpoint=True)


def run_trial(
    config: dict[str, Any],
    sweep_dir: str,
    base: dict[str, Any],
    target: Target | None = None,
    stop_at_target: bool = False,
) -> None:
    """The Ray Tune function trainable: train one trial's run directory, reporting to Tune.

    ``config`` is Tune's: ``{"trial": TrialSpec fields}`` for a grid trial or
    ``{"search": {dotted key: sampled value}}`` for a search sample (applied onto ``base``).
    ``target`` defines ``steps_to_target``/``time_to_target_s``; with ``stop_at_target`` the
    trial stops (saved as usual) at the first evaluation that reaches it.
    """
    from ray import tune

    # A trial Tune stops (ASHA: tune.report raises SystemExit) saves its run directory before
    # it exits (quadgym.training.train); Tune waits TUNE_FUNCTION_THREAD_TIMEOUT_S (default
    # 2 s, read in this process) for that before it reuses the worker.
    os.environ["TUNE_FUNCTION_THREAD_TIMEOUT_S"] = str(STOP_SAVE_TIMEOUT_S)
    ctx = tune.get_context()
    name = trial_name(config, ctx.get_trial_id())
    if "trial" in config:
        cfg = build_train_config(config["trial"]["config"])
    else:
        cfg = trial_config(base, config["search"], f"search sample {config['search']}")
    run_dir = Path(sweep_dir) / "trials" / name
    state: dict[str, Any] = {}
    ckpt = tune.get_checkpoint()
    if ckpt is not None:
        with ckpt.as_directory() as d:
            state = json.loads((Path(d) / "run.json").read_text())
    resume = _resumable(run_dir)
    if not resume:
        state = {}
    prev_wall = 0.0
    summary_path = run_dir / "summary.json"
    summary = json.loads(summary_path.read_text()) if resume and summary_path.is_file() else {}
    if summary:
        prev_wall = float(summary.get("wall_time_s", 0.0))
        state.setdefault("wall_time_s", prev_wall)
    reporter = _Reporter(run_dir, cfg, state, target, stop_at_target)
    if _ended(summary):  # Tune restarts a trial whose end its state had not recorded yet
        _, final = read_rows(Path(sweep_dir) / "tune" / name)
        if final is None or final.get("interrupted"):
            reporter.final(summary, 0.0)
        return
    result = train(
        cfg, run_dir=run_dir, resume=resume, progress_bar=False, log=None, on_eval=reporter.on_eval
    )
    reporter.final(result.summary, float(result.summary["wall_time_s"]) - prev_wall)


__all__ = ["SUCCESS_LEVEL", "UNREACHED_S", "read_rows", "run_trial", "trial_name"]
