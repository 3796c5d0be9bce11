"""Time-to-target of the robust hover PPO (``configs/hover_robust_ppo.yaml``).

Trains the config (stopped after ``--budget-s``), saving a checkpoint every ``--every`` steps,
then evaluates every checkpoint on the target grids with training-time randomization off
(the evaluation library's fixed cells, ``--episodes`` seeded starts per cell):

* mass {0.7, 0.85, 1, 1.15, 1.3} x wind mean {0, 2, 4} m/s (the config's gust model),
* tau_motor {x0.5, x1, x2} x actuation latency {0, 1, 2} steps (no wind),
* nominal (no wind, nominal vehicle): median final error.

Target (issue "training in seconds"): >= 95 % success in every cell of both grids and a nominal
median final error <= 2 cm within 180 s of training wall time on the nominal machine (where
``reference_workload.py`` prints 0.9 s; the time here is scaled by the mean of the figures
printed before and after the run). Prints, per checkpoint, the training wall time, the worst
cell of each grid and the nominal error, then the first checkpoint meeting the target.

    python benchmarks/bench_train_robust.py --seed 0
    for s in 0 1 2; do python benchmarks/bench_train_robust.py --seed $s; done
    # what the README quotes (checkpoints every 2M steps, 50 starts per cell):
    python benchmarks/bench_train_robust.py --seed 1 --every 2000000 --episodes 50
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
from pathlib import Path

from bench_train_hover import stop_after
from reference import NOMINAL_S, machine_scale, reference_s

from quadgym.evaluation import EvalRequest, resolve, run_plan
from quadgym.training import load_train_config, train

TARGET_TIME_S = 180.0  # on the nominal machine
TARGET_SUCCESS = 0.95
TARGET_MEDIAN_M = 0.02
# grid -> (axes, --set overrides); the tau x latency cells are flown without wind, as the
# preset does on the packaged hover config.
GRIDS = {
    "mass_x_wind": (["mass=0.7,0.85,1,1.15,1.3", "wind.mean_speed_m_s=0,2,4"], []),
    "tau_motor_x_latency": (
        ["tau_motor=0.5,1,2", "latency.action_steps=0,1,2"],
        ["wind.enabled=false"],
    ),
}


def checkpoint_run(run_dir: Path, steps: int, out: Path) -> Path:
    """A run directory holding checkpoint ``steps`` as its model (for PPOAgent.from_run)."""
    ck = run_dir / "checkpoints"
    out.mkdir(parents=True, exist_ok=True)
    shutil.copy(ck / f"rl_model_{steps}_steps.zip", out / "model.zip")
    shutil.copy(ck / f"rl_model_vecnormalize_{steps}_steps.pkl", out / "vecnormalize.pkl")
    shutil.copy(run_dir / "config.yaml", out / "config.yaml")
    return out


def evaluate(run: Path, episodes: int, out: Path) -> dict:
    """Worst cell of each target grid and the nominal median final error of one run."""
    res = {}
    quiet = lambda *_: None  # noqa: E731
    for name, (axes, sets) in GRIDS.items():
        req = EvalRequest(
            policy=[str(run)],
            grid=axes,
            overrides=sets,
            episodes=episodes,
            plots=False,
            out=str(out / name),
        )
        (result,) = run_plan(resolve(req, warn=quiet), command=["bench"], log=quiet)
        worst = min(result.rows, key=lambda r: r["success_rate"])
        res[name] = {
            "min_success": worst["success_rate"],
            "worst_cell": worst["cell"],
            "cells": [(r["cell"], r["success_rate"]) for r in result.rows],
        }
    req = EvalRequest(
        policy=[str(run)],
        overrides=["wind.enabled=false"],
        episodes=episodes,
        plots=False,
        out=str(out / "nominal"),
    )
    (result,) = run_plan(resolve(req, warn=quiet), command=["bench"], log=quiet)
    res["nominal_median_m"] = result.rows[0]["final_error_median_m"]
    res["nominal_success"] = result.rows[0]["success_rate"]
    return res


def meets(r: dict) -> bool:
    """All targets except time."""
    return (
        all(r[g]["min_success"] >= TARGET_SUCCESS for g in GRIDS)
        and r["nominal_median_m"] <= TARGET_MEDIAN_M
    )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--config", default="hover_robust_ppo")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--budget-s", type=float, default=600.0, help="training wall time here")
    ap.add_argument("--every", type=int, default=1_000_000, help="checkpoint period (steps)")
    ap.add_argument("--episodes", type=int, default=100, help="starts per grid cell")
    ap.add_argument("--set", nargs="+", action="extend", default=[], metavar="KEY=VALUE")
    ap.add_argument("--json", help="write the results here")
    ap.add_argument("--keep", help="keep the run directory here (default: a temporary one)")
    args = ap.parse_args(argv)
    sets = [
        *args.set,
        f"train.seed={args.seed}",
        f"train.checkpoint_freq={args.every}",
        f"train.eval_freq={args.every}",
        "train.eval_episodes=50",
        "train.progress_bar=false",
        "train.tensorboard=false",
    ]
    cfg = load_train_config(args.config, sets)
    ref = reference_s()
    print(f"reference workload: {ref} s (nominal {NOMINAL_S} s)", flush=True)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        run_dir = Path(args.keep) if args.keep else Path(tmp) / "run"
        res = train(cfg, run_dir=run_dir, log=print, extra_callbacks=[stop_after(args.budget_s)])
        after = reference_s()  # the machine's speed around the training, not the evaluation
        wall = {h["timesteps"]: h["wall_time_s"] for h in res.history}
        steps = sorted(
            int(p.stem.split("_")[2])
            for p in (run_dir / "checkpoints").glob("rl_model_*_steps.zip")
        )
        for s in steps:
            run = checkpoint_run(run_dir, s, Path(tmp) / f"ck{s}")
            r = evaluate(run, args.episodes, Path(tmp) / f"eval{s}")
            r |= {"timesteps": s, "wall_time_s": wall.get(s, float("nan"))}
            rows.append(r)
            print(
                f"{s:>9} steps {r['wall_time_s']:7.1f} s: worst mass x wind "
                f"{100 * r['mass_x_wind']['min_success']:.0f}% "
                f"{r['mass_x_wind']['worst_cell']}, worst tau x latency "
                f"{100 * r['tau_motor_x_latency']['min_success']:.0f}% "
                f"{r['tau_motor_x_latency']['worst_cell']}, nominal "
                f"{100 * r['nominal_success']:.0f}% / {100 * r['nominal_median_m']:.2f} cm",
                flush=True,
            )
    print(f"reference workload after the training: {after} s")
    scale = machine_scale(ref, after) or 1.0
    hit = next((r for r in rows if meets(r)), None)
    print(f"\ntraining: {res.summary['timesteps']} steps in {res.summary['wall_time_s']:.1f} s")
    ok = hit is not None and hit["wall_time_s"] / scale <= TARGET_TIME_S
    if hit is None:
        print("target NOT reached by any checkpoint")
    else:
        print(
            f"time to target: {hit['wall_time_s']:.1f} s ({hit['timesteps']} steps) = "
            f"{hit['wall_time_s'] / scale:.1f} s on the nominal machine (x{scale:.2f}) -> "
            f"{'PASS' if ok else 'too slow'} (target {TARGET_TIME_S:.0f} s nominal)"
        )
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
