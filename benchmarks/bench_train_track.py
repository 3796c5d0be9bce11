"""Learnability of quadgym/Track-v0: PPO from scratch on the 2 m x 1 m, 10 s figure-eight.

Trains ``configs/track_ppo.yaml`` (or ``--config``) for ``--budget-s`` seconds of wall time and
every ``--eval-every`` steps evaluates the deterministic policy on ``--episodes`` episodes of
the benchmark reference (``configs/task/track.yaml``: figure-eight 2 m x 1 m, period 10 s,
random start phase, 15 s episodes; an evaluation seed of its own), whatever references the
training config draws. Prints the learning curve (wall time, steps, success, RMS tracking
error after the 3 s transient, lag) and when the target was first met. Wall time counts set-up,
training and the periodic evaluations.

Target on a 2-core CPU: median RMS tracking error <= 10 cm within 300 s (measured: 28 s,
loaded machine; docs/track.md).

    python benchmarks/bench_train_track.py --run-dir runs/track_bench
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from quadgym.evaluation.rollout import make_env, rollout
from quadgym.tasks.config import load_task_config
from quadgym.tasks.track import tracking_errors
from quadgym.training import load_train_config, train

TARGET_TIME_S = 300.0
TARGET_RMS_M = 0.10


def tracking_curve(eval_every: int, episodes: int, budget_s: float, seed: int = 12345):
    """SB3 callback: the benchmark evaluation every ``eval_every`` steps, stop after budget."""
    from stable_baselines3.common.callbacks import BaseCallback

    from quadgym.evaluation.agents import ObsNormalizer, PPOAgent

    cfg = load_task_config("track")

    class Curve(BaseCallback):
        def _on_training_start(self) -> None:
            self.t0, self.rows, self.next = time.perf_counter(), [], eval_every
            self.env = make_env(cfg, episodes)

        def _on_step(self) -> bool:
            if self.num_timesteps >= self.next:
                self.next += eval_every
                self.rows.append(self.evaluate())
                r = self.rows[-1]
                print(
                    f"[bench] {r['wall_time_s']:.0f} s {r['timesteps']} steps: success "
                    f"{100 * r['success_rate']:.0f}%, RMS median {100 * r['rms_median_m']:.1f}"
                    f" cm, lag {r['lag_mean_s']:.2f} s",
                    flush=True,
                )
            return time.perf_counter() - self.t0 < budget_s

        def evaluate(self) -> dict:
            norm = ObsNormalizer.from_vecnormalize(self.model.get_vec_normalize_env())
            agent = PPOAgent(self.model, norm, cfg, name="ppo")
            traj = rollout(agent, cfg, episodes, seed, env=self.env)
            rms, worst, lag = tracking_errors(
                traj.position, traj.target, traj.length, traj.dt, cfg.track.transient_s
            )
            return {
                "timesteps": int(self.num_timesteps),
                "wall_time_s": round(time.perf_counter() - self.t0, 1),
                "success_rate": float(traj.success.mean()),
                "crash_rate": float(np.mean(traj.reason != "time_limit")),
                "rms_median_m": float(np.nanmedian(rms)) if np.isfinite(rms).any() else np.inf,
                "rms_mean_m": float(np.nanmean(rms)) if np.isfinite(rms).any() else np.inf,
                "max_mean_m": float(np.nanmean(worst)) if np.isfinite(worst).any() else np.inf,
                "lag_mean_s": float(np.nanmean(lag)) if np.isfinite(lag).any() else np.nan,
            }

    return Curve()


def curve_table(rows: list[dict]) -> str:
    """The learning curve as a Markdown table."""
    lines = [
        "| wall time (s) | steps | success | crash | RMS median (cm) | RMS mean (cm) | "
        "max mean (cm) | lag (s) |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| {r['wall_time_s']:.0f} | {r['timesteps']} | {100 * r['success_rate']:.0f}% | "
            f"{100 * r['crash_rate']:.0f}% | {100 * r['rms_median_m']:.1f} | "
            f"{100 * r['rms_mean_m']:.1f} | {100 * r['max_mean_m']:.1f} | {r['lag_mean_s']:.2f} |"
        )
    return "\n".join(lines)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--config", default="track_ppo")
    p.add_argument("--set", dest="overrides", action="append", default=[])
    p.add_argument("--budget-s", type=float, default=TARGET_TIME_S)
    p.add_argument("--eval-every", type=int, default=400_000)
    p.add_argument("--episodes", type=int, default=50)
    p.add_argument("--seed", type=int, default=None)
    p.add_argument("--json", default=None, help="also write the result here")
    p.add_argument("--run-dir", default=None, help="keep the run here (default: a temp dir)")
    args = p.parse_args(argv)
    sets = [
        *args.overrides,
        "train.eval_freq=0",
        "train.checkpoint_freq=0",
        "train.progress_bar=false",
        "train.tensorboard=false",
    ]
    if args.seed is not None:
        sets.append(f"train.seed={args.seed}")
    cfg = load_train_config(args.config, sets)
    curve = tracking_curve(args.eval_every, args.episodes, args.budget_s)
    with tempfile.TemporaryDirectory() as tmp:
        res = train(
            cfg, run_dir=Path(args.run_dir or Path(tmp) / "run"), log=print, extra_callbacks=[curve]
        )
        curve.rows.append(curve.evaluate())  # the final policy
    print()
    print(curve_table(curve.rows))
    print(f"\n{res.summary['timesteps']} steps in {res.summary['wall_time_s']:.1f} s")
    hit = next((r for r in curve.rows if r["rms_median_m"] <= TARGET_RMS_M), None)
    ok = hit is not None and hit["wall_time_s"] <= TARGET_TIME_S
    where = "never" if hit is None else f"first at {hit['wall_time_s']:.0f} s"
    print(
        f"target (median RMS <= {100 * TARGET_RMS_M:.0f} cm within {TARGET_TIME_S:.0f} s): "
        f"{'MET' if ok else 'NOT MET'} ({where})"
    )
    if args.json:
        Path(args.json).write_text(json.dumps({"curve": curve.rows, "met": ok}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
