"""SB3 callbacks of a training run: periodic evaluation, checkpoints, a clean stop on request.

Evaluation goes through the one rollout of :mod:`quadgym.evaluation` (the policy as
:class:`~quadgym.evaluation.agents.PPOAgent`, observations normalized by
:class:`~quadgym.evaluation.agents.ObsNormalizer` read from the training ``VecNormalize``), so
training and ``quadgym-evaluate`` measure a policy the same way. Evaluations and checkpoints fall
on multiples of their frequency in total timesteps, also across resumes.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback

from quadgym.evaluation.agents import ObsNormalizer, PPOAgent
from quadgym.evaluation.metrics import training_summary
from quadgym.evaluation.rollout import rollout
from quadgym.runs.rundir import atomic_save_model, atomic_save_vecnormalize, write_json

ROW_KEYS = (
    "timesteps",
    "wall_time_s",
    "success_rate",
    "mean_reward",
    "final_error_mean_m",
    "final_error_median_m",
)


def score(row: Mapping[str, Any] | None) -> tuple[float, float]:
    """Rank of an evaluation row: success rate, then mean reward (None ranks lowest).

    SB3 ranks by mean reward alone; in the waypoint task a policy that hovers near the
    waypoints without finishing collects more reward than one that finishes.
    """
    if not row:
        return (-math.inf, -math.inf)
    return (row.get("success_rate") or 0.0, row.get("mean_reward", -math.inf))


def evaluate_policy(
    model, task_config, episodes: int, seed: int, env=None, agent: PPOAgent | None = None
) -> dict[str, Any]:
    """Deterministic rollout of ``model`` (current normalization) -> ``training_summary``.

    ``agent``: a :class:`PPOAgent` of ``model`` to reuse (its layout check is done once).
    """
    normalizer = ObsNormalizer.from_vecnormalize(model.get_vec_normalize_env())
    if agent is None:
        agent = PPOAgent(model, normalizer, task_config, name="ppo")
    agent.normalizer = normalizer  # a snapshot of the statistics now
    return training_summary(rollout(agent, task_config, episodes, seed, env=env))


def next_multiple(steps: int, freq: int) -> int:
    """The first multiple of ``freq`` strictly above ``steps``."""
    return (steps // freq + 1) * freq


def save_policy(model, directory: Path, zip_name: str, row: Mapping[str, Any] | None = None):
    """``vecnormalize.pkl`` then ``zip_name`` (+ ``best.json`` = ``row``) in ``directory``.

    The zip is written after its statistics, so a zip on disk always has them.
    """
    vecnorm = model.get_vec_normalize_env()
    if vecnorm is not None:
        atomic_save_vecnormalize(vecnorm, directory / "vecnormalize.pkl")
    atomic_save_model(model, directory / zip_name)
    if row is not None:
        write_json(directory / "best.json", dict(row))


class PeriodicEval(BaseCallback):
    """Every ``eval_freq`` total steps: rollout, history row, best model, TensorBoard.

    Args:
        task_config: the TaskConfig to evaluate on (the training one).
        eval_freq: evaluation period in total env steps (> 0).
        episodes: episodes per evaluation; seed: their reset seed (the same every time).
        best_dir: where the best model goes (``best_model.zip``, ``vecnormalize.pkl``,
            ``best.json``).
        t0: ``time.perf_counter()`` at the start of the segment (``wall_time_s`` origin).
        report: called with every row (printing, ``on_eval``).
        best: the best row so far (a resumed run's), or None.
        env: the evaluation env (:func:`quadgym.evaluation.rollout.make_env`), reused.
    """

    def __init__(
        self,
        task_config,
        eval_freq: int,
        episodes: int,
        seed: int,
        best_dir: Path,
        t0: float,
        report: Callable[[dict], None] | None = None,
        best: Mapping[str, Any] | None = None,
        env=None,
    ) -> None:
        super().__init__()
        self.task_config, self.eval_freq = task_config, eval_freq
        self.episodes, self.seed, self.env = episodes, seed, env
        self.best_dir, self.t0, self.report = Path(best_dir), t0, report
        self.best: dict[str, Any] | None = dict(best) if best else None
        self.history: list[dict[str, Any]] = []
        self.eval_time_s = 0.0
        self._next = 0
        self.agent: PPOAgent | None = None

    def _on_training_start(self) -> None:
        self._next = next_multiple(self.num_timesteps, self.eval_freq)
        self.agent = PPOAgent(self.model, None, self.task_config, name="ppo")

    def _on_step(self) -> bool:
        if self.num_timesteps < self._next:
            return True
        self._next = next_multiple(self.num_timesteps, self.eval_freq)
        t_start = time.perf_counter()
        train_time_s = t_start - self.t0 - self.eval_time_s  # this policy's time, evals excluded
        res = evaluate_policy(
            self.model, self.task_config, self.episodes, self.seed, self.env, self.agent
        )
        now = time.perf_counter()
        self.eval_time_s += now - t_start
        row = {"timesteps": int(self.num_timesteps), "wall_time_s": round(now - self.t0, 3)}
        row.update({k: res[k] for k in ROW_KEYS[2:]})
        row["train_time_s"] = round(train_time_s, 3)
        self.history.append(row)
        for key in ROW_KEYS[2:]:
            self.logger.record(f"eval/{key}", row[key])
        self.logger.record("eval/mean_ep_length", res["mean_length"])
        self.logger.dump(self.num_timesteps)
        if score(row) > score(self.best):
            self.best = row
            self.best_dir.mkdir(parents=True, exist_ok=True)
            save_policy(self.model, self.best_dir, "best_model.zip", row)
        # report(row) returning False stops training early (the run is saved as usual)
        return self.report is None or self.report(row) is not False


class PeriodicCheckpoint(BaseCallback):
    """``checkpoints/rl_model_<steps>_steps.zip`` (+ vecnormalize) every ``save_freq`` total
    steps (SB3 CheckpointCallback's names), each file written atomically."""

    def __init__(self, save_freq: int, save_path: Path) -> None:
        super().__init__()
        self.save_freq, self.save_path = save_freq, Path(save_path)
        self._next = 0

    def _on_training_start(self) -> None:
        self._next = next_multiple(self.num_timesteps, self.save_freq)

    def _on_step(self) -> bool:
        if self.num_timesteps >= self._next:
            self._next = next_multiple(self.num_timesteps, self.save_freq)
            steps = self.num_timesteps
            vecnorm = self.model.get_vec_normalize_env()
            if vecnorm is not None:  # first: a checkpoint zip on disk always has its stats
                path = self.save_path / f"rl_model_vecnormalize_{steps}_steps.pkl"
                atomic_save_vecnormalize(vecnorm, path)
            atomic_save_model(self.model, self.save_path / f"rl_model_{steps}_steps.zip")
        return True


class Curriculum(BaseCallback):
    """Keeps the training env on the curriculum stage of the total step count: switches it
    (``set_task_config``) at the first step at or after a stage's ``until_timesteps``.

    Args:
        cfg: the TrainConfig (its ``curriculum``, ``stage_at`` and ``env_at``).
        log: called with a line at each switch.
    """

    def __init__(self, cfg, log) -> None:
        super().__init__()
        self.cfg, self.log, self.stage = cfg, log, 0

    def _on_training_start(self) -> None:
        self.stage = self.cfg.stage_at(self.model.num_timesteps)  # the env starts in it

    def _on_step(self) -> bool:
        stage = self.cfg.stage_at(self.num_timesteps)
        if stage != self.stage:
            self.training_env.env_method("set_task_config", self.cfg.env_at(self.num_timesteps))
            last = stage == len(self.cfg.curriculum)
            self.log(
                f"curriculum: from {self.num_timesteps} steps, "
                + ("the task itself (env)" if last else f"stage {stage}")
            )
            self.stage = stage
        return True


class StopWhen(BaseCallback):
    """Stop ``learn`` cleanly (after the current step) once ``requested()`` is true."""

    def __init__(self, requested: Callable[[], bool]) -> None:
        super().__init__()
        self.requested = requested

    def _on_step(self) -> bool:
        return not self.requested()


class UpdateThreads(BaseCallback):
    """torch's intra-op threads: ``update`` for PPO's gradient updates, ``rollout`` while it
    collects (policy calls on a batch of envs, too small to share out). The second core of a
    2-core machine pays in the minibatch updates (benchmarks/bench_train_threads.py)."""

    def __init__(self, rollout: int, update: int) -> None:
        super().__init__()
        self.rollout, self.update = rollout, update

    def _on_rollout_start(self) -> None:
        import torch

        torch.set_num_threads(self.rollout)

    def _on_rollout_end(self) -> None:
        import torch

        torch.set_num_threads(self.update)

    def _on_training_end(self) -> None:
        import torch

        torch.set_num_threads(self.rollout)

    def _on_step(self) -> bool:
        return True


__all__ = [
    "ROW_KEYS",
    "Curriculum",
    "PeriodicCheckpoint",
    "PeriodicEval",
    "StopWhen",
    "UpdateThreads",
    "evaluate_policy",
    "next_multiple",
    "save_policy",
    "score",
]
