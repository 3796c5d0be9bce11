"""The flight report: scene data from rollouts, the HTML file, ``--html`` and ``quadgym-view``,
and the page itself in headless Chromium (Debian's ``chromium``, driven by Playwright)."""

from __future__ import annotations

import itertools
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
from report_browser import Page, check_clean_load, ned_to_enu, payload

from quadgym.cli import evaluate as evaluate_cli
from quadgym.cli import view as view_cli
from quadgym.evaluation.labels import agent_labels, format_length
from quadgym.evaluation.report import cell_episodes, load_trajectories, sample_indices
from quadgym.evaluation.rollout import Trajectories
from quadgym.report import (
    X_ARM_ANGLES_RAD,
    Cylinder,
    Drone,
    Episode,
    Gate,
    Run,
    Vehicle,
    render_page,
    write_page,
)
from quadgym.tasks.core import rotation_rows

SHORT = ["--set", "episode_s=2.0", "--no-plots"]


def evaluate(tmp_path: Path, name: str, *args: str) -> Path:
    out = tmp_path / name
    code = evaluate_cli.main(["--controller", "lqr-rigid", "pid", "--out", str(out), *args])
    assert code == 0
    return out


# --------------------------------------------------------------------------- Python side
def test_labels_are_short_distinct_and_units_readable():
    names = [
        "ppo-hover__ppo__0__20261217-082311",
        "ppo-hover__ppo__1__20261217-090000",
        "ppo-hover__ppo__0__20261217-101010",
        "lqr-rigid",
        "a-very-long-controller-name-x",
    ]
    labels = agent_labels(names)
    assert labels[:2] == ["ppo-hover s0 #1", "ppo-hover s1"]
    assert labels[2] == "ppo-hover s0 #2" and labels[3] == "lqr-rigid"
    assert len(set(labels)) == len(names) and max(map(len, labels)) <= 18
    assert format_length(6.5e-05) == "0.065 mm"
    assert format_length(0.123) == "12.3 cm"
    assert format_length(2.5) == "2.5 m"
    assert format_length(float("nan")) == "n/a"


def test_summary_png_reads_at_a_glance_with_five_long_run_names():
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.text import Text

    from quadgym.evaluation.plots import summary_figure

    names = [f"ppo-hover__ppo__{s}__20261217-08231{s}" for s in range(3)] + ["lqr-rigid", "pid"]
    rows = [
        {
            "agent": n,
            "success_rate": 1.0,
            "crash_rate": 0.0,
            "final_error_median_m": 6.5e-05,
            "final_error_p95_m": 9e-05,
            "rms_error_mean_m": 0.33,
            "settling_time_median_s": 2.2,
            "effort_mean": 0.03,
        }
        for n in names
    ]
    fig = summary_figure(rows, "summary - a 5-agent hover evaluation")
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    renderer, frame = canvas.get_renderer(), fig.bbox
    texts = [t for t in fig.findobj(Text) if t.get_visible() and t.get_text().strip()]
    for t in texts:  # nothing clipped: every text lies inside the figure
        box = t.get_window_extent(renderer)
        assert box.x0 >= frame.x0 - 1 and box.x1 <= frame.x1 + 1, t.get_text()
        assert box.y0 >= frame.y0 - 1 and box.y1 <= frame.y1 + 1, t.get_text()
    for ax in fig.axes:  # agent labels under the bars: short, level, not colliding
        ticks = [t for t in ax.get_xticklabels() if t.get_text()]
        assert [t.get_text() for t in ticks] == [
            "ppo-hover s0",
            "ppo-hover s1",
            "ppo-hover s2",
            "lqr-rigid",
            "pid",
        ]
        assert all(t.get_rotation() == 0 for t in ticks)
        boxes = [t.get_window_extent(renderer) for t in ticks]
        assert all(a.x1 < b.x0 for a, b in itertools.pairwise(boxes))
    shown = {t.get_text() for t in texts}
    assert "final error: median, bar to p95 [mm]" in shown and "0.065" in shown
    assert "ppo-hover s0 = ppo-hover__ppo__0__20261217-082310" in shown  # the legend


def test_scene_schema_rejects_bad_data_naming_the_field():
    with pytest.raises(ValueError, match=r"drone.position_m must have shape \(n, 3\)"):
        Drone(np.zeros((5, 2)), np.zeros((5, 4))).to_json()
    with pytest.raises(ValueError, match=r"drone\.quaternion contains non-finite"):
        Drone(np.zeros((2, 3)), np.full((2, 4), np.nan)).to_json()
    with pytest.raises(ValueError, match="same number of samples"):
        q = np.tile([1.0, 0, 0, 0], (3, 1))
        Run(0, [Drone(np.zeros((3, 3)), q), Drone(np.zeros((2, 3)), q[:2])]).to_json()
    with pytest.raises(ValueError, match="arm_length_m must be a number > 0"):
        Vehicle(0.0).to_json()


def _trajectories(length=(9, 6), dt=0.02) -> list[Trajectories]:
    """Two agents, two episodes of known samples (episode 1 of agent 1 ends early)."""
    rng = np.random.default_rng(3)
    T = max(length)
    out = []
    for a, agent in enumerate(("lqr", "pid")):
        n = np.array([length[0], length[1] - a])
        out.append(
            Trajectories(
                agent=agent,
                task="hover",
                dt=dt,
                position=rng.normal(size=(T + 1, 2, 3)),
                target=np.tile([0.0, 0.0, -2.0], (T + 1, 2, 1)),
                attitude=rng.uniform(-0.5, 0.5, size=(T + 1, 2, 3)),
                velocity=np.zeros((T + 1, 2, 3)),
                actions=np.zeros((T, 2, 4)),
                rotor_commands=rng.uniform(100, 200, size=(T, 2, 4)),
                length=n,
                reason=np.array(["time_limit", "ground"]),
                success=np.array([True, False]),
                final_error_m=np.array([0.01, 1.5]),
                returns=np.zeros(2),
                initial_state=np.zeros((2, 16)),
                hover_command=150.0,
                success_radius_m=0.1,
            )
        )
    return out


def test_cell_episodes_decimate_to_the_display_rate_and_keep_the_data():
    trajs = _trajectories()
    eps = cell_episodes(trajs, ["pid", "lqr"], episodes=5, display_hz=25.0)
    assert len(eps) == 2  # at most the recorded episodes
    np.testing.assert_array_equal(sample_indices(9, 2), [0, 2, 4, 6, 8, 9])
    for e, ep in enumerate(eps):
        assert ep["dt_s"] == pytest.approx(0.04)  # 50 Hz control, every 2nd sample
        for traj, run in zip(trajs, ep["runs"]):
            assert run["agent"] == ["pid", "lqr"].index(traj.agent)
            length = int(traj.length[e])
            idx = sample_indices(length, 2)
            assert run["n"] == len(idx) and run["ended_s"] == pytest.approx(length * traj.dt)
            p = np.reshape(run["drones"][0]["p"], (-1, 3))
            np.testing.assert_allclose(p, traj.position[idx, e], atol=5e-5)
            # The quaternion turns body x into the first column of R(phi, theta, psi).
            q = np.reshape(run["drones"][0]["q"], (-1, 4))
            for k, i in enumerate(idx):
                w, x, y, z = q[k]
                front = [1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)]
                R = np.array(rotation_rows(traj.attitude[i, e])).reshape(3, 3)
                np.testing.assert_allclose(front, R[:, 0], atol=1e-3)
            rotor = np.reshape(run["rotor"], (-1, 4))
            np.testing.assert_allclose(rotor[-1], traj.rotor_commands[length - 1, e], atol=1e-4)
            assert run["reason"] == traj.reason[e]
        assert ep["world"]["waypoints"] == [0.0, 0.0, -2.0]  # the hover point, once


def test_page_inlines_everything_and_round_trips_the_data(tmp_path):
    data = {"title": "t <b>", "agents": [], "cells": [], "x": [1.5, float("nan")]}
    html = render_page(data)
    assert render_page(data) == html  # deterministic (gzip mtime 0)
    assert json.loads(payload(html, "report-data")) == {**data, "x": [1.5, None]}
    assert "<title>t &lt;b&gt;</title>" in html
    assert "REVISION" in payload(html, "three-core") or "182" in payload(html, "three-core")
    # Nothing is fetched from elsewhere: no src/href attribute and no import of a URL.
    assert not re.search(r"<(script|link|img)[^>]+(src|href)=", html)
    path = write_page(tmp_path / "r.html", data)
    assert path.read_text(encoding="utf-8") == html


def test_evaluate_html_writes_the_report_with_every_agent(tmp_path):
    out = evaluate(tmp_path, "ev", "--episodes", "3", "--html", "2", *SHORT)
    html = (out / "report.html").read_text(encoding="utf-8")
    data = json.loads(payload(html, "report-data"))
    assert [a["name"] for a in data["agents"]] == ["lqr-rigid", "pid"]
    assert len(data["cells"]) == 1 and len(data["cells"][0]["episodes"]) == 2
    assert {r["agent"] for r in data["cells"][0]["episodes"][0]["runs"]} == {0, 1}
    metrics = json.loads((out / "metrics.json").read_text())
    assert [r["success_rate"] for r in data["rows"]] == [r["success_rate"] for r in metrics["rows"]]


def test_view_builds_a_missing_report_from_saved_trajectories(tmp_path, capsys):
    out = evaluate(tmp_path, "ev", "--episodes", "2", "--save-trajectories", *SHORT)
    capsys.readouterr()
    assert not (out / "report.html").exists()
    assert view_cli.main([str(out), "--no-browser", "--episodes", "1"]) == 0
    assert (
        capsys.readouterr().out.strip()
        == f"{(out / 'report.html').resolve()} (open it in a browser)"
    )
    data = json.loads(payload((out / "report.html").read_text(encoding="utf-8"), "report-data"))
    (ep,) = data["cells"][0]["episodes"]
    traj = load_trajectories(out / "trajectories.npz")[0]
    np.testing.assert_allclose(ep["runs"][0]["drones"][0]["p"][:3], traj.position[0, 0], atol=5e-5)


@pytest.mark.parametrize(
    ("path", "message"),
    [
        ("missing", "does not exist"),
        ("empty", "holds no report.html, no metrics.json"),
        ("file.txt", "is a file but not an .html report"),
    ],
)
def test_view_bad_path_is_one_line_and_exit_2(tmp_path, capsys, path, message):
    (tmp_path / "empty").mkdir()
    (tmp_path / "file.txt").write_text("x")
    assert view_cli.main([str(tmp_path / path), "--no-browser"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("quadgym-view: error: PATH: ") and message in err and "\n" not in err


def test_python_m_quadgym_view_is_the_console_script(tmp_path):
    import subprocess
    import sys

    env = {"PYTHONPATH": str(Path(__file__).resolve().parents[1]), "PATH": "/usr/bin:/bin"}
    proc = subprocess.run(
        [sys.executable, "-m", "quadgym", "view", str(tmp_path / "nothing")],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    assert proc.returncode == 2
    assert (
        proc.stderr.strip() == f"quadgym-view: error: PATH: '{tmp_path / 'nothing'}' does not exist"
    )


def test_view_of_a_training_run_evaluates_it_into_its_report_folder(tmp_path, capsys):
    from quadgym.cli import train

    run = tmp_path / "run"
    tiny = [
        "train.num_envs=4",
        "ppo.n_steps=16",
        "ppo.batch_size=64",
        "ppo.n_epochs=1",
        "train.eval_freq=0",
        "train.checkpoint_freq=0",
        "train.tensorboard=false",
        "env.episode_s=1.0",
    ]
    argv = ["--config", "hover_ppo", "--total-timesteps", "64", "--no-progress"]
    assert train.main([*argv, *(x for t in tiny for x in ("--set", t)), "--run-dir", str(run)]) == 0
    capsys.readouterr()
    assert view_cli.main([str(run), "--no-browser", "--episodes", "2"]) == 0
    report = run / "report" / "report.html"
    assert capsys.readouterr().out.strip() == f"{report.resolve()} (open it in a browser)"
    data = json.loads(payload(report.read_text(encoding="utf-8"), "report-data"))
    names = [a["name"] for a in data["agents"]]
    assert names[0].startswith("ppo-") and names[1:] == ["lqr-rigid", "lqr-lag"]
    assert len(data["cells"][0]["episodes"]) == 2
    assert (run / "report" / "metrics.json").is_file()
    mtime = report.stat().st_mtime_ns  # a second view opens the report, builds nothing
    assert view_cli.main([str(run), "--no-browser"]) == 0 and report.stat().st_mtime_ns == mtime


# --------------------------------------------------------------------------- in Chromium
def test_report_loads_offline_draws_and_the_slider_moves_the_vehicle(browser, tmp_path):
    out = evaluate(tmp_path, "ev", "--episodes", "2", "--html", "--save-trajectories", *SHORT)
    page = Page(browser, out / "report.html")
    check_clean_load(page)
    trajs = load_trajectories(out / "trajectories.npz")
    slider = page.page.locator("#slider")
    slider.focus()
    page.page.keyboard.press("Home")
    start, pixels0 = page.state(), page.view_pixels()
    page.page.keyboard.press("End")
    end, pixels1 = page.state(), page.view_pixels()
    # Not blank: many pixels differ from the white background, in several colours.
    assert (np.abs(pixels0 - 255).sum(axis=2) > 30).mean() > 0.02
    assert len(np.unique(pixels0.reshape(-1, 3) // 32, axis=0)) > 8
    assert (np.abs(pixels1 - pixels0).sum(axis=2) > 30).sum() > 50  # the picture moved
    assert start["t"] == 0 and end["t"] == pytest.approx(end["T"]) and end["T"] > 1.9
    for state, sample in ((start, 0), (end, -1)):
        (view,) = state["views"]  # overlaid: one view with both agents
        assert [d["agent"] for d in view["drones"]] == [0, 1]
        for drone, traj in zip(view["drones"], trajs):
            k = traj.length[0] if sample == -1 else 0
            p = traj.position[k, 0]
            np.testing.assert_allclose(drone["position_enu"], ned_to_enu(p), atol=1e-3)
            R = np.array(rotation_rows(traj.attitude[k, 0])).reshape(3, 3)
            front = p + drone["scale"] * 0.31 * R[:, 0]  # rotor 1 on body +x ("+" layout)
            np.testing.assert_allclose(drone["front_enu"], ned_to_enu(front), atol=2e-3)
    moved = np.subtract(
        end["views"][0]["drones"][0]["position_enu"], start["views"][0]["drones"][0]["position_enu"]
    )
    expect = ned_to_enu(trajs[0].position[trajs[0].length[0], 0] - trajs[0].position[0, 0])
    np.testing.assert_allclose(moved, expect, atol=2e-3)
    # Play runs the clock, pause stops it.
    page.page.keyboard.press("Home")
    page.page.click("#play")
    page.page.wait_for_function("window.quadgymReport.state().t > 0.2")
    page.page.click("#play")
    paused = page.state()["t"]
    page.page.wait_for_timeout(300)
    assert page.state()["t"] == paused and 0.2 < paused < end["T"]
    # Side by side: one view per agent.
    page.page.select_option("#mode-select", "side")
    assert [len(v["drones"]) for v in page.state()["views"]] == [1, 1]
    assert page.errors == []


def test_a_grid_cell_click_shows_that_cells_episodes(browser, tmp_path):
    grid = ["--grid", "mass=0.8,1.2", "wind.mean_speed_m_s=0,3"]
    out = evaluate(
        tmp_path, "grid", "--episodes", "2", "--html", "2", "--save-trajectories", *grid, *SHORT
    )
    page = Page(browser, out / "report.html")
    check_clean_load(page)
    metrics = json.loads((out / "metrics.json").read_text())
    cell = next(c for c in metrics["cells"] if c["cell"] == {"mass": 1.2, "wind.mean_speed_m_s": 3})
    page.page.locator(f"table.heatmap td.cell[data-cell='{cell['cell_index']}']").first.click()
    assert page.page.get_attribute("#cell-title", "data-cell") == str(cell["cell_index"])
    assert "mass=1.2" in page.page.inner_text("#cell-title")
    assert page.page.locator("#episode-table tr[data-episode]").count() == 2
    page.page.locator("#slider").focus()
    page.page.keyboard.press("End")
    sub = out / re.sub(r"[^A-Za-z0-9._=,-]", "_", cell["label"])
    trajs = load_trajectories(sub / "trajectories.npz")
    for drone, traj in zip(page.state()["views"][0]["drones"], trajs):
        p = traj.position[traj.length[0], 0]
        np.testing.assert_allclose(drone["position_enu"], ned_to_enu(p), atol=1e-3)
    assert page.page.locator("td.cell.selected").count() == 2  # that cell, in each agent's map
    assert page.errors == []


def test_race_and_fleet_scene_draws_every_gate_obstacle_and_drone(browser, tmp_path):
    """Hand-built: 2 gates, a pole and 3 drones of an "X" vehicle (tasks to come)."""
    n, dt = 26, 0.04
    t = np.arange(n) * dt
    yaw = 0.3 * t  # each drone turns while it flies north
    quat = np.stack([np.cos(yaw / 2), 0 * t, 0 * t, np.sin(yaw / 2)], axis=1)
    paths = [np.stack([2.0 * t, np.full(n, y), np.full(n, -1.5)], axis=1) for y in (-1, 0, 1)]
    run = Run(0, [Drone(p, quat) for p in paths], ended_s=(n - 1) * dt, reason="time_limit")
    gates = [
        Gate([1.0, 0.0, -1.5], 0.0, (1.0, 1.0), 0.1),
        Gate([3.0, 0.5, -1.5], 0.4, (1.0, 1.0), 0.1),
    ]
    pole = Cylinder([2.0, 1.8, -1.0], 0.1, 2.0)
    episode = Episode(0, dt, [run], gates=gates, obstacles=[pole]).to_json()
    data = {
        "title": "race",
        "agents": [{"name": "fleet", "label": "fleet", "color": "#1f77b4"}],
        "vehicle": Vehicle(0.1, X_ARM_ANGLES_RAD).to_json(),
        "world": {"ground_z_m": 0.0},
        "grid": None,
        "rows": [],
        "cells": [{"index": 0, "label": "", "cell": {}, "episodes": [episode]}],
    }
    page = Page(browser, write_page(tmp_path / "race.html", data))
    check_clean_load(page)
    page.page.locator("#slider").focus()
    page.page.keyboard.press("End")
    (view,) = page.state()["views"]
    assert sorted(view["objects"]) == ["cylinder", "gate", "gate"]
    assert [d["drone"] for d in view["drones"]] == [0, 1, 2]
    a = X_ARM_ANGLES_RAD[0]  # rotor 1 of the X layout: 45 degrees right of the nose
    for drone, p in zip(view["drones"], paths):
        c, s = math.cos(yaw[-1]), math.sin(yaw[-1])
        arm_body = drone["scale"] * 0.1 * np.array([math.cos(a), math.sin(a), 0.0])
        hub = p[-1] + np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ arm_body
        np.testing.assert_allclose(drone["position_enu"], ned_to_enu(p[-1]), atol=1e-3)
        np.testing.assert_allclose(drone["front_enu"], ned_to_enu(hub), atol=2e-3)
    pixels = page.view_pixels()
    orange = (np.abs(pixels - [255, 127, 14]).sum(axis=2) < 120).sum()  # the gate frames
    assert orange > 100
