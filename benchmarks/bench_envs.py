"""Throughput of the quadgym environments (env-steps per second, whole ``step`` calls).

Times, on the hover task at its defaults (50 Hz control, RK4 with 1 substep, default
NEXT_STEP autoreset - episodes do end and reset inside the timed loop, nothing is skipped):

* the native ``QuadVectorEnv`` at N = 1, 64, 1024, 4096;
* ``gymnasium.vector.SyncVectorEnv`` over N = 64 single envs, for contrast (a Python loop);
* the single env from ``gym.make("quadgym/Hover-v0")`` (with Gymnasium's default wrappers),
  resetting when an episode ends.

Random actions are drawn before timing, so the figures are the env's cost alone. Each figure
is the best of several repeats (the machine is shared; the best run is the least disturbed),
with the median alongside.

Run:  python benchmarks/bench_envs.py [--quick] [--baseline DIR]

``--baseline DIR`` also times another checkout of quadgym in the same run (e.g. the commit
before a refactor: ``git worktree add /tmp/old <commit>``), interleaved with this one, so that
both see the same machine load, and prints both tables and the ratios.

Targets: >= 1,000,000 env-steps/s at N = 4096; >= 16,000 steps/s for the single env.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from collections.abc import Callable

import gymnasium as gym
import numpy as np

import quadgym  # noqa: F401  (registers the ids)
from quadgym.envs import QuadVectorEnv

ENV_ID = "quadgym/Hover-v0"
HERE = os.path.dirname(os.path.abspath(__file__))
NATIVE_SIZES = (1, 64, 1024, 4096)
SYNC_N = 64
TARGET_N4096 = 1_000_000.0
TARGET_SINGLE = 16_000.0
N_ACTIONS = 256  # pre-generated action batches, cycled


def best_rate(run: Callable[[int], None], target_s: float, repeats: int) -> tuple[float, float]:
    """Best and median step calls/s of ``run(k)`` (``k`` step calls), ~``target_s`` per repeat."""
    k = 1
    while True:  # warm up and calibrate the calls per repeat to about target_s
        t0 = time.perf_counter()
        run(k)
        elapsed = time.perf_counter() - t0
        if elapsed >= target_s / 8:
            break
        k *= 2
    k = max(1, int(k * target_s / elapsed))
    rates = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        run(k)
        rates.append(k / (time.perf_counter() - t0))
    return max(rates), statistics.median(rates)


def vector_runner(env, n: int) -> Callable[[int], None]:
    """Steps ``env`` (native or SyncVectorEnv, NEXT_STEP autoreset) with cycled random actions."""
    actions = np.random.default_rng(0).uniform(-1.0, 1.0, (N_ACTIONS, n, 4)).astype(np.float32)
    env.reset(seed=0)

    def run(steps: int) -> None:
        step = env.step
        for i in range(steps):
            step(actions[i % N_ACTIONS])

    return run


def single_runner(env) -> Callable[[int], None]:
    """Steps a single env, calling ``reset()`` when an episode ends (as any user must)."""
    actions = list(np.random.default_rng(0).uniform(-1.0, 1.0, (N_ACTIONS, 4)).astype(np.float32))
    env.reset(seed=0)

    def run(steps: int) -> None:
        step, reset = env.step, env.reset
        for i in range(steps):
            _, _, terminated, truncated, _ = step(actions[i % N_ACTIONS])
            if terminated or truncated:
                reset()

    return run


def measure(quick: bool) -> list[tuple[str, int, float, float]]:
    """Rows ``(label, N, best env-steps/s, median env-steps/s)`` of every configuration."""
    target_s, repeats = (0.25, 3) if quick else (1.0, 7)
    rows = []
    for n in NATIVE_SIZES:
        env = QuadVectorEnv(num_envs=n)
        best, med = best_rate(vector_runner(env, n), target_s, repeats)
        rows.append(("native QuadVectorEnv", n, best * n, med * n))
        env.close()

    sync = gym.vector.SyncVectorEnv([lambda: gym.make(ENV_ID) for _ in range(SYNC_N)])
    best, med = best_rate(vector_runner(sync, SYNC_N), target_s, repeats)
    rows.append(("SyncVectorEnv(single)", SYNC_N, best * SYNC_N, med * SYNC_N))
    sync.close()

    single = gym.make(ENV_ID)
    best, med = best_rate(single_runner(single), target_s, repeats)
    rows.append(("single gym.make", 1, best, med))
    single.close()
    return rows


def print_table(title: str, rows) -> None:
    """One table of :func:`measure` rows."""
    print(title)
    header = f"{'env':<24}{'N':>6}{'best env-steps/s':>18}{'median':>14}{'us/step call':>14}"
    print(header)
    print("-" * len(header))
    for label, n, best, med in rows:
        print(f"{label:<24}{n:>6}{best:>18,.0f}{med:>14,.0f}{n / best * 1e6:>14.1f}")
    print()


def measure_in_checkout(directory: str, module: str, function: str, *args):
    """``module.function(*args)`` (a benchmark of this folder, returning JSON-able data) run
    in a subprocess that imports quadgym from the checkout in ``directory``: the baseline of
    an old-versus-new timing in the same run (e.g. ``git worktree add /tmp/old <commit>``)."""
    directory = os.path.abspath(directory)
    code = (
        f"import json, sys; sys.path.insert(0, {directory!r}); sys.path.insert(0, {HERE!r})\n"
        f"import {module}, quadgym\n"
        f"assert quadgym.__file__.startswith({directory!r}), quadgym.__file__\n"
        f"print(json.dumps({module}.{function}(*{args!r})))"
    )
    env = {**os.environ, "PYTHONPATH": directory}
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def _baseline_rows(directory: str, quick: bool) -> list:
    """:func:`measure` of the checkout in ``directory``."""
    return [tuple(r) for r in measure_in_checkout(directory, "bench_envs", "measure", quick)]


def _best_of(a: list, b: list) -> list:
    """Row by row, the run with the higher best rate."""
    return [max(x, y, key=lambda r: r[2]) for x, y in zip(a, b)]


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print the table; returns 0 (targets are reported, not enforced)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="short run (fewer, shorter repeats)")
    parser.add_argument("--baseline", metavar="DIR", help="also time the quadgym checkout in DIR")
    args = parser.parse_args(argv)
    base = None
    if args.baseline and not os.path.isdir(os.path.join(args.baseline, "quadgym")):
        parser.error(f"--baseline {args.baseline!r} holds no quadgym package")
    rows = measure(args.quick)
    if args.baseline:  # A B B A: drifting load hits both checkouts alike
        baseline = os.path.abspath(args.baseline)
        base = _best_of(_baseline_rows(baseline, args.quick), _baseline_rows(baseline, args.quick))
        rows = _best_of(rows, measure(args.quick))

    print(
        f"quadgym env benchmark: {ENV_ID}, 50 Hz, RK4 x1, NEXT_STEP autoreset, random actions, "
        f"{'quick' if args.quick else 'full'} run"
    )
    print_table("this checkout", rows)
    if base is not None:
        print_table(f"baseline {args.baseline}", base)
        for (label, n, best, _), (_, _, old, _) in zip(rows, base):
            print(f"{label:<24}{n:>6}  new/baseline {best / old:5.2f}x")
        print()
    native = {n: b for label, n, b, _ in rows if label.startswith("native")}
    sync_rate = rows[len(NATIVE_SIZES)][2]
    single_rate = rows[-1][2]
    print(f"native vs SyncVectorEnv at N={SYNC_N}: {native[SYNC_N] / sync_rate:.1f}x")
    for label, value, target in (
        ("native N=4096 env-steps/s", native[4096], TARGET_N4096),
        ("single env steps/s", single_rate, TARGET_SINGLE),
    ):
        verdict = "OK" if value >= target else "MISSED"
        print(f"target {label} >= {target:,.0f}: {value:,.0f} {verdict}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
