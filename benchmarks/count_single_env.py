"""Instructions per single-env step, counted by valgrind: a figure a loaded machine cannot move.

The loop of ``bench_single_env.py``'s ``single`` figure (``gym.make("quadgym/Hover-v0")``,
``env.step`` with the hover action, ``reset()`` by hand) runs ``STEPS`` times inside one
``functools.reduce`` call, after 300 steps of warm-up, so callgrind can count that call alone:

    PYTHONPATH=CHECKOUT valgrind --tool=callgrind --collect-atstart=no \\
        --toggle-collect=functools_reduce --callgrind-out-file=/tmp/cg.out \\
        python benchmarks/count_single_env.py 1000

``Collected`` in valgrind's summary / 1000 is the instructions per step (about 20 s per
checkout under valgrind). Wall time on a shared machine moves with the other jobs; this count
moves only with the code (and the Python, NumPy and CPU it runs on).
"""

from __future__ import annotations

import functools
import sys

import gymnasium as gym
import numpy as np

import quadgym  # noqa: F401  (registers the ids)

WARM_UP = 300


def main() -> None:
    steps = int(sys.argv[1]) if len(sys.argv) > 1 else 1000
    env = gym.make("quadgym/Hover-v0")
    env.reset(seed=0)
    action = np.zeros(4, np.float32)

    def one_step(_, __) -> None:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()

    for _ in range(WARM_UP):
        one_step(None, None)
    functools.reduce(one_step, range(steps), None)  # the counted call


if __name__ == "__main__":
    main()
