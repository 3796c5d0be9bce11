"""quadgym.geometry: gate passes, contacts, range rays, track files, generator, perturbation."""

from __future__ import annotations

import numpy as np
import pytest

from quadgym.config import ConfigError
from quadgym.geometry import (
    Box,
    Gate,
    Pole,
    Track,
    TrackBatch,
    contacts,
    gate_passes,
    load_track,
    save_track,
)
from quadgym.geometry.batch import GATE_TABLE
from quadgym.geometry.generate import GeneratorConfig, PerturbConfig, perturb, random_track
from quadgym.geometry.sensing import nearest_obstacles_body, next_gates_body, range_sensor
from quadgym.geometry.shapes import rot_z

RADIUS = 0.3
# one gate at (5, 0, -2) facing north (pass heading +x), a pole at (10, 3) of radius 0.2
TRACK = Track(
    gates=(Gate((5.0, 0.0, -2.0), 0.0), Gate((12.0, 8.0, -2.0), 1.57)),
    poles=(Pole((10.0, 3.0), 0.2, 4.0),),
)


def batch(n=1):
    return TrackBatch.from_track(TRACK, n)


def seg(*points):
    """``(S + 1, 1, 3)`` substep positions of one env."""
    return np.asarray(points, dtype=np.float64)[:, None, :]


def test_through_the_centre_passes_and_counts_up():
    res = gate_passes(batch(), [0], seg((3, 0, -2), (7, 0, -2)), radius_m=RADIUS)
    assert res.count.tolist() == [1] and res.next_gate.tolist() == [1]
    hit = contacts(batch(), seg((3, 0, -2), (7, 0, -2)), radius_m=RADIUS)
    assert hit.kind.tolist() == [0]
    # nearest solid: the bars at 0.75 m from the centre line
    assert hit.clearance_m[0] == pytest.approx(0.75 - RADIUS, abs=1e-9)


def test_through_the_frame_edge_is_a_gate_frame_collision():
    path = seg((3, 0.7, -2), (7, 0.7, -2))  # inside the opening, but 0.05 m from the bar
    assert gate_passes(batch(), [0], path, radius_m=RADIUS).count.tolist() == [0]
    hit = contacts(batch(), path, radius_m=RADIUS)
    assert hit.kind_names().tolist() == ["gate_frame"]
    assert hit.clearance_m[0] == pytest.approx(0.05 - RADIUS, abs=1e-9)


def test_around_the_gate_and_backwards_are_no_pass():
    around = seg((3, 0, -2), (5, 2.5, -2), (7, 0, -2))  # crosses the plane beside the frame
    res = gate_passes(batch(), [0], around, radius_m=RADIUS)
    assert res.count.tolist() == [0]
    assert contacts(batch(), around, radius_m=RADIUS).kind.tolist() == [0]
    backwards = seg((7, 0, -2), (3, 0, -2))
    assert gate_passes(batch(), [0], backwards, radius_m=RADIUS).count.tolist() == [0]


def test_skipping_a_gate_is_no_pass():
    # through gate 1 (heading east) while gate 0 is next
    res = gate_passes(batch(), [0], seg((12, 6, -2), (12, 10, -2)), radius_m=RADIUS)
    assert res.count.tolist() == [0] and res.next_gate.tolist() == [0]
    res = gate_passes(batch(), [1], seg((12, 6, -2), (12, 10, -2)), radius_m=RADIUS)
    assert res.count.tolist() == [1]


def test_fast_crossing_between_control_steps_is_found_on_its_substep():
    # control-step ends on both sides far from the gate; only substeps see the crossing
    path = seg((0, 0, -2), (4.5, 0, -2), (5.5, 0, -2), (10, 0, -2.5))
    res = gate_passes(batch(), [0], path, radius_m=RADIUS)
    assert res.count.tolist() == [1] and res.substep.tolist() == [1]
    # a 20 m jump straight through a pole: no end point near it, the swept sphere hits it
    hit = contacts(batch(), seg((10, -10, -2), (10, 10, -2)), radius_m=RADIUS)
    assert hit.kind_names().tolist() == ["pole"]
    assert hit.clearance_m[0] == pytest.approx(-0.2 - RADIUS, abs=6e-8 * 20.0)  # 6e-8 L


def test_pole_and_ground_contacts_have_their_kind_and_first_substep():
    b = batch(3)
    path = np.stack(  # (S + 1, N, 3): env 0 passes the pole at 1 m, env 1 at 0.45 m from its
        [  # axis, env 2 descends to 0.2 m altitude on its second substep
            [(10, 2.0, -2), (10, 2.55, -2), (14, 0, -1.0)],
            [(10.5, 2.0, -2), (10.5, 2.55, -2), (14, 0, -0.5)],
            [(11, 2.0, -2), (11, 2.55, -2), (14, 0, -0.2)],
        ]
    )
    hit = contacts(b, path, radius_m=RADIUS)
    assert hit.kind_names().tolist() == ["none", "pole", "ground"]
    assert hit.substep.tolist() == [-1, 0, 1]
    assert hit.clearance_m[0] == pytest.approx(1.0 - 0.2 - RADIUS, abs=1e-9)
    assert hit.clearance_m[1] == pytest.approx(0.45 - 0.2 - RADIUS, abs=1e-9)
    assert hit.clearance_m[2] == pytest.approx(0.2 - RADIUS, abs=1e-12)


def test_the_top_of_a_pole_is_part_of_it():
    over = contacts(batch(), seg((10, 3, -4.5), (10.1, 3, -4.5)), radius_m=RADIUS)
    assert over.kind.tolist() == [0] and over.clearance_m[0] == pytest.approx(0.5 - RADIUS)
    corner = contacts(batch(), seg((10.4, 3, -4.2), (10.5, 3, -4.2)), radius_m=RADIUS)
    assert corner.clearance_m[0] == pytest.approx(np.hypot(0.2, 0.2) - RADIUS, abs=1e-9)


def test_rays_equal_the_closed_form_against_a_pole_and_the_ground():
    b = batch(2)
    pos = np.array([[10.0, 0.0, -2.0], [10.0, 0.0, -2.0]])
    yaw = np.array([np.pi / 2, 0.0])  # env 0 looks east (at the pole), env 1 north
    rot = rot_z(yaw)
    dirs = np.array([[1.0, 0, 0], [0, 0, 1.0], [-1, 0, 0], [1.0, 0, 1.0]])
    d = range_sensor(b, pos, rot, dirs, max_range_m=6.0)
    assert d[0, 0] == pytest.approx(3.0 - 0.2)  # pole surface
    assert d[:, 1] == pytest.approx([2.0, 2.0])  # straight down: the altitude
    assert d[0, 2] == pytest.approx(6.0)  # open sky west: clipped
    assert d[1, 3] == pytest.approx(2.0 * np.sqrt(2.0))  # 45 deg down to the ground
    # env 1 looking north: the second gate's bars are off to the side; the ray hits nothing
    # until the max range
    assert d[1, 0] == pytest.approx(6.0)


def test_rays_equal_the_closed_form_against_a_gate_bar_and_a_box():
    track = Track(gates=TRACK.gates, boxes=(Box((0.0, 10.0, -1.0), (2.0, 2.0, 2.0), 0.0),))
    b = TrackBatch.from_track(track, 3)
    pos = np.array([[5.0, -3.0, -2.0], [3.0, 0.0, -2.0], [0.0, 5.0, -1.0]])
    rot = rot_z(np.array([np.pi / 2, 0.0, np.pi / 2]))  # east, north, east
    d = range_sensor(b, pos, rot, np.array([[1.0, 0.0, 0.0]]), max_range_m=8.0)
    assert d[0, 0] == pytest.approx(3.0 - 0.95)  # the outer face of gate 0's left bar
    assert d[1, 0] == pytest.approx(8.0)  # straight through the opening
    assert d[2, 0] == pytest.approx(5.0 - 1.0)  # the box's west face


def test_next_gates_and_nearest_obstacles_in_the_body_frame():
    b = batch(1)
    pos, rot = np.array([[0.0, 0.0, -2.0]]), rot_z(np.array([np.pi / 2]))  # facing east
    center, normal = next_gates_body(b, [1], pos, rot, count=2)
    # gate 1 at (12, 8) world = (8 right... ) body: x = east = 8, y = -north = -12
    assert center[0, 0] == pytest.approx([8.0, -12.0, 0.0])
    assert center[0, 1] == pytest.approx([0.0, -5.0, 0.0])  # wraps to gate 0
    assert normal[0, 1] == pytest.approx([0.0, -1.0, 0.0], abs=1e-12)
    vec, dist = nearest_obstacles_body(b, pos, rot, count=2, max_range_m=20.0)
    assert dist[0, 0] == pytest.approx(np.hypot(10, 3) - 0.2)
    assert dist[0, 1] == 20.0 and vec[0, 1].tolist() == [0.0, 0.0, 0.0]  # padded slot


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            "gates: [{center_m: [0, 0, -2]}]\npoles: [{position_m: [0.05, 0.3]}]",
            "track.gates[0].center_m: gate 0 intersects pole 0",
        ),
        ("gates: [{center_m: [0, 0, -2], colour: red}]", "'track.gates[0].colour'"),
        (
            "gates: [{center_m: [0, 0, -2]}, {center_m: [9, 0, -2]}, {center_m: [5, .inf, -2]}]",
            "track.gates[2].center_m[1]: expected a finite number",
        ),
        (
            "gates: [{center_m: [0, 0, -2]}, {center_m: [0, 1.0, -2.2]}]",
            "track.gates[1].center_m: gate 1 overlaps gate 0",
        ),
        ("gates: [{center_m: [0, 0, -0.5]}]", "track.gates[0].center_m: the gate reaches"),
        ("gates: [{center_m: [0, 0, -2], width_m: -1}]", "track.gates[0]: width_m must be"),
        (
            "gates: [{center_m: [0, 0, -2]}]\nstart: {position_m: [0, 0, 1]}",
            "track.start.position_m",
        ),
    ],
)
def test_track_file_errors_name_the_field(tmp_path, text, message):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError) as err:
        load_track(path)
    assert message in str(err.value)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("name", ["loop4", "figure8", "technical"])
def test_packaged_tracks_load(name):
    track = load_track(name)
    assert track.name == name and track.num_gates >= 4
    # the start is outside every solid and above the ground
    b = TrackBatch.from_track(track)
    start = np.asarray(track.start.position_m)[None]
    assert contacts(b, start, start, radius_m=0.4).kind.tolist() == [0]


def test_random_tracks_are_feasible_seeded_and_saved(tmp_path):
    cfg = GeneratorConfig(num_gates=5, num_poles=3)
    a = random_track(np.random.default_rng(3), cfg)
    b = random_track(np.random.default_rng(3), cfg)
    assert a == b and a.num_gates == 5 and len(a.poles) == 3
    c = random_track(np.random.default_rng(4), cfg)
    assert c != a
    save_track(a, tmp_path / "random.yaml")  # a drawn track can be kept as a track file
    assert load_track(tmp_path / "random.yaml") == a
    pts = np.array([g.center_m for g in a.gates])
    legs = np.linalg.norm(np.roll(pts, -1, 0) - pts, axis=1)
    assert legs.min() >= cfg.min_gate_distance_m and legs.max() <= cfg.max_gate_distance_m
    assert (-pts[:, 2] >= cfg.altitude_m[0]).all() and (-pts[:, 2] <= cfg.altitude_m[1]).all()
    # a straight flight from gate to gate keeps the poles beyond the corridor clearance
    tb = TrackBatch.from_track(a)
    loop = np.concatenate([pts, pts[:1]])[:, None]
    hit = contacts(tb, loop, radius_m=0.0)
    assert hit.kind.tolist() == [0]


def test_level2_perturbation_is_reproducible_by_seed_and_bounded():
    nominal = TrackBatch.from_track(load_track("technical"), 8)
    one = perturb(nominal, np.random.default_rng(7))
    two = perturb(nominal, np.random.default_rng(7))
    other = perturb(nominal, np.random.default_rng(8))
    assert np.array_equal(one.gate_center_m, two.gate_center_m)
    assert np.array_equal(one.pole_xy_m, two.pole_xy_m)
    assert not np.array_equal(one.gate_center_m, other.gate_center_m)
    cfg = PerturbConfig()
    moved = one.gate_center_m - nominal.gate_center_m
    assert np.all(np.abs(moved) <= np.asarray(cfg.gate_position_m) + 1e-12)
    assert np.all(np.abs(one.gate_yaw_rad - nominal.gate_yaw_rad) <= cfg.gate_yaw_rad)
    assert np.abs(moved[..., :2]).max() > 0.1  # it does move
    # envs outside the mask keep the nominal poses
    mask = np.arange(8) % 2 == 0
    part = perturb(nominal, np.random.default_rng(7), mask=mask)
    assert np.array_equal(part.gate_center_m[mask], one.gate_center_m[mask])
    assert np.array_equal(part.gate_center_m[~mask], nominal.gate_center_m[~mask])


def test_contacts_equal_a_brute_force_sampling_of_every_solid():
    from quadgym.geometry.distance import box_sdf, cylinder_sdf

    track = load_track("technical")
    n, b = 300, TrackBatch.from_track(load_track("technical"), 300)
    rng = np.random.default_rng(5)
    g = np.array([gate.center_m for gate in track.gates])
    i = rng.integers(0, len(g), n)
    p0 = g[i] + rng.normal(0, 0.8, (n, 3))
    p1 = p0 + rng.normal(0, 0.3, (n, 3))
    hit = contacts(b, p0, p1, radius_m=RADIUS, max_clearance_m=5.0)
    s = np.linspace(0, 1, 2001)
    pts = p0[:, None] + s[None, :, None] * (p1 - p0)[:, None]  # (N, S, 3)
    centers, rots, halves, _ = b.solid_boxes
    local = np.einsum("nmji,nsmj->nsmi", rots, pts[:, :, None] - centers[:, None])
    d_box = box_sdf(local, halves[:, None])  # (N, S, M)
    d_pole = cylinder_sdf(
        pts[:, :, None], b.pole_xy_m[:, None], b.pole_radius_m[:, None], b.pole_height_m[:, None]
    )
    d_ground = -pts[..., 2]
    brute = np.minimum(np.minimum(d_box.min(-1), d_pole.min(-1)), d_ground).min(-1) - RADIUS
    length = np.linalg.norm(p1 - p0, axis=1)
    assert np.all(hit.clearance_m <= brute + 1e-9)  # sampling only overestimates
    assert np.all(hit.clearance_m >= brute - length / 2000 - 1e-9)
    assert (hit.kind != 0).sum() > 20 and (hit.kind == 0).sum() > 20  # both cases met
    assert np.array_equal(hit.kind != 0, hit.clearance_m <= 0)
    # without the exact clearance the contact decisions stay the same
    fast = contacts(b, p0, p1, radius_m=RADIUS, max_clearance_m=5.0, exact_clearance=False)
    assert np.array_equal(fast.kind != 0, hit.kind != 0)
    assert np.all(fast.clearance_m >= hit.clearance_m - 1e-9)


def brute_distance(b: TrackBatch, pts: np.ndarray) -> np.ndarray:
    """Smallest signed distance ``(N, K)`` of points ``(N, K, 3)`` to each env's solids
    (every bar, box and pole; no ground), solid by solid."""
    from quadgym.geometry.distance import box_sdf, cylinder_sdf

    centers, rots, halves, _ = b.solid_boxes
    local = np.einsum("nmji,nkmj->nkmi", rots, pts[:, :, None] - centers[:, None])
    d_box = box_sdf(local, halves[:, None]).min(-1)
    d_pole = cylinder_sdf(
        pts[:, :, None], b.pole_xy_m[:, None], b.pole_radius_m[:, None], b.pole_height_m[:, None]
    )
    return np.minimum(d_box, d_pole.min(-1, initial=np.inf))


@pytest.mark.parametrize("name", ["loop4", "technical"])
def test_the_clearance_grid_bounds_the_distance_from_below(name):
    from quadgym.geometry import clearance_grid, perturbation_slack

    track = load_track(name)
    grid = clearance_grid(track)
    rng = np.random.default_rng(1)
    g = np.array([gate.center_m for gate in track.gates])
    # around the gates, inside solids, and far outside the grid
    pts = np.concatenate(
        [
            g[rng.integers(0, len(g), 3000)] + rng.normal(0, 1.0, (3000, 3)),
            rng.normal(0, 30, (200, 3)),
        ]
    )
    exact = brute_distance(TrackBatch.from_track(track), pts[None])[0]
    lower = grid.lower_bound(pts)
    assert np.all(lower <= exact)
    # above the ground near the solids, where the broad phase needs it: within a cell diagonal
    near = (exact < 1.5) & (pts[:, 2] <= 0.0)
    assert near.sum() > 300 and np.all(exact[near] - lower[near] <= 0.2 * np.sqrt(3) + 1e-6)
    # level 2: every perturbed track keeps the grid's bound, loosened by the slack
    cfg = PerturbConfig()
    moved = perturb(TrackBatch.from_track(track, 8), np.random.default_rng(4), cfg)
    slack = perturbation_slack(
        moved, cfg.gate_position_m, cfg.gate_yaw_rad, cfg.obstacle_position_m
    )
    loose = grid.with_slack(slack).lower_bound(pts)
    assert np.all(loose[None] <= brute_distance(moved, np.broadcast_to(pts, (8, *pts.shape))))


def random_flights(track: Track, n: int, steps: int, rng, duration_s=0.02, spread_m=1.0):
    """``(steps + 1, n, 3)`` substep positions of n drones on ballistic arcs at 0-30 m/s
    towards a gate of ``track`` (some through it, some into a solid), and that gate."""
    b = TrackBatch.from_track(track, n)
    g = b.gate_center_m
    i, rows = rng.integers(0, g.shape[1], n), np.arange(n)
    normal = b.gate_rotation[rows, i][..., :, 0]
    start = g[rows, i] - normal * rng.uniform(0.0, 3.0, (n, 1))
    start += rng.normal(0, spread_m, (n, 3))
    start[:, 2] = np.minimum(start[:, 2], -0.05)
    velocity = normal * rng.uniform(0, 30, (n, 1)) + rng.normal(0, 3, (n, 3))
    t = np.linspace(0.0, duration_s, steps + 1)[:, None, None]
    return start + velocity * t + 0.5 * np.array([0, 0, 9.81]) * t**2, i


def test_grid_culled_contacts_equal_the_full_check_and_a_brute_force_sampling():
    from quadgym.geometry import clearance_grid

    track = load_track("technical")
    n, rng = 2000, np.random.default_rng(8)
    b, grid = TrackBatch.from_track(track, n), clearance_grid(track)
    path, _ = random_flights(track, n, 2, rng)
    bound = rng.uniform(-0.1, 1.0, n)  # per-env clearance bounds (a running minimum)
    results = {}
    for exact in (True, False):
        full = contacts(b, path, radius_m=0.4, max_clearance_m=bound, exact_clearance=exact)
        culled = contacts(
            b, path, radius_m=0.4, max_clearance_m=bound, exact_clearance=exact, grid=grid
        )
        for got, want in zip(culled, full):
            np.testing.assert_array_equal(got, want)
        results[exact] = full
    # the swept sphere against every solid at 200 points per segment (and the ground)
    s = np.linspace(0, 1, 201)[:, None, None]
    fine = np.concatenate([path[k] + s * (path[k + 1] - path[k]) for k in range(2)], axis=0)
    fine = fine.transpose(1, 0, 2)  # (N, samples, 3)
    brute = np.minimum(brute_distance(b, fine), -fine[..., 2]).min(axis=1) - 0.4
    sample = np.linalg.norm(path[1:] - path[:-1], axis=2).max(axis=0) / 200  # m between samples
    exact = results[True]
    want = np.minimum(brute, bound)  # the clearance is clipped at the bound
    assert np.all(exact.clearance_m <= want + 1e-9)
    assert np.all(exact.clearance_m >= want - sample / 2 - 1e-9)
    touch = exact.kind != 0
    assert touch.sum() > 50 and (~touch).sum() > 50  # both met
    assert np.all(touch[brute <= 0]) and not np.any(touch[brute > sample / 2])
    assert np.array_equal(results[False].kind != 0, touch)  # the same decisions either way


def passes_reference(b: TrackBatch, counter, path, radius_m):
    """The gate rule of quadgym.geometry.events written out env by env, substep by substep."""
    n, g = b.num_envs, b.num_gates
    count, counter, first = np.zeros(n, int), np.array(counter), np.full(n, -1)
    for e in range(n):
        for k in range(path.shape[0] - 1):
            gate = counter[e] % g
            rot, c = b.gate_rotation[e, gate], b.gate_center_m[e, gate]
            a, z = rot.T @ (path[k, e] - c), rot.T @ (path[k + 1, e] - c)
            if a[0] < 0 <= z[0]:
                hit = a + (-a[0] / (z[0] - a[0])) * (z - a)
                half = b.gate_half_opening_m[e, gate] - radius_m
                if abs(hit[1]) <= half[0] and abs(hit[2]) <= half[1]:
                    counter[e] += 1
                    count[e] += 1
                    first[e] = k if first[e] < 0 else first[e]
    return count, counter, first


def test_gate_passes_equal_a_substep_by_substep_reference():
    track = load_track("technical")
    rng = np.random.default_rng(9)
    path, gate = random_flights(track, 600, 4, rng, duration_s=0.2, spread_m=0.3)
    b = TrackBatch.from_track(track, 600)
    counter = gate + 6 * rng.integers(0, 2, 600)  # heading for the next gate, lap 1 or 2
    counter[:100] -= 1  # and some for the gate before it (a skip: no pass)
    got = gate_passes(b, counter, path, radius_m=0.4)
    want = passes_reference(b, counter, path, 0.4)
    for a, w in zip(got, want):
        np.testing.assert_array_equal(a, w)
    assert got.count.sum() > 30  # passes met, some of them on a later substep
    assert (got.substep > 0).sum() > 5


def test_a_subset_keeps_the_derived_arrays_equal_to_computing_them_again():
    track = load_track("technical")
    full = perturb(TrackBatch.from_track(track, 6), np.random.default_rng(2))
    warm = (full.gate_table, full.gate_bars, full.solid_boxes, full.box_bound_m)  # computed
    assert warm[0].shape[0] == len(GATE_TABLE)
    for envs in (slice(0, 4), np.array([5, 1, 3])):
        part = full.subset(envs)
        fresh = full.replace()  # the same arrays, nothing derived yet
        fresh = TrackBatch(**{k: v[envs] for k, v in vars(fresh).items() if k != "laps"})
        for name in ("gate_table", "gate_rotation", "box_rotation", "gate_bound_m"):
            np.testing.assert_array_equal(getattr(part, name), getattr(fresh, name))
        for a, b in zip(
            part.gate_bars + part.solid_boxes[:3], fresh.gate_bars + fresh.solid_boxes[:3]
        ):
            np.testing.assert_array_equal(a, b)
    assert full.head(6) is full


def sensed_reference(b: TrackBatch, counter, pos, rot, count, max_range):
    """The next gates and nearest obstacles written out env by env (body frame: R^T v)."""
    n, g = b.num_envs, b.num_gates
    gates, near, dist = np.zeros((n, count, 2, 3)), np.zeros((n, count, 3)), np.zeros((n, count))
    for e in range(n):
        rt = rot[e].T
        for j in range(count):
            k = (counter[e] + j) % g
            gates[e, j, 0] = rt @ (b.gate_center_m[e, k] - pos[e])
            gates[e, j, 1] = rt @ b.gate_rotation[e, k][:, 0]
        points = []
        for xy, r, h in zip(b.pole_xy_m[e], b.pole_radius_m[e], b.pole_height_m[e]):
            radial = pos[e, :2] - xy
            rho = np.linalg.norm(radial)
            xy_c = xy + radial * min(1.0, r / max(rho, 1e-12))
            points.append([*xy_c, min(max(pos[e, 2], -h), 0.0)])
        for c, half, rb in zip(b.box_center_m[e], b.box_half_m[e], b.box_rotation[e]):
            points.append(c + rb @ np.clip(rb.T @ (pos[e] - c), -half, half))
        vecs = np.asarray(points).reshape(-1, 3) - pos[e]
        d = np.linalg.norm(vecs, axis=1)
        for slot, i in enumerate(np.argsort(d, kind="stable")[:count]):
            if d[i] <= max_range:
                near[e, slot], dist[e, slot] = rt @ vecs[i], d[i]
            else:
                dist[e, slot] = max_range
        dist[e, len(d) :] = max_range
    return gates, near, dist


def test_next_gates_and_nearest_obstacles_equal_an_env_by_env_reference():
    """The compiled rows against the definitions, on perturbed technical tracks (poles and a
    box), at random poses, some inside the box, some far out of range."""
    track = load_track("technical")
    rng = np.random.default_rng(4)
    n = 400
    b = perturb(TrackBatch.from_track(track, n), rng)
    pos = rng.uniform([-5, -5, -4], [25, 20, 0], (n, 3))
    pos[:20] = b.box_center_m[:20, 0] + rng.uniform(-0.1, 0.1, (20, 3))  # inside the box
    yaw, pitch = rng.uniform(-np.pi, np.pi, n), rng.uniform(-1, 1, n)
    rot = np.einsum("nij,njk->nik", rot_z(yaw), rot_z(pitch)[:, [2, 0, 1]][:, :, [2, 0, 1]])
    counter = rng.integers(0, 20, n)
    for count, max_range in ((2, 6.0), (7, 30.0)):  # 7 slots: more than the 5 obstacles
        want = sensed_reference(b, counter, pos, rot, count, max_range)
        center, normal = next_gates_body(b, counter, pos, rot, count=count)
        vec, dist = nearest_obstacles_body(b, pos, rot, count=count, max_range_m=max_range)
        np.testing.assert_allclose(center, want[0][:, :, 0], atol=1e-12)
        np.testing.assert_allclose(normal, want[0][:, :, 1], atol=1e-12)
        np.testing.assert_allclose(vec, want[1], atol=1e-12)
        np.testing.assert_allclose(dist, want[2], atol=1e-12)
    assert (dist[:20, 0] == 0.0).all() and (dist == 30.0).any() and (dist < 6.0).any()


def test_rays_stop_on_the_first_surface_they_meet():
    """Every ray of a 16-ray sensor at random poses on technical: where it stops short of
    the range the point lies on a solid's surface (gate bars, poles, box, ground), and no
    point of the ray before it lies inside one; where it reports the range, none does."""
    from quadgym.geometry.grid import _solid_distance
    from quadgym.geometry.sensing import fibonacci_directions

    track = load_track("technical")
    rng = np.random.default_rng(6)
    n, max_range = 300, 5.0
    pos = rng.uniform([-3, -3, -4], [22, 18, -0.3], (n, 3))
    rot = rot_z(rng.uniform(-np.pi, np.pi, n))
    dirs = fibonacci_directions(16)
    t = range_sensor(TrackBatch.from_track(track, n), pos, rot, dirs, max_range)
    world = np.einsum("nij,kj->nki", rot, dirs)
    one = TrackBatch.from_track(track)

    def sdf(points):  # the solids' and the ground's signed distance
        flat = points.reshape(-1, 3)
        return np.minimum(_solid_distance(one, flat), -flat[:, 2]).reshape(points.shape[:-1])

    hit = t < max_range
    ends = pos[:, None] + t[..., None] * world
    assert np.abs(sdf(ends[hit])).max() < 1e-9
    frac = np.linspace(0.0, 1.0, 201)[:-1]  # before the stop (or along the whole range)
    before = pos[:, None, None] + (t[..., None] * frac)[..., None] * world[:, :, None]
    assert sdf(before).min() > -1e-9
    assert 0.1 < hit.mean() < 0.9
