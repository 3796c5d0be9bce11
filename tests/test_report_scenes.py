"""The flight report of every task kind in headless Chromium: a race draws every gate (its frame
bars where the track puts them) and obstacle of its track and the gates passed as recorded; a
fleet draws every drone of a group with its own target; Waypoint-v0 draws the waypoints not
reached apart; every registered task evaluates to a report that ``quadgym-view`` rebuilds."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from report_browser import Page, check_clean_load, ned_to_enu, payload

from quadgym.cli import evaluate as evaluate_cli
from quadgym.cli import view as view_cli
from quadgym.evaluation.report import load_trajectories
from quadgym.geometry import load_track
from quadgym.geometry.shapes import frame_bars
from quadgym.tasks.registry import task_names


def evaluate(out: Path, *args: str) -> Path:
    argv = ["--episodes", "1", "--html", "--save-trajectories", "--no-plots", "--out", str(out)]
    assert evaluate_cli.main([*argv, *args]) == 0
    return out


def report_data(out: Path) -> dict:
    return json.loads(payload((out / "report.html").read_text(encoding="utf-8"), "report-data"))


def at_end(page: Page) -> dict:
    page.page.locator("#slider").focus()
    page.page.keyboard.press("End")
    return page.state()


def at_start(page: Page) -> dict:
    page.page.locator("#slider").focus()
    page.page.keyboard.press("Home")
    return page.state()


def gate_statuses(passed: int, gates: int, laps: int) -> list[str]:
    """What the data says each gate is after ``passed`` gates (all laps counted)."""
    if passed >= gates * laps:
        return ["passed"] * gates
    lap = passed % gates
    return ["passed" if j < lap else "next" if j == lap else "later" for j in range(gates)]


# --------------------------------------------------------------------------- race
def test_race_report_draws_every_gate_and_obstacle_of_the_track(browser, tmp_path):
    track = load_track("technical")  # 6 gates, 4 poles, 1 box
    out = evaluate(
        tmp_path / "race",
        *("--task", "race", "--controller", "minsnap-lqr"),
        *("--set", "race.track=technical", "--set", "episode_s=3.0"),
    )
    (traj,) = load_trajectories(out / "trajectories.npz")
    page = Page(browser, out / "report.html")
    check_clean_load(page)
    start, end = at_start(page), at_end(page)
    (view,) = end["views"]
    world = view["world"]
    assert [g["label"] for g in world["gates"]] == ["1", "2", "3", "4", "5", "6"]
    for drawn, gate in zip(world["gates"], track.gates, strict=True):
        np.testing.assert_allclose(drawn["centre_enu"], ned_to_enu(gate.center_m), atol=1e-6)
        half = np.array([gate.width_m, gate.height_m]) / 2
        centres, halves = frame_bars(half, gate.frame_width_m, gate.depth_m)
        for bar, c, h in zip(drawn["bars"], centres, halves, strict=True):
            where = np.asarray(gate.center_m) + gate.rotation @ c  # gate frame -> NED
            np.testing.assert_allclose(bar["centre_enu"], ned_to_enu(where), atol=1e-6)
            np.testing.assert_allclose(bar["size_enu"], 2 * h[[1, 0, 2]], atol=1e-9)
    kinds = [o["kind"] for o in world["obstacles"]]
    assert kinds == ["cylinder"] * len(track.poles) + ["box"] * len(track.boxes)
    for drawn, pole in zip(world["obstacles"], track.poles):
        centre = [*pole.position_m, -pole.height_m / 2]
        np.testing.assert_allclose(drawn["centre_enu"], ned_to_enu(centre), atol=1e-6)
        assert drawn["radiusTop"] == pole.radius_m and drawn["height"] == pole.height_m
    box, drawn = track.boxes[0], world["obstacles"][-1]
    np.testing.assert_allclose(drawn["centre_enu"], ned_to_enu(box.center_m), atol=1e-6)
    sizes = [drawn["width"], drawn["height"], drawn["depth"]]
    np.testing.assert_allclose(sizes, np.asarray(box.size_m)[[1, 0, 2]], atol=1e-9)
    # The gate order (start, then the gates), and the gates passed as recorded.
    path = np.reshape(report_data(out)["cells"][0]["episodes"][0]["world"]["path"], (-1, 3))
    expect = [track.start.position_m, *(g.center_m for g in track.gates)]
    np.testing.assert_allclose(path, expect, atol=1e-4)
    G, laps = len(track.gates), track.laps
    passed = int(traj.progress[traj.length[0], 0])
    assert passed >= 1, "the plan should pass gate 1 within 3 s"
    for state, p in ((start, 0), (end, passed)):
        assert state["views"][0]["drones"][0]["progress"] == p
        assert [g["status"] for g in state["views"][0]["world"]["gates"]] == gate_statuses(
            p, G, laps
        )
        target = track.gates[min(p, G * laps - 1) % G].center_m  # the next gate
        np.testing.assert_allclose(
            state["views"][0]["drones"][0]["target_enu"], ned_to_enu(target), atol=1e-4
        )
    assert f"gates {passed}/{G * laps}" in page.page.inner_text("#run-status")
    assert page.errors == []


# --------------------------------------------------------------------------- fleets
def test_fleet_report_draws_every_drone_with_its_own_target(browser, tmp_path):
    k = 3
    out = evaluate(
        tmp_path / "swap",
        *("--task", "swap", "--num-drones", str(k), "--controller", "pid-orca", "pid-line"),
        *("--episodes", "2", "--set", "episode_s=2.0"),
    )
    trajs = load_trajectories(out / "trajectories.npz")
    data = report_data(out)
    assert len(data["cells"][0]["episodes"]) == 2  # 2 groups of 3 drones, not 6 episodes
    page = Page(browser, out / "report.html")
    check_clean_load(page)
    for episode in (0, 1):
        page.page.select_option("#episode-select", str(episode))
        for state in (at_start(page), at_end(page)):
            (view,) = state["views"]  # overlaid: one scene for both agents' groups
            assert [(d["agent"], d["drone"]) for d in view["drones"]] == [
                (a, i) for a in range(2) for i in range(k)
            ]
            for drone in view["drones"]:
                traj, row = trajs[drone["agent"]], episode * k + drone["drone"]
                sample = traj.length[row] if state["t"] > 0 else 0
                p, target = traj.position[sample, row], traj.target[sample, row]
                np.testing.assert_allclose(drone["position_enu"], ned_to_enu(p), atol=1e-3)
                np.testing.assert_allclose(drone["target_enu"], ned_to_enu(target), atol=1e-3)
        targets = {tuple(np.round(d["target_enu"], 3)) for d in view["drones"]}
        assert len(targets) == k  # each drone its own goal
    page.page.select_option("#mode-select", "side")
    assert [len(v["drones"]) for v in page.state()["views"]] == [k, k]
    assert page.errors == []


# --------------------------------------------------------------------------- waypoints
def test_waypoints_not_reached_are_drawn_apart(browser, tmp_path):
    out = evaluate(
        tmp_path / "wp", "--task", "waypoint", "--controller", "lqr-rigid", "--set", "episode_s=3.0"
    )
    (traj,) = load_trajectories(out / "trajectories.npz")
    waypoints = traj.world["waypoints_m"][0]
    reached = int(traj.progress[traj.length[0], 0])
    assert 0 < reached < len(waypoints), "3 s should reach some of the 3 waypoints, not all"
    page = Page(browser, out / "report.html")
    check_clean_load(page)
    for state, p in ((at_start(page), 0), (at_end(page), reached)):
        drawn = state["views"][0]["world"]["waypoints"]
        assert len(drawn) == len(waypoints)  # the ones not reached too
        for w, wp in zip(drawn, waypoints, strict=True):
            np.testing.assert_allclose(w["position_enu"], ned_to_enu(wp), atol=1e-4)
        expect = ["reached" if i < p else "current" if i == p else "ahead" for i in range(3)]
        assert [w["status"] for w in drawn] == expect
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["rows"][0]["waypoints_reached_mean"] == reached
    assert page.errors == []


# --------------------------------------------------------------------------- every task
@pytest.mark.parametrize("task", task_names())
def test_every_task_reports_and_view_rebuilds_the_same_scenes(browser, tmp_path, task):
    """``--html`` of each registered task opens cleanly and draws the task's world;
    ``quadgym-view --rebuild`` of the folder (from trajectories.npz) gives the same episodes."""
    out = evaluate(
        tmp_path / task, "--task", task, "--controller", "lqr-rigid", "--set", "episode_s=1.0"
    )
    first = report_data(out)["cells"]
    assert view_cli.main([str(out), "--rebuild", "--no-browser", "--episodes", "1"]) == 0
    assert report_data(out)["cells"] == first
    (episode,) = first[0]["episodes"]
    page = Page(browser, out / "report.html")
    check_clean_load(page)
    (view,) = at_end(page)["views"]
    (traj,) = load_trajectories(out / "trajectories.npz")
    assert len(view["drones"]) == int(traj.meta.get("num_drones", 1))
    world = episode["world"]
    assert len(view["world"]["gates"]) == len(world["gates"])
    assert len(view["world"]["obstacles"]) == len(world["obstacles"])
    assert len(view["world"]["waypoints"]) == len(world["waypoints"]) // 3
    assert len(view["world"]["pads"]) == len(world["pads"])
    expected = {"race": "gates", "land": "pads", "waypoint": "waypoints", "hover": "waypoints"}
    if task in expected:
        assert view["world"][expected[task]], f"{task}: no {expected[task]} drawn"
    assert page.errors == []
