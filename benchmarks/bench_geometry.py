"""Cost of the race-world checks at N envs next to a hover env step, in the same run.

    PYTHONPATH=. python benchmarks/bench_geometry.py [--envs 4096] [--track technical]

Positions: N drones spread along the straight legs between consecutive gates (normal
noise of ``--spread`` m), moving 0.1 m per control step (one substep). Prints ms per call
of each check and the hover env's ms per step; the race env pays gate passes + contacts
(+ rays) on top of its physics and task, so ``hover / (hover + checks)`` bounds its
throughput ratio. "contacts (as the race)" is what Race-v0 runs: the clearance at the
segment ends, the track's clearance grid culling the envs far from every solid.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from quadgym.envs import QuadVectorEnv
from quadgym.geometry import TrackBatch, clearance_grid, contacts, gate_passes, load_track
from quadgym.geometry.sensing import nearest_obstacles_body, next_gates_body, range_sensor
from quadgym.geometry.shapes import rot_z


def timed(fn, repeats: int = 10) -> float:
    """Median ms per call."""
    fn()
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return 1e3 * float(np.median(out))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--envs", type=int, default=4096)
    ap.add_argument("--track", default="technical")
    ap.add_argument("--rays", type=int, default=16)
    ap.add_argument("--spread", type=float, default=0.3, help="m, noise about the legs")
    args = ap.parse_args()
    n = args.envs
    track = load_track(args.track)
    batch = TrackBatch.from_track(track, n)
    rng = np.random.default_rng(0)
    g = np.array([gate.center_m for gate in track.gates])
    i, s = rng.integers(0, len(g), n), rng.uniform(0, 1, n)
    p0 = g[i] + s[:, None] * (np.roll(g, -1, 0)[i] - g[i]) + rng.normal(0, args.spread, (n, 3))
    p1 = p0 + rng.normal(0, 0.1 / np.sqrt(3), (n, 3))
    counter, rot = np.zeros(n, dtype=np.int64), rot_z(rng.uniform(-np.pi, np.pi, n))
    angles = np.linspace(0, 2 * np.pi, args.rays, endpoint=False)
    dirs = np.stack([np.cos(angles), np.sin(angles), np.zeros_like(angles)], axis=1)
    grid = clearance_grid(track)
    env = QuadVectorEnv(n)
    env.reset(seed=0)
    action = np.zeros((n, 4), dtype=np.float32)
    rows = {
        "hover env step": lambda: env.step(action),
        "gate_passes": lambda: gate_passes(batch, counter, p0, p1, radius_m=0.4),
        "contacts": lambda: contacts(batch, p0, p1, radius_m=0.4),
        "contacts (exact_clearance off)": lambda: contacts(
            batch, p0, p1, radius_m=0.4, exact_clearance=False
        ),
        "contacts (as the race)": lambda: contacts(
            batch, p0, p1, radius_m=0.4, max_clearance_m=1.0, exact_clearance=False, grid=grid
        ),
        "next_gates_body (2)": lambda: next_gates_body(batch, counter, p1, rot),
        "nearest_obstacles_body (2)": lambda: nearest_obstacles_body(batch, p1, rot),
        f"range_sensor ({args.rays} rays)": lambda: range_sensor(batch, p1, rot, dirs),
    }
    print(
        f"N = {n}, track {args.track!r} ({track.num_gates} gates, {len(track.poles)} poles, "
        f"{len(track.boxes)} boxes)"
    )
    times = {name: timed(fn) for name, fn in rows.items()}
    for name, ms in times.items():
        print(f"  {name:32s} {ms:8.2f} ms")
    hover = times["hover env step"]
    checks = times["gate_passes"] + times["contacts"]
    print(f"  hover / (hover + passes + contacts) = {hover / (hover + checks):.2f}")
    fast = times["gate_passes"] + times["contacts (exact_clearance off)"]
    print(f"  ... with exact_clearance off = {hover / (hover + fast):.2f}")
    race = times["gate_passes"] + times["contacts (as the race)"]
    print(f"  ... as the race checks = {hover / (hover + race):.2f}")


if __name__ == "__main__":
    main()
