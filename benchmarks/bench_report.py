"""Size and load time of the flight report (issue target: 2 agents x 5 hover episodes of 10 s
is <= 5 MB and opens in <= 2 s in headless Chromium).

Rolls out LQR and PID on 5 seeded hover episodes (the packaged 10 s hover task), writes
``report.html`` as ``quadgym-evaluate --html 5`` does, then opens it ``--loads`` times in Debian's
headless Chromium (Playwright, never a downloaded browser) and times navigation start to the
viewer's "ready" (data inflated, three.js imported, the scene drawn). Prints the figures and, if
the shared reference workload is on this machine, its time (wall targets scale with it).

    python benchmarks/bench_report.py [--loads 5] [--screenshots docs/img]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

from reference import reference_figure  # benchmarks/reference.py (run as a script)

from quadgym.dynamics import QuadrotorParams
from quadgym.envs import load_task_config
from quadgym.evaluation.baselines import make_controller_agents
from quadgym.evaluation.metrics import evaluate_trajectories
from quadgym.evaluation.report import cell_episodes, write_report
from quadgym.evaluation.rollout import compare
from quadgym.report.browser import find_chromium, launch


def build(out: Path, episodes: int = 5) -> Path:
    """The report of LQR and PID on ``episodes`` hover episodes."""
    cfg = load_task_config("hover")
    nominal = QuadrotorParams.from_yaml(cfg.vehicle)
    agents = make_controller_agents(["lqr-rigid", "pid"], nominal, None, dt=cfg.dt)
    trajs = compare(agents, cfg, episodes, 0, None, nominal)
    rows = [
        {**evaluate_trajectories(t, None)[0], "cell_index": 0, "cell": {}, "seed": 0} for t in trajs
    ]
    doc = {
        "command": ["bench_report.py"],
        "rows": rows,
        "cells": [{"cell_index": 0, "label": "", "cell": {}}],
        "config": {"task": "hover"},
        "grid": None,
    }
    names = [t.agent for t in trajs]
    print(f"episode length {cfg.episode_s:g} s at {cfg.control_hz:g} Hz, {episodes} episodes x 2")
    return write_report(out, doc, {0: cell_episodes(trajs, names, episodes)})


def load_times(path: Path, loads: int) -> list[float]:
    """Seconds from navigation start to the viewer's ready, one per fresh page."""
    from playwright.sync_api import sync_playwright

    times = []
    with sync_playwright() as pw:
        browser = launch(pw)
        for _ in range(loads):
            page = browser.new_page(viewport={"width": 1280, "height": 900})
            errors = []
            page.on("pageerror", lambda e, errors=errors: errors.append(str(e)))
            t0 = time.perf_counter()
            page.goto(path.resolve().as_uri())
            page.wait_for_function("document.getElementById('status').dataset.ready === '1'")
            times.append(time.perf_counter() - t0)
            if errors:
                raise RuntimeError(f"page errors: {errors}")
            page.close()
        browser.close()
    return times


SHOTS = {  # task: (quadgym-evaluate arguments, the time shown as a fraction of the episode)
    "hover": (["--controller", "lqr-rigid", "pid"], 0.4),
    "waypoint": (["--controller", "lqr-rigid", "pid"], 0.4),
    "track": (["--controller", "lqr-rigid", "pid"], 0.4),
    "land": (["--controller", "lqr-rigid", "pid"], 0.9),
    "race": (["--set", "race.track=technical", "--controller", "minsnap-lqr", "minsnap-lqi"], 0.6),
    "swap": (["--num-drones", "4", "--controller", "pid-orca", "pid-line"], 0.3),
}


def screenshots(out_dir: Path) -> None:
    """``report_<task>.png`` of each task of :data:`SHOTS`: two agents, 3 episodes, the view at
    the given time of episode 0; prints each report's size with the command that made it."""
    from playwright.sync_api import sync_playwright

    from quadgym.cli import evaluate

    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp, sync_playwright() as pw:
        browser = launch(pw)
        for task, (args, when) in SHOTS.items():
            ev = Path(tmp) / task
            argv = ["--task", task, *args, "--episodes", "3", "--html", "3", "--no-plots"]
            evaluate.main([*argv, "--out", str(ev)])
            page = browser.new_page(viewport={"width": 1280, "height": 660})
            page.goto((ev / "report.html").resolve().as_uri())
            page.wait_for_function("document.getElementById('status').dataset.ready === '1'")
            page.evaluate(f"(r => r.setTime({when} * r.state().T))(window.quadgymReport)")
            png = out_dir / f"report_{task}.png"
            page.screenshot(path=str(png))
            size = (ev / "report.html").stat().st_size / 1e6
            print(f"wrote {png}; report.html {size:.2f} MB from quadgym-evaluate {' '.join(argv)}")
            page.close()
        browser.close()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--loads", type=int, default=5)
    parser.add_argument("--screenshots", type=Path, metavar="DIR", help="also write the docs' PNGs")
    args = parser.parse_args()
    if args.screenshots is not None:
        screenshots(args.screenshots)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        path = build(Path(tmp))
        print(f"built {path.name} in {time.perf_counter() - t0:.1f} s (rollouts included)")
        size = path.stat().st_size
        print(f"report size: {size / 1e6:.2f} MB (target <= 5 MB)")
        if find_chromium() is None:
            print("load time: skipped (no chromium; apt-get install chromium)")
        else:
            times = load_times(path, args.loads)
            print(
                f"load time in headless Chromium over {len(times)} loads: median "
                f"{statistics.median(times):.2f} s, max {max(times):.2f} s (target <= 2 s)"
            )
    print(f"reference workload: {reference_figure()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
