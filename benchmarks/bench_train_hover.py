"""Learnability of quadgym/Hover-v0: PPO from scratch with the default train config.

Trains ``configs/hover_ppo.yaml`` (or ``--config``; its ``train.total_timesteps``, stopped
early after ``--budget-s``) and evaluates every ``--eval-every`` steps on ``--episodes``
episodes (vectorized, deterministic policy, an evaluation seed of its own). Success = final
position error < 0.1 m at the 10 s time limit (``info["is_success"]``), starts within +/-1 m,
+/-0.3 rad. Prints the learning curve and the time to the target **from the command's
start**: the interpreter's launch to the moment the policy that met the target existed
(imports, set-up and training; the benchmark's own evaluations are left out, each row's
``train_time_s``, as a user's run would not make them). ``wall`` columns include them.

``--seeds 0 1 2 3 4`` runs each seed in a process of its own (so each counts its own
imports) and prints the time per seed, their median and maximum, and the reference
workload's figure (the issue's wall-time targets hold where it prints about 0.9 s).

Target on a 2-core CPU (nominal): >= 95 % success with a median final error <= 2 cm in <= 10 s
from the command's start, median over seeds 0-4, no seed over 15 s.

    python benchmarks/bench_train_hover.py --seeds 0 1 2 3 4
    python benchmarks/bench_train_hover.py --set ppo.n_epochs=3 --seed 1
"""

from __future__ import annotations

import time

T_IMPORT = time.time()  # before the heavy imports: a stand-alone run counts them

import argparse  # noqa: E402
import json  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
from pathlib import Path  # noqa: E402

from reference import NOMINAL_S, machine_scale, reference_s  # noqa: E402  (benchmarks/reference.py, run as a script)

from quadgym.training import load_train_config, train  # noqa: E402

TARGET_TIME_S = 10.0
TARGET_SUCCESS = 0.95
TARGET_MEDIAN_M = 0.02


def stop_after(seconds: float):
    """SB3 callback stopping training once ``seconds`` of wall time have passed."""
    from stable_baselines3.common.callbacks import BaseCallback

    class StopAfter(BaseCallback):
        def _on_training_start(self) -> None:
            self.t0 = time.perf_counter()

        def _on_step(self) -> bool:
            return time.perf_counter() - self.t0 < seconds

    return StopAfter()


def from_start(row: dict, out: dict) -> float:
    """Seconds from the command's start to the policy of evaluation ``row``."""
    return out["startup_s"] + row.get("train_time_s", row["wall_time_s"])


def curve_table(rows: list[dict], out: dict) -> str:
    lines = [
        "| from start (s) | wall (s) | steps | success | median final error (cm) |",
        "|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| {from_start(r, out):.1f} | {r['wall_time_s']:.1f} | {r['timesteps']} | "
            f"{100 * r['success_rate']:.0f}% | {100 * r['final_error_median_m']:.2f} |"
        )
    return "\n".join(lines)


def first_reaching(rows: list[dict], success: float, median_m: float | None = None):
    """First evaluation with success rate >= ``success`` (and median final error <= median_m)."""
    for r in rows:
        if r["success_rate"] >= success and (
            median_m is None or r["final_error_median_m"] <= median_m
        ):
            return r
    return None


def run(
    config: str,
    overrides: list[str],
    budget_s: float,
    eval_every: int,
    episodes: int,
    seed: int | None = None,
    run_dir: str | None = None,
    launched_at: float | None = None,
    stop_at: tuple[float, float | None] | None = None,
) -> dict:
    """Train ``config`` for ``budget_s`` seconds, evaluating every ``eval_every`` steps.

    ``launched_at``: ``time.time()`` when the command started (default: this module's import).
    ``stop_at``: ``(success, median_m)``: stop at the first evaluation that meets them.
    """

    def on_eval(row: dict) -> bool:
        return stop_at is None or first_reaching([row], *stop_at) is None

    sets = [
        *overrides,
        f"train.eval_freq={eval_every}",
        f"train.eval_episodes={episodes}",
        "train.checkpoint_freq=0",
        "train.progress_bar=false",
        "train.tensorboard=false",
    ]
    if seed is not None:
        sets.append(f"train.seed={seed}")
    cfg = load_train_config(config, sets)
    with tempfile.TemporaryDirectory() as tmp:
        startup_s = time.time() - (T_IMPORT if launched_at is None else launched_at)
        res = train(
            cfg,
            run_dir=Path(run_dir or Path(tmp) / "run"),
            log=print,
            extra_callbacks=[stop_after(budget_s)],
            on_eval=on_eval,
        )
    return {
        "config": config,
        "overrides": overrides,
        "seed": cfg.train.seed,
        "num_envs": cfg.train.num_envs,
        "torch_threads": cfg.train.torch_threads,
        "startup_s": round(startup_s, 3),
        "curve": res.history,
        "timesteps": res.summary["timesteps"],
        "wall_time_s": res.summary["wall_time_s"],
        "steps_per_s": res.summary["steps_per_s"],
        "eval_time_s": res.summary["eval_time_s"],
        "final_eval": res.summary["final_eval"],
    }


def report(out: dict, success: float, time_s: float, median_m: float | None) -> bool:
    """Print the curve and whether the target was met; returns that."""
    print()
    print(curve_table(out["curve"], out))
    fe = out["final_eval"]
    print(
        f"\nstart-up (launch to training) {out['startup_s']:.1f} s; {out['timesteps']} steps in "
        f"{out['wall_time_s']:.1f} s ({out['steps_per_s']:.0f} steps/s incl. "
        f"{out['eval_time_s']:.1f} s evaluation)"
    )
    print(
        f"final ({fe['episodes']} episodes): success {100 * fe['success_rate']:.1f}%, "
        f"median final error {100 * fe['final_error_median_m']:.2f} cm, "
        f"mean reward {fe['mean_reward']:.1f}, mean length {fe['mean_length']:.0f} steps"
    )
    hit = first_reaching(out["curve"], success)
    if hit is None:
        print(f"never reached {100 * success:.0f}% success")
    else:
        print(
            f"first >= {100 * success:.0f}% success: {from_start(hit, out):.1f} s from the start, "
            f"{hit['timesteps']} steps (median final error "
            f"{100 * hit['final_error_median_m']:.2f} cm)"
        )
    goal = f">= {100 * success:.0f}% success"
    if median_m is not None:
        goal += f" with median final error <= {100 * median_m:.0f} cm"
    both = first_reaching(out["curve"], success, median_m)
    if both is not None and median_m is not None:
        t = from_start(both, out)
        print(f"first {goal}: {t:.1f} s from the start, {both['timesteps']} steps")
    ok = both is not None and from_start(both, out) <= time_s
    print(f"target ({goal} within {time_s:.0f} s): {'MET' if ok else 'NOT MET'}")
    out["target"] = {
        "success": success,
        "time_s": time_s,
        "median_m": median_m,
        "met": ok,
        "first_success": hit,
        "first_both": both,
        "time_to_target_s": None if both is None else round(from_start(both, out), 2),
    }
    return ok


def run_seeds(args, targets: tuple) -> None:
    """Each seed in a process of its own, timed from its launch; per-seed times, median, max."""
    success, time_s, median_m = targets
    ref = reference_s()
    print(f"reference workload: {ref} s (nominal {NOMINAL_S} s)")
    times: dict[int, float | None] = {}
    for seed in args.seeds:
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "out.json"
            cmd = [sys.executable, __file__, "--config", args.config, "--seed", str(seed)]
            for o in args.overrides:
                cmd += ["--set", o]
            cmd += ["--budget-s", str(args.budget_s), "--eval-every", str(args.eval_every)]
            cmd += ["--episodes", str(args.episodes), "--json", str(path)]
            cmd += ["--target", repr(success), repr(time_s), repr(median_m)]
            cmd += ["--stop-at-target"] if args.stop_at_target else []
            cmd += ["--launched-at", repr(time.time())]
            subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
            out = json.loads(path.read_text())
        t = out["target"]["time_to_target_s"]
        times[seed] = t
        fe = out["final_eval"]
        print(
            f"seed {seed}: {'not reached' if t is None else f'{t:.1f} s'} to target "
            f"(start-up {out['startup_s']:.1f} s; {out['timesteps']} steps in "
            f"{out['wall_time_s']:.1f} s, {out['steps_per_s']:.0f} steps/s; final "
            f"{100 * fe['success_rate']:.0f}% / {100 * fe['final_error_median_m']:.2f} cm)",
            flush=True,
        )
    after = reference_s()
    print(f"reference workload after: {after} s")
    scale = machine_scale(ref, after) or 1.0  # the machine's speed over the whole run
    reached = [t for t in times.values() if t is not None]
    if len(reached) < len(times):
        print(f"not reached on {len(times) - len(reached)} of {len(times)} seeds")
    if reached:
        med, worst = statistics.median(reached), max(reached)
        print(
            f"median {med:.1f} s, max {worst:.1f} s from the start over seeds {args.seeds} "
            f"(= {med / scale:.1f} / {worst / scale:.1f} s scaled to the nominal machine by the "
            f"mean reference, x{scale:.2f}; target: median <= {time_s:.0f} s)"
        )


def main(
    argv=None,
    config: str = "hover_ppo",
    eval_every: int = 65_536,
    targets: tuple = (TARGET_SUCCESS, TARGET_TIME_S, TARGET_MEDIAN_M),
    description: str | None = None,
) -> int:
    """Command line of the learnability benchmarks (defaults: hover and its targets)."""
    p = argparse.ArgumentParser(description=description or __doc__.splitlines()[0])
    p.add_argument("--config", default=config)
    p.add_argument("--set", dest="overrides", action="append", default=[])
    p.add_argument("--budget-s", type=float, default=300.0, help="stop training after this")
    p.add_argument("--eval-every", type=int, default=eval_every)
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--seed", type=int, default=None)
    p.add_argument("--seeds", type=int, nargs="+", default=None, help="one process per seed")
    p.add_argument("--json", default=None, help="also write the result here")
    p.add_argument("--run-dir", default=None, help="keep the run here (default: a temp dir)")
    p.add_argument(
        "--stop-at-target", action="store_true", help="end a run at its first target evaluation"
    )
    p.add_argument("--launched-at", type=float, default=None, help=argparse.SUPPRESS)
    p.add_argument("--target", nargs=3, default=None, help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.target:  # a --seeds child: the parent's targets
        targets = tuple(None if v == "None" else float(v) for v in args.target)
    if args.seeds:
        run_seeds(args, targets)
        return 0
    out = run(
        args.config,
        args.overrides,
        args.budget_s,
        args.eval_every,
        args.episodes,
        args.seed,
        args.run_dir,
        args.launched_at,
        (targets[0], targets[2]) if args.stop_at_target else None,
    )
    report(out, *targets)
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
