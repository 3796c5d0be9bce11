"""Race-v0 throughput against Hover-v0 in the same run (env-steps/s, whole ``step`` calls).

    cd benchmarks && PYTHONPATH=.. python bench_race_env.py [--n 4096] [--track technical]
        [--rays 16] [--seconds 1] [--repeats 3] [--baseline DIR]

Times the native ``QuadVectorEnv`` at N envs with random actions (NEXT_STEP autoreset, so
episodes end and reset inside the timed loop) for: the hover env at its defaults (1 physics
substep); hover at 2 substeps; Race-v0 at configs/task/race.yaml (1 substep, as hover:
every gate pass and contact checked on it, range sensor off); Race-v0 at 2 substeps (the
physics of race_ppo.yaml's rate loop); Race-v0 with K range rays. Rows are interleaved
(hover, race, ..., hover, race, ...) so they see the same load; each figure is the best of
``--repeats`` (the machine is shared), and "x hover" divides by the hover row of the same run.

``--baseline DIR`` also times the quadgym checkout in DIR (e.g. ``git worktree add /tmp/old
<commit>``) in a subprocess, A B B A with this one, and prints its rows and new/old.
The reference workload (``/work/shared/bench/reference_workload.py``, about 0.9 s on the
nominal machine) is timed first and printed, to scale the figures.

Target (issue 18): race (sensor off) >= 0.6x hover at N = 4096.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

REFERENCE = Path("/work/shared/bench/reference_workload.py")
HOVER = "hover (defaults: 1 substep)"
RACE = "race (race.yaml: 1 substep, sensor off)"
TARGET = 0.6


def rows(track: str, rays: int) -> dict[str, tuple[str, dict]]:
    """Label -> (task, config) of each timed env (merged onto configs/task/<task>.yaml)."""
    race = {"race": {"track": track}}
    return {
        HOVER: ("hover", {}),
        "hover (2 substeps)": ("hover", {"physics_substeps": 2}),
        RACE: ("race", race),
        "race (2 substeps, sensor off)": ("race", race | {"physics_substeps": 2}),
        f"race (1 substep, {rays} rays)": ("race", {"race": {"track": track, "range_rays": rays}}),
    }


def measure(n: int, track: str, rays: int, seconds: float, repeats: int) -> dict[str, float]:
    """Best env-steps/s of every row, the rows interleaved round by round."""
    from bench_envs import best_rate, vector_runner

    from quadgym.envs import QuadVectorEnv

    envs = {
        label: QuadVectorEnv(n, task=task, **cfg)
        for label, (task, cfg) in rows(track, rays).items()
    }
    runners = {label: vector_runner(env, n) for label, env in envs.items()}
    best = dict.fromkeys(envs, 0.0)
    for _ in range(repeats):  # interleaved rounds: every row sees the same load
        for label, run in runners.items():
            best[label] = max(best[label], best_rate(run, seconds, 1)[0] * n)
    for env in envs.values():
        env.close()
    return best


def baseline(directory: str, args) -> dict[str, float]:
    """:func:`measure` of the checkout in ``directory``."""
    from bench_envs import measure_in_checkout

    call = (args.n, args.track, args.rays, args.seconds, args.repeats)
    return measure_in_checkout(directory, "bench_race_env", "measure", *call)


def reference_seconds() -> str:
    """The reference workload's printed time (s), or why there is none."""
    if not REFERENCE.is_file():
        return f"n/a ({REFERENCE} not found)"
    out = subprocess.run([sys.executable, str(REFERENCE)], capture_output=True, text=True)
    return out.stdout.strip().splitlines()[-1] if out.stdout.strip() else "n/a"


def best_of(a: dict, b: dict) -> dict:
    """Row by row, the higher rate."""
    return {k: max(a[k], b[k]) for k in a}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=4096)
    ap.add_argument("--track", default="technical")
    ap.add_argument("--rays", type=int, default=16)
    ap.add_argument("--seconds", type=float, default=1.0)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--baseline", metavar="DIR", help="also time the quadgym checkout in DIR")
    args = ap.parse_args()
    if args.baseline and not (Path(args.baseline) / "quadgym").is_dir():
        ap.error(f"--baseline {args.baseline!r} holds no quadgym package")
    print(f"reference workload: {reference_seconds()} s (nominal machine 0.9 s)")
    new = measure(args.n, args.track, args.rays, args.seconds, args.repeats)
    old = None
    if args.baseline:  # A B B A: a drifting load hits both checkouts alike
        directory = str(Path(args.baseline).resolve())
        old = baseline(directory, args)
        new = best_of(new, measure(args.n, args.track, args.rays, args.seconds, args.repeats))
        old = best_of(old, baseline(directory, args))
    print(f"N = {args.n}, track {args.track}: env-steps/s (best of {args.repeats} interleaved)")
    head = f"  {'env':42s} {'env-steps/s':>12} {'x hover':>8}"
    print(head + (f" {'baseline':>12} {'x hover':>8} {'new/old':>8}" if old else ""))
    for label, rate in new.items():
        line = f"  {label:42s} {rate:12,.0f} {rate / new[HOVER]:8.2f}"
        if old:
            line += f" {old[label]:12,.0f} {old[label] / old[HOVER]:8.2f} {rate / old[label]:8.2f}"
        print(line)
    ratio = new[RACE] / new[HOVER]
    verdict = "met" if ratio >= TARGET else "not met"
    print(f"target race (race.yaml, sensor off) >= {TARGET}x hover: {ratio:.2f}x, {verdict}")


if __name__ == "__main__":
    main()
