"""Single-env throughput of this checkout against another one, interleaved in one run.

Times, on ``quadgym/Hover-v0`` at its defaults (50 Hz, RK4 x1):

* ``single``: one env from ``gym.make`` (Gymnasium's default wrappers), ``env.step`` with a
  fixed action (a = 0, hover), ``reset()`` by hand when an episode ends;
* ``vector``: the native ``QuadVectorEnv`` at N = 4096 (``--num-envs``), the same action,
  NEXT_STEP autoreset.

Each checkout runs in worker processes of its own (both hold a package named ``quadgym``;
``--workers`` per checkout, 2 by default, since one process's speed varies by a few percent
with its memory layout); the parent asks the workers in turn, A B A B ... then back, for one
timed batch each, so drifting load on a shared machine hits both alike. Printed per figure:
best and median env-steps/s of each checkout, the median of the per-round ratios
new/baseline, and the reference workload's time before and after the timing
(``/work/shared/bench/reference_workload.py``; the issues' targets hold where it prints 0.9 s;
the target is scaled by the mean of the two).

Run:  python benchmarks/bench_single_env.py --baseline DIR [--rounds 9] [--only single]
(``DIR`` e.g. the commit before a change: ``git worktree add /tmp/old <commit>``.) Without
``--baseline`` only this checkout is timed.

Target: single env >= 12,000 env-steps/s where the reference workload prints 0.9 s.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path
from statistics import median

from reference import NOMINAL_S, machine_scale, reference_s

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
ENV_ID = "quadgym/Hover-v0"
TARGET_SINGLE = 12_000.0


def _worker(checkout: str, num_envs: int) -> None:
    """Serve timing requests on stdin (``single K`` / ``vector K``): reply the seconds."""
    sys.path.insert(0, checkout)
    import gymnasium as gym
    import numpy as np

    import quadgym
    from quadgym.envs import QuadVectorEnv

    if not quadgym.__file__.startswith(checkout):
        raise SystemExit(f"imported {quadgym.__file__}, not the checkout {checkout}")
    single = gym.make(ENV_ID)
    single.reset(seed=0)
    action = np.zeros(4, np.float32)
    vector = QuadVectorEnv(num_envs=num_envs)
    vector.reset(seed=0)
    actions = np.zeros((num_envs, 4), np.float32)

    def run_single(k: int) -> None:
        step, reset = single.step, single.reset
        for _ in range(k):
            _, _, terminated, truncated, _ = step(action)
            if terminated or truncated:
                reset()

    def run_vector(k: int) -> None:
        for _ in range(k):
            vector.step(actions)

    runs = {"single": run_single, "vector": run_vector}
    print("ready", flush=True)
    for line in sys.stdin:
        name, k = line.split()
        t0 = time.perf_counter()
        runs[name](int(k))
        print(time.perf_counter() - t0, flush=True)


class Worker:
    """A worker process timing one checkout."""

    def __init__(self, checkout: Path, num_envs: int) -> None:
        self.checkout = checkout
        env = {**os.environ, "PYTHONPATH": str(checkout)}
        args = [sys.executable, __file__, "--worker", str(checkout), "--num-envs", str(num_envs)]
        self.proc = subprocess.Popen(
            args, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env
        )
        if self.proc.stdout.readline().strip() != "ready":
            raise RuntimeError(f"the worker of {checkout} did not start")

    def seconds(self, name: str, steps: int) -> float:
        """Wall seconds of ``steps`` step calls of figure ``name``."""
        self.proc.stdin.write(f"{name} {steps}\n")
        self.proc.stdin.flush()
        return float(self.proc.stdout.readline())

    def close(self) -> None:
        self.proc.stdin.close()
        self.proc.wait()


def interleaved(workers: list[Worker], name: str, steps: int, rounds: int) -> list[list[float]]:
    """Calls/s of each worker per round, the workers in turn (after one warm-up batch each)."""
    for w in workers:
        w.seconds(name, steps)
    rates: list[list[float]] = [[] for _ in workers]
    for r in range(rounds):
        order = range(len(workers)) if r % 2 == 0 else reversed(range(len(workers)))
        for i in order:  # A B, B A, ...: no worker always runs first
            rates[i].append(steps / workers[i].seconds(name, steps))
    return rates


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", metavar="DIR", help="also time the quadgym checkout in DIR")
    parser.add_argument("--rounds", type=int, default=9, help="timed batches per worker")
    parser.add_argument(
        "--workers", type=int, default=2, help="worker processes per checkout (default 2)"
    )
    parser.add_argument("--single-steps", type=int, default=3000, help="steps per single batch")
    parser.add_argument("--vector-steps", type=int, default=40, help="steps per vector batch")
    parser.add_argument("--num-envs", type=int, default=4096, help="N of the vector figure")
    parser.add_argument(
        "--only", choices=("single", "vector"), help="time one figure (default: both)"
    )
    parser.add_argument("--worker", metavar="DIR", help=argparse.SUPPRESS)
    return parser


def _report(checkouts, figures, results) -> None:
    """The table: best and median env-steps/s per checkout, and the median per-round ratio."""
    header = f"{'figure':<8}{'N':>6}  {'checkout':<34}{'best env-steps/s':>18}{'median':>12}"
    print(header)
    print("-" * len(header))
    for name, n, _ in figures:
        per_round = []  # (checkout) -> the mean rate of its workers, round by round
        for checkout, worker_rates in zip(checkouts, results[name]):
            rates = [r * n for wr in worker_rates for r in wr]
            print(f"{name:<8}{n:>6}  {checkout!s:<34}{max(rates):>18,.0f}{median(rates):>12,.0f}")
            per_round.append([statistics.fmean(r) for r in zip(*worker_rates)])
        if len(checkouts) == 2:
            ratio = median(a / b for a, b in zip(*per_round))
            print(f"{name:<8}{n:>6}  new/baseline, median of the per-round ratios: {ratio:.2f}x")


def main(argv: list[str] | None = None) -> int:
    """Time the figures and print them; returns 0 (the target is reported, not enforced)."""
    parser = _parser()
    args = parser.parse_args(argv)
    if args.worker:
        _worker(args.worker, args.num_envs)
        return 0
    checkouts = [ROOT]
    if args.baseline:
        base = Path(args.baseline).resolve()
        if not (base / "quadgym").is_dir():
            parser.error(f"--baseline {args.baseline!r} holds no quadgym package")
        checkouts.append(base)
    figures = [
        (name, n, k)
        for name, n, k in (
            ("single", 1, args.single_steps),
            ("vector", args.num_envs, args.vector_steps),
        )
        if args.only in (None, name)
    ]
    ref_before = reference_s()
    # Several processes per checkout, alternating: a process's own speed (its memory layout,
    # the core it lands on) varies by a few percent, which one process per side would read
    # as a difference between the checkouts.
    workers = [Worker(c, args.num_envs) for _ in range(args.workers) for c in checkouts]
    try:
        results = {}
        for name, _, k in figures:
            rates = interleaved(workers, name, k, args.rounds)
            results[name] = [rates[i :: len(checkouts)] for i in range(len(checkouts))]
    finally:
        for w in workers:
            w.close()
    print(f"{ENV_ID}, 50 Hz, RK4 x1, fixed action (hover), {args.rounds} interleaved rounds")
    _report(checkouts, figures, results)
    refs = [ref_before, reference_s()]
    print(
        f"reference workload before / after: {refs[0]} / {refs[1]} s (the targets hold where "
        f"it prints {NOMINAL_S})"
    )
    if "single" not in results:
        return 0
    single = median(r for wr in results["single"][0] for r in wr)
    if None in refs:  # no reference workload on this machine
        return 0
    scaled = TARGET_SINGLE / machine_scale(*refs)
    verdict = "OK" if single >= scaled else "MISSED"
    print(
        f"target single env >= {TARGET_SINGLE:,.0f} steps/s nominal = {scaled:,.0f} here (at the "
        f"mean reference): {single:,.0f} (median) {verdict}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
