"""Single-env steps/s of quadgym against gym-pybullet-drones' ``HoverAviary``, in one run.

Issue 16 asks ``gym.make("quadgym/Hover-v0")`` to stay >= 2x gym-pybullet-drones' HoverAviary
in env-steps/s. Both are timed here with one protocol: actions drawn before timing (uniform in
[-1, 1], or all zeros for the "hover" rows, which hover in both action maps), ``reset()`` when
an episode ends (terminated or truncated, as any user must), several timed repeats of 1 s
each after a warm-up; best and median of all repeats, per wall second and per
process CPU second (the latter less disturbed on a shared machine). The two are interleaved
A B B A (quadgym, peer, peer, quadgym) so that a drifting machine load hits both alike.

* quadgym: ``gym.make("quadgym/Hover-v0")`` (Gymnasium's default wrappers included) at its
  defaults (50 Hz control, RK4 x 1), and like for like at the peer's rates
  (``control_hz=30, physics_substeps=8``).
* the peer, in a child process run by ``--peer-python`` (a venv with gym-pybullet-drones and
  PyBullet; quadgym is not needed there): ``HoverAviary()`` with its constructor defaults
  (gym_pybullet_drones/envs/HoverAviary.py, BaseRLAviary.py at utiasDSL/gym-pybullet-drones
  90b178a): DroneModel.CF2X, Physics.PYB, pyb_freq 240 Hz, ctrl_freq 30 Hz (8 PyBullet steps
  per env step), obs KIN (72 = 12 states + 15 x 4 buffered actions), act RPM (rotor speeds
  ``hover_rpm * (1 + 0.05 a)``, action shape (1, 4)), 8 s episodes, truncated beyond 1.5 m
  aside, 2 m up or 0.4 rad of roll or pitch. Its ``reset`` rebuilds the PyBullet world
  (``resetSimulation`` and URDF loads), so short episodes cost it much.

The "random" rows are the constraint's protocol; there the peer's episodes end after ~12
steps (tilt), so its resets dominate. The "hover" rows (a = 0: rotor speeds at hover in both
envs; quadgym's random initial states still end some episodes) show the cost of a step alone.

The reference workload (``/work/shared/bench/reference_workload.py``) is printed beside the
figures. Run:

    python benchmarks/bench_peer_hover.py --peer-python /tmp/gpd-venv/bin/python [--quick]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import time
from collections.abc import Callable

import numpy as np
from reference import reference_figure  # benchmarks/reference.py (run as a script)

ENV_ID = "quadgym/Hover-v0"
N_ACTIONS = 256  # pre-drawn actions, cycled
CHUNK = 16  # steps between clock reads
TARGET_RATIO = 2.0
RESULT_TAG = "PEER_RESULT "
PROTOCOLS = ("random", "hover")
QUADGYM_CASES = (
    ("quadgym Hover-v0 50 Hz, RK4 x1", {}),
    ("quadgym Hover-v0 30 Hz, RK4 x8", {"control_hz": 30.0, "physics_substeps": 8}),
)
PEER_LABEL = "gpd HoverAviary() 30/240 Hz"
HOW_TO_GET_PEER = (
    "peer not timed: pass --peer-python PATH, a python with gym-pybullet-drones, e.g. "
    "python3 -m venv /tmp/gpd-venv && /tmp/gpd-venv/bin/pip install pybullet==3.2.7 gymnasium "
    "numpy scipy transforms3d pillow 'setuptools<81' && /tmp/gpd-venv/bin/pip install "
    "--no-deps -e <checkout of github.com/utiasDSL/gym-pybullet-drones>"
)


def repeat_rates(run: Callable[[float], int], target_s: float, repeats: int) -> list[list[float]]:
    """``[wall, cpu]`` env-steps/s of each of ``repeats`` timed runs of ``target_s``.

    Each repeat runs for a fixed time rather than a fixed step count calibrated on a warm-up
    (``bench_envs.best_rate``): the peer's ``reset`` costs as much as ~100 of its steps, so a
    count calibrated on a warm-up that happened to reset would be a handful of steps, and its
    repeats would either miss or hit a reset. The cpu rate divides by the process's CPU time
    (``time.process_time``, PyBullet's C code included), less disturbed on a shared machine.
    """
    run(target_s / 4)  # warm-up
    rates = []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        steps = run(target_s)
        rates.append([steps / (time.perf_counter() - t0), steps / (time.process_time() - c0)])
    return rates


def episode_runner(env, actions: np.ndarray) -> tuple[Callable[[float], int], dict]:
    """A ``run(seconds)`` stepping ``env`` with cycled ``actions`` (returns the steps taken).

    ``reset()`` when an episode ends; the clock is read every ``CHUNK`` steps. The returned
    dict counts steps and episodes over all runs.
    """
    actions = list(actions)
    counts = {"steps": 0, "episodes": 0}
    env.reset(seed=0)
    cursor = [0]

    def run(seconds: float) -> int:
        step, reset, n, i = env.step, env.reset, len(actions), cursor[0]
        steps = episodes = 0
        deadline = time.perf_counter() + seconds
        while time.perf_counter() < deadline:
            for _ in range(CHUNK):
                _, _, terminated, truncated, _ = step(actions[i % n])
                i += 1
                if terminated or truncated:
                    reset()
                    episodes += 1
            steps += CHUNK
        cursor[0] = i
        counts["steps"] += steps
        counts["episodes"] += episodes
        return steps

    return run, counts


def draw_actions(protocol: str, shape: tuple[int, ...]) -> np.ndarray:
    """``N_ACTIONS`` actions of ``shape``: uniform in [-1, 1] (seeded) or zeros (hover)."""
    if protocol == "hover":
        return np.zeros((N_ACTIONS, *shape), np.float32)
    return np.random.default_rng(0).uniform(-1.0, 1.0, (N_ACTIONS, *shape)).astype(np.float32)


def time_env(make: Callable[[], object], shape, target_s: float, repeats: int) -> dict:
    """``{protocol: {"rates": [...], "steps_per_episode": x}}`` of the env built by ``make``."""
    out = {}
    for protocol in PROTOCOLS:
        env = make()
        run, counts = episode_runner(env, draw_actions(protocol, shape))
        rates = repeat_rates(run, target_s, repeats)
        per_episode = counts["steps"] / counts["episodes"] if counts["episodes"] else None
        out[protocol] = {"rates": rates, "steps_per_episode": per_episode}
        env.close()
    return out


def time_quadgym(target_s: float, repeats: int) -> dict:
    """:func:`time_env` of every quadgym case, by label."""
    import gymnasium as gym

    import quadgym  # noqa: F401  (registers the ids)

    return {
        label: time_env(lambda kw=kwargs: gym.make(ENV_ID, **kw), (4,), target_s, repeats)
        for label, kwargs in QUADGYM_CASES
    }


def time_peer(target_s: float, repeats: int) -> dict:
    """:func:`time_env` of ``HoverAviary()`` at its defaults (run in the peer's venv)."""
    from gym_pybullet_drones.envs.HoverAviary import HoverAviary

    return {PEER_LABEL: time_env(HoverAviary, (1, 4), target_s, repeats)}


def peer_env() -> dict:
    """This environment without this venv's PYTHONPATH / VIRTUAL_ENV (the peer has its own)."""
    return {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}


def peer_child(peer_python: str, target_s: float, repeats: int) -> dict:
    """:func:`time_peer` in a child process of ``peer_python``; exits with its error if any."""
    code = (
        f"import json, sys; sys.path.insert(0, {os.path.dirname(os.path.abspath(__file__))!r})\n"
        f"import bench_peer_hover as b\n"
        f"r = b.time_peer({target_s!r}, {repeats!r})\n"
        f"print(b.RESULT_TAG + json.dumps(r), flush=True)"
    )
    proc = subprocess.run([peer_python, "-c", code], capture_output=True, text=True, env=peer_env())
    for line in proc.stdout.splitlines():
        if line.startswith(RESULT_TAG):
            return json.loads(line[len(RESULT_TAG) :])
    tail = (proc.stderr.strip().splitlines() or ["(no output)"])[-1]
    raise SystemExit(f"--peer-python {peer_python}: the peer run failed: {tail}")


def peer_import_error(peer_python: str) -> str | None:
    """Why ``peer_python`` cannot import HoverAviary (its last error line), or None."""
    code = "from gym_pybullet_drones.envs.HoverAviary import HoverAviary"
    proc = subprocess.run([peer_python, "-c", code], capture_output=True, text=True, env=peer_env())
    if proc.returncode == 0:
        return None
    return (proc.stderr.strip().splitlines() or ["(no output)"])[-1]


def merge(a: dict, b: dict) -> dict:
    """Both runs' repeats pooled, label by label and protocol by protocol."""
    merged = {}
    for label, protocols in a.items():
        merged[label] = {}
        for protocol, one in protocols.items():
            two = b[label][protocol]
            episodes = [x for x in (one["steps_per_episode"], two["steps_per_episode"]) if x]
            merged[label][protocol] = {
                "rates": one["rates"] + two["rates"],
                "steps_per_episode": statistics.mean(episodes) if episodes else None,
            }
    return merged


def summary(rates: list[list[float]]) -> tuple[float, float, float, float]:
    """Best and median wall rate, best and median cpu rate of pooled repeats."""
    wall, cpu = [r[0] for r in rates], [r[1] for r in rates]
    return max(wall), statistics.median(wall), max(cpu), statistics.median(cpu)


def print_table(results: dict) -> None:
    """One row per env and action protocol: wall and cpu rates, episode length."""
    header = (
        f"{'env':<32}{'actions':>8}{'wall best':>11}{'median':>9}{'cpu best':>10}{'median':>9}"
        f"{'steps/ep':>10}"
    )
    print(header)
    print("-" * len(header))
    for label, protocols in results.items():
        for protocol, r in protocols.items():
            wall, wall_med, cpu, cpu_med = summary(r["rates"])
            per_ep = r["steps_per_episode"]
            per_ep_text = f"{per_ep:10.1f}" if per_ep else f"{'-':>10}"
            print(
                f"{label:<32}{protocol:>8}{wall:>11,.0f}{wall_med:>9,.0f}{cpu:>10,.0f}"
                f"{cpu_med:>9,.0f}{per_ep_text}"
            )
    print()


def print_report(results: dict, reference: str, quick: bool) -> None:
    """The table of every env and protocol, the ratios and the constraint's verdict."""
    print(f"single-env steps/s, quadgym vs gym-pybullet-drones, {'quick' if quick else 'full'} run")
    print("(wall: env-steps per wall second; cpu: per process CPU second; best/median of repeats)")
    print_table(results)
    peer = results[PEER_LABEL]
    ratios = {}
    for label, _ in QUADGYM_CASES:
        for protocol in PROTOCOLS:
            ours, theirs = (
                summary(results[label][protocol]["rates"]),
                summary(peer[protocol]["rates"]),
            )
            wall, wall_med, cpu, cpu_med = (x / y for x, y in zip(ours, theirs))
            ratios[label, protocol] = (wall, cpu)
            print(
                f"{label} / peer, {protocol:>6} actions: wall {wall:6.1f}x (medians "
                f"{wall_med:.1f}x), cpu {cpu:6.1f}x (medians {cpu_med:.1f}x)"
            )
    wall, cpu = ratios[QUADGYM_CASES[0][0], "random"]
    verdict = "OK" if min(wall, cpu) >= TARGET_RATIO else "MISSED"
    print(
        f"constraint {ENV_ID} >= {TARGET_RATIO:g}x HoverAviary (random actions, best): "
        f"wall {wall:.1f}x, cpu {cpu:.1f}x {verdict}"
    )
    print(f"reference workload: {reference}; measured under load from other processes")


def main(argv: list[str] | None = None) -> int:
    """Time both envs A B B A and print the report; returns 0 (the ratio is reported)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--peer-python", metavar="PATH", help="python of the peer's venv")
    parser.add_argument("--quick", action="store_true", help="short run (fewer, shorter repeats)")
    args = parser.parse_args(argv)
    if args.peer_python is None:
        print(HOW_TO_GET_PEER)
        return 0
    if not (os.path.isfile(args.peer_python) and os.access(args.peer_python, os.X_OK)):
        parser.error(f"--peer-python {args.peer_python!r} is not an executable file")
    error = peer_import_error(args.peer_python)
    if error:
        parser.error(f"--peer-python {args.peer_python!r} cannot import HoverAviary: {error}")
    target_s, repeats = (0.25, 3) if args.quick else (1.0, 5)
    first = time_quadgym(target_s, repeats)
    peer = merge(
        peer_child(args.peer_python, target_s, repeats),
        peer_child(args.peer_python, target_s, repeats),
    )
    ours = merge(first, time_quadgym(target_s, repeats))
    print_report({**ours, **peer}, reference_figure(), args.quick)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
