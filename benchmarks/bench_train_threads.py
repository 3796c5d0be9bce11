"""Training throughput of PPO on hover, variants timed in the same run (interleaved rounds).

Each variant trains ``--steps`` env steps from scratch in a process of its own (no periodic
evaluation, no checkpoints) and reports env-steps/s of ``model.learn``; the rounds alternate
the variants so a change of the machine's load hits them alike. Prints the median per
variant, its ratio to the first, and the reference workload's figure.

    python benchmarks/bench_train_threads.py
    python benchmarks/bench_train_threads.py --variant base: --variant new:ppo.n_epochs=3
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from reference import reference_s

DEFAULT_VARIANTS = [
    "tanh, 1 thread:ppo.policy_kwargs.activation_fn=tanh",
    "tanh, updates on 2:ppo.policy_kwargs.activation_fn=tanh,train.update_threads=2",
    "relu, 1 thread:ppo.policy_kwargs.activation_fn=relu",
    "relu, updates on 2:ppo.policy_kwargs.activation_fn=relu,train.update_threads=2",
]
CHILD = """
import json, sys, time, tempfile
from pathlib import Path
from quadgym.training import load_train_config, train
sets = json.loads(sys.argv[1])
cfg = load_train_config(sys.argv[2], sets)
with tempfile.TemporaryDirectory() as tmp:
    res = train(cfg, run_dir=Path(tmp) / "run", log=None)
print(json.dumps({"steps_per_s": res.summary["steps_per_s"]}))
"""


def measure(config: str, sets: list[str], steps: int) -> float:
    """env-steps/s of one training of ``steps`` steps in a fresh process."""
    fixed = [
        f"train.total_timesteps={steps}",
        "train.eval_freq=0",
        "train.checkpoint_freq=0",
        "train.eval_episodes=1",
        "train.progress_bar=false",
        "train.tensorboard=false",
    ]
    out = subprocess.run(
        [sys.executable, "-c", CHILD, json.dumps([*sets, *fixed]), config],
        capture_output=True,
        text=True,
        check=True,
    )
    return float(json.loads(out.stdout.strip().splitlines()[-1])["steps_per_s"])


def main(argv=None) -> int:
    """Interleaved rounds over the variants; the medians and their ratios."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--config", default="hover_ppo")
    p.add_argument("--steps", type=int, default=262_144)
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument(
        "--variant",
        action="append",
        default=None,
        help="NAME:KEY=VALUE,KEY=VALUE (default: tanh/relu x 1/2 update threads)",
    )
    args = p.parse_args(argv)
    variants = []
    for v in args.variant or DEFAULT_VARIANTS:
        name, _, sets = v.partition(":")
        variants.append((name, [s for s in sets.split(",") if s]))
    print(f"reference workload: {reference_s()} s (nominal 0.9 s)")
    rates: dict[str, list[float]] = {name: [] for name, _ in variants}
    for r in range(args.rounds):
        for name, sets in variants:
            rates[name].append(measure(args.config, sets, args.steps))
            print(f"round {r}: {name}: {rates[name][-1]:.0f} steps/s", flush=True)
    base = statistics.median(rates[variants[0][0]])
    print(f"\n| variant ({args.config}, {args.steps} steps) | steps/s (median) | vs first |")
    print("|---|---:|---:|")
    for name, _ in variants:
        med = statistics.median(rates[name])
        print(f"| {name} | {med:.0f} | {med / base:.2f}x |")
    print(f"reference workload after: {reference_s()} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
