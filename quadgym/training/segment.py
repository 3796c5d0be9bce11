"""What one training segment reports and recovers, apart from the loop that runs it.

The periodic evaluation line, the score of ``best/`` on resume, the note when
``total_timesteps`` ends inside a rollout, the wall time when summary.json is damaged, and the
one-line error of a full disk (what is saved, and that the run resumes).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from quadgym.runs.rundir import find_resume_point, read_json, saved_num_timesteps
from quadgym.training.settings import TrainConfig


def check_resources(cfg: TrainConfig) -> None:
    """ConfigError, before anything is created, for a run this machine cannot hold: a CUDA
    device it does not have (SB3 would fall back to the CPU silently) or a rollout buffer and
    envs larger than its memory."""
    import os

    import torch

    from quadgym.config import ConfigError
    from quadgym.envs import QuadVectorEnv

    if cfg.train.device == "cuda" and not torch.cuda.is_available():
        raise ConfigError(
            "train.device: cuda is not available here (torch.cuda.is_available() is false); "
            "use cpu or auto",
            "train.device",
        )
    from quadgym.tasks import get_task

    rows = get_task(cfg.env.task).episode_rows(cfg.env)  # a fleet: one group of K drones
    probe = QuadVectorEnv(rows, config=cfg.env, vehicle=cfg.vehicle)
    obs_dim = int(probe.single_observation_space.shape[0])
    probe.close()
    samples = cfg.ppo.n_steps * cfg.train.num_envs
    # SB3's rollout buffer: observations, actions and 6 scalars per sample, float32; with
    # train.async_collection the collector's buffer, one in transit and its envs besides
    buffers, envs = (3, 2) if cfg.train.async_collection else (1, 1)
    need = buffers * samples * 4 * (obs_dim + 4 + 6) + envs * cfg.train.num_envs * 4096
    have = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    if need > have:
        raise ConfigError(
            f"ppo.n_steps x train.num_envs = {cfg.ppo.n_steps} x {cfg.train.num_envs}: the "
            f"rollout needs about {need / 2**30:.3g} GB, more than this machine's "
            f"{have / 2**30:.3g} GB",
            "ppo.n_steps",
        )


def format_eval(row: dict[str, Any]) -> str:
    """The one line printed for a periodic evaluation row."""
    sr, med = row.get("success_rate"), row.get("final_error_median_m")
    return (
        f"eval @ {row['timesteps']:>9d} steps, {row['wall_time_s']:7.1f} s: "
        f"success {'-' if sr is None else f'{100 * sr:5.1f}%'}, "
        f"median final error {'-' if med is None else f'{100 * med:.1f} cm'}, "
        f"mean reward {row['mean_reward']:.1f}"
    )


def best_so_far(run_dir: Path, prev: dict[str, Any], cfg: TrainConfig, eval_env, log):
    """The row of ``best/best_model.zip`` (from best.json or summary.json, else re-evaluated)."""
    from stable_baselines3 import PPO

    from quadgym.evaluation.agents import ObsNormalizer, PPOAgent
    from quadgym.evaluation.metrics import training_summary
    from quadgym.evaluation.rollout import rollout
    from quadgym.training.callbacks import ROW_KEYS

    zp = run_dir / "best" / "best_model.zip"
    try:
        steps = saved_num_timesteps(zp) if zp.is_file() else None
    except Exception:  # damaged: the next evaluation replaces it
        steps = None
    if steps is None:
        return None
    for row in (read_json(run_dir / "best" / "best.json"), prev.get("best")):
        if isinstance(row, dict) and row.get("timesteps") == steps:
            return row
    log(f"{zp}: score unknown, evaluating it")
    vn, t = zp.with_name("vecnormalize.pkl"), cfg.train
    try:
        normalizer = ObsNormalizer.from_pickle(vn) if vn.is_file() else None
        env = cfg.eval_env
        agent = PPOAgent(PPO.load(str(zp), device="cpu"), normalizer, env, name="best")
        traj = rollout(agent, env, t.eval_episodes, t.resolved_eval_seed, env=eval_env)
    except Exception as exc:  # damaged: the next evaluation replaces it
        log(f"{zp} cannot be evaluated ({type(exc).__name__}: {exc}); it will be replaced")
        return None
    res = training_summary(traj)
    return {"timesteps": steps, "wall_time_s": None, **{k: res[k] for k in ROW_KEYS[2:]}}


def say_rounding(total: int, start: int, rollout: int) -> None:
    """PPO learns in whole rollouts: say so when ``total_timesteps`` ends inside one."""
    import warnings

    todo = total - start
    if todo > 0 and todo % rollout:
        end = start + -(-todo // rollout) * rollout
        warnings.warn(
            f"train.total_timesteps {total} ends inside a rollout (ppo.n_steps x "
            f"train.num_envs = {rollout} steps); PPO learns whole rollouts, so training ends "
            f"at {end} steps",
            stacklevel=2,
        )


def recovered_summary(run_dir: Path, rows: list[dict[str, Any]]) -> dict[str, Any]:
    """A missing or damaged summary.json on resume: the earlier wall time is recovered from
    the last evaluation row (a lower bound, said in a warning and in the summary)."""
    import warnings

    wall = max((float(r.get("wall_time_s") or 0.0) for r in rows), default=0.0)
    warnings.warn(
        f"{run_dir / 'summary.json'} is missing or damaged: the wall time of the earlier "
        f"segments is taken from the last evaluation ({wall:.1f} s, a lower bound)",
        stacklevel=2,
    )
    return {"wall_time_s": wall, "wall_time_is_lower_bound": True}


def disk_full(run_dir: Path, exc: OSError) -> OSError:
    """The one-line error of a full disk: what is saved, and that the run resumes."""
    point = find_resume_point(run_dir)
    saved = (
        f"{point.model.relative_to(run_dir)} at {point.timesteps} steps is the last complete save"
        if point is not None
        else "no model was saved yet"
    )
    return OSError(
        exc.errno,
        f"{exc.strerror} writing {exc.filename or run_dir}; {saved}; make space, then continue "
        f"with --resume {run_dir}",
    )
