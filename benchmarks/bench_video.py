"""Flight-video cost: milliseconds per frame for each kind of panel (prints figures only).

    PYTHONPATH=. python benchmarks/bench_video.py [--episode-s 4]

Each case rolls out two LQR agents (the drawing cost does not depend on the controller) on
one episode and times :func:`quadgym.evaluation.video.write_comparison_video` alone (two
480x360 panels, 25 fps, H.264): hover (one vehicle), Race-v0 on ``technical`` (gates, poles,
a box), swap with K = 4 and K = 8 drones. Run the reference workload beside it
(``python /work/shared/bench/reference_workload.py``) to scale the figures.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from quadgym.dynamics import QuadrotorParams
from quadgym.envs import load_task_config
from quadgym.evaluation import compare, make_controller_agents
from quadgym.evaluation.video import write_comparison_video

CASES = {
    "hover": ("hover", {}),
    "race technical": ("race", {"race": {"track": "technical"}}),
    "swap K=4": ("swap", {"fleet": {"num_drones": 4}}),
    "swap K=8": ("swap", {"fleet": {"num_drones": 8}}),
}


def main() -> None:
    """Print ms per frame of every case."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episode-s", type=float, default=4.0)
    args = parser.parse_args()
    agents = make_controller_agents(["lqr-rigid", "lqr-lag"], QuadrotorParams.default())
    with tempfile.TemporaryDirectory() as tmp:
        write_comparison_video(  # imports and font caches out of the timings
            compare(agents, load_task_config("hover", episode_s=0.1), 1), Path(tmp) / "w.mp4"
        )
        print(f"{'case':16s} {'frames':>6s} {'s':>6s} {'ms/frame':>9s}")
        for name, (task, overrides) in CASES.items():
            cfg = load_task_config(task, episode_s=args.episode_s, **overrides)
            trajs = compare(agents, cfg, episodes=1, seed=0)
            t0 = time.perf_counter()
            result = write_comparison_video(trajs, Path(tmp) / f"{task}.mp4")
            dt = time.perf_counter() - t0
            print(f"{name:16s} {result.frames:6d} {dt:6.2f} {1e3 * dt / result.frames:9.1f}")


if __name__ == "__main__":
    main()
