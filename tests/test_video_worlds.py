"""Flight videos of worlds: Race-v0's gates and obstacles, a fleet's whole group.

Real evaluations (``quadgym evaluate ... --video 1``) read back with imageio; the drawing is
found by its colours in the decoded H.264 frames (tolerance for the codec's chroma).
"""

from __future__ import annotations

import dataclasses
import json

import imageio.v2 as imageio
import imageio_ffmpeg
import numpy as np
import pytest
from matplotlib.colors import to_rgb
from scipy import ndimage

from quadgym.cli.evaluate import main
from quadgym.dynamics import QuadrotorParams
from quadgym.envs import load_task_config
from quadgym.evaluation import compare, make_controller_agents
from quadgym.evaluation.plots import plot_all, plot_trajectories_3d
from quadgym.evaluation.race_plots import GATE_COLOUR, race_plots
from quadgym.evaluation.rollout import make_env
from quadgym.evaluation.video import frame_samples, write_comparison_video
from quadgym.evaluation.video_fleet import CONTACT_COLOUR, drone_colour
from quadgym.evaluation.video_race import PASSED_COLOUR
from quadgym.evaluation.world import episode_track, gate_pass_samples

FPS = 25.0


def frames_of(path):
    reader = imageio.get_reader(path, format="FFMPEG")
    frames = np.stack(list(reader.iter_data())).astype(np.int64)
    reader.close()
    return frames


def colour_mask(frame, colour, tol=50):
    """Pixels within ``tol`` (per channel, 0-255) of ``colour``."""
    rgb = np.array(to_rgb(colour)) * 255.0
    return np.abs(frame - rgb).max(axis=-1) < tol


def blobs(mask, min_px=60):
    """Connected regions of at least ``min_px`` pixels: their centroids (row, col), the
    largest first."""
    labels, n = ndimage.label(mask, structure=np.ones((3, 3)))
    sizes = ndimage.sum(mask, labels, range(1, n + 1))
    idx = [int(i) + 1 for i in np.argsort(-sizes) if sizes[i] >= min_px]
    return np.array(ndimage.center_of_mass(mask, labels, idx)).reshape(-1, 2)


def evaluate(tmp_path, *args):
    out = tmp_path / "eval"
    argv = [*args, "--episodes", "1", "--video", "1", "--no-plots", "--out", str(out)]
    assert main(argv) == 0
    return out, json.loads((out / "metrics.json").read_text())


def test_race_video_draws_every_gate_and_the_gates_passed(tmp_path):
    out, doc = evaluate(
        tmp_path, "--task", "race", "--controller", "minsnap-lqr", "--set", "episode_s=3.0"
    )
    path = out / "flights.mp4"
    (row,) = doc["rows"]
    assert row["gates_passed_mean"] == 1.0  # loop4's gate 0 in 3 s, then the time limit
    # 150 steps at 50 Hz, every 2nd sample at 25 fps, then 0.5 s held at the end.
    expected = len(frame_samples(150, 2, 12))
    counted, secs = imageio_ffmpeg.count_frames_and_secs(str(path))
    assert counted == expected == 88 and secs == pytest.approx(expected / FPS, abs=0.05)
    frames = frames_of(path)
    assert frames.shape == (expected, 360, 480, 3)
    # Frame 0: loop4's four gate frames, four separate blobs of the gate colour; nothing passed yet.
    assert len(blobs(colour_mask(frames[0], GATE_COLOUR))) == 4
    assert colour_mask(frames[0], PASSED_COLOUR).sum() == 0
    # The last frame: gate 0's opening outlined green, inside one of the gate blobs.
    passed = colour_mask(frames[-1], PASSED_COLOUR)
    assert passed.sum() > 100
    (centre,) = blobs(passed)
    gates = blobs(colour_mask(frames[0], GATE_COLOUR))
    assert np.min(np.linalg.norm(gates - centre, axis=1)) < 8.0  # px


@pytest.fixture(scope="module")
def level3():
    """Two level-3 episodes (a random track each) of a hovering LQR: config and recording."""
    cfg = load_task_config("race", episode_s=0.2, race={"level": 3, "random_pool": 4})
    agents = make_controller_agents(["lqr-rigid"], QuadrotorParams.default())
    return cfg, compare(agents, cfg, episodes=2, seed=5)[0]


def test_the_recorded_world_is_each_episodes_own_track(level3):
    cfg, traj = level3
    env = make_env(cfg, 2)
    env.reset(seed=5)
    world = env.task_core.episode_world(env.task_state)
    assert set(traj.world) == set(world)
    for key, value in world.items():
        np.testing.assert_array_equal(traj.world[key], value)
    env.close()
    a, b = episode_track(traj, 0), episode_track(traj, 1)
    assert a.num_envs == b.num_envs == 1 and a.laps == cfg.race.nominal_track.laps
    assert not np.allclose(a.gate_center_m, b.gate_center_m)  # two different random tracks


def test_race_video_without_the_world_has_no_gates(level3, tmp_path):
    _, traj = level3
    plain = dataclasses.replace(traj, world={})
    opts = {"episodes": 2, "panel_px": (240, 184), "hold_s": 0.0}
    write_comparison_video([traj], tmp_path / "race.mp4", **opts)
    write_comparison_video([plain], tmp_path / "plain.mp4", **opts)
    race, without = frames_of(tmp_path / "race.mp4"), frames_of(tmp_path / "plain.mp4")
    assert race.shape == without.shape == (2 * len(frame_samples(10, 2, 0)), 184, 240, 3)
    assert colour_mask(race[0], GATE_COLOUR).sum() > 60
    assert colour_mask(without[0], GATE_COLOUR).sum() == 0
    # Episode 1 (frame 6 on) shows its own track: the gates sit elsewhere.
    first, second = colour_mask(race[0], GATE_COLOUR), colour_mask(race[6], GATE_COLOUR)
    assert (first ^ second).sum() > 0.5 * first.sum()


def test_fleet_video_shows_every_drone_and_the_colliding_pair(tmp_path):
    # pid-orca swaps without contact; lqr-rigid flies straight at the centre and collides.
    out, doc = evaluate(
        tmp_path,
        *("--task", "swap", "--num-drones", "4", "--set", "episode_s=1.6"),
        *("--controller", "pid-orca", "--controller", "lqr-rigid"),
    )
    reasons = {r["agent"]: r["reasons"] for r in doc["rows"]}
    assert reasons["pid-orca"].get("collision", 0) == 0 and reasons["lqr-rigid"]["collision"] == 1
    frames = frames_of(out / "flights.mp4")
    assert frames.shape == (len(frame_samples(80, 2, 12)), 360, 960, 3)
    left, right = frames[:, :, :480], frames[:, :, 480:]
    # The four drones of the group at the end: four trails of four colours, apart.
    centres = []
    for i in range(4):
        found = blobs(colour_mask(left[-1], drone_colour(i)), min_px=40)
        assert len(found) >= 1, f"drone {i} ({drone_colour(i)}) not drawn"
        centres.append(found[0])
    gaps = np.linalg.norm(np.array(centres)[:, None] - np.array(centres)[None], axis=-1)
    assert np.all(gaps[np.triu_indices(4, 1)] > 10.0)  # px
    # The collision: the pair ringed in magenta at the end, only in lqr-rigid's panel.
    assert colour_mask(right[-1], CONTACT_COLOUR).sum() > 80
    assert max(colour_mask(f, CONTACT_COLOUR).sum() for f in left) == 0


@pytest.fixture(scope="module")
def loop4_flight():
    """minsnap-lqr through loop4's gate 0 (3 s) and a hovering LQR, on the same start."""
    cfg = load_task_config("race", episode_s=3.0)
    agents = make_controller_agents(["minsnap-lqr", "lqr-rigid"], QuadrotorParams.default())
    return compare(agents, cfg, episodes=1, seed=0)


def test_gate_passes_on_the_recorded_path_match_the_envs_count(loop4_flight):
    flown, hover = loop4_flight
    passes = gate_pass_samples(flown, 0)
    assert flown.end_info["gates_passed"][0] == len(passes) == 1
    # The sample after the pass is past gate 0's plane (x = 4 m north), the one before is not.
    assert flown.position[passes[0] - 1, 0, 0] < 4.0 <= flown.position[passes[0], 0, 0]
    assert len(gate_pass_samples(hover, 0)) == 0


def test_race_plots_draw_the_track_and_hover_plots_do_not(loop4_flight, tmp_path):
    rows = [{"agent": t.agent} for t in loop4_flight]
    files = plot_all(loop4_flight, rows, tmp_path / "race", samples=1)
    names = {f.name for f in files}
    assert {"race_top_view.png", "race_speed.png"} <= names
    top = imageio.imread(tmp_path / "race" / "race_top_view.png")[..., :3].astype(np.int64)
    # loop4's 4 gates seen from above: the 2 side bars of each, the opening between them.
    assert len(blobs(colour_mask(top, GATE_COLOUR, tol=30), min_px=30)) == 2 * 4
    three_d = imageio.imread(tmp_path / "race" / "trajectories_3d.png")[..., :3]
    assert colour_mask(three_d.astype(np.int64), GATE_COLOUR, tol=30).sum() > 500
    cfg = load_task_config("hover", episode_s=0.2)
    hover = compare(make_controller_agents(["lqr-rigid"], QuadrotorParams.default()), cfg, 1)
    assert race_plots(hover, tmp_path, 1) == []  # no race world, no race plots
    plot_trajectories_3d(hover, tmp_path / "hover_3d.png", 1)
    three_d = imageio.imread(tmp_path / "hover_3d.png")[..., :3]
    assert colour_mask(three_d.astype(np.int64), GATE_COLOUR, tol=30).sum() == 0
