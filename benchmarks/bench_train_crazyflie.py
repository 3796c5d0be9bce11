"""Crazyflie hover in seconds: PPO with ``configs/hover_crazyflie_ppo.yaml`` over seeds 0-4.

The hover benchmark (``bench_train_hover.py --seeds``) on this config: each seed in a process
of its own, timed from its launch to the first evaluation (100 unseen seeded starts) with
>= 95 % success and a median final error <= 2 cm; prints the time per seed, their median and
maximum and the reference workload's figure (the issue's 18 s target holds where it prints
~0.9 s: scale by its ratio elsewhere).

    python benchmarks/bench_train_crazyflie.py [--seeds 0 1 2 3 4] [--budget-s 120]
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_train_hover

TARGET_TIME_S = 18.0


def main(argv=None) -> int:
    """The hover benchmark over seeds 0-4 (default) on the Crazyflie config and target."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if "--seeds" not in argv and "--seed" not in argv:
        argv += ["--seeds", "0", "1", "2", "3", "4"]
    return bench_train_hover.main(
        argv,
        config="hover_crazyflie_ppo",
        eval_every=100_000,
        targets=(0.95, TARGET_TIME_S, 0.02),
        description=__doc__.splitlines()[0],
    )


if __name__ == "__main__":
    sys.exit(main())
