"""Race-v0 (quadgym/tasks/race.py): hand-built flights through the env's gate and contact
checks, config errors, level-2 perturbations."""

import dataclasses
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

import quadgym  # noqa: F401 - registers the ids
from quadgym.config import ConfigError
from quadgym.dynamics import state as S
from quadgym.envs import QuadVectorEnv
from quadgym.tasks.race_events import COUNTER

CLI = (sys.executable, "-m", "quadgym", "evaluate", "--episodes", "1")
GATE0 = np.array([4.0, 0.0, -1.5])  # loop4's first gate, passed heading north


def near_gate0(dx, dy, dz):
    """A point ``(dx, dy, dz)`` m from loop4's first gate centre (NED)."""
    return GATE0 + np.array([dx, dy, dz])


def race_env(n=1, **race):
    return QuadVectorEnv(n, task="race", race=race)


def fly(env, position, velocity_world, rotors="hover", steps=1):
    """Place env 0 at ``position`` moving at ``velocity_world`` (level, yaw 0, so body =
    world), then step with ``rotors`` (hover speed or 0); the last info."""
    env.reset(seed=0)
    s = env.task_state
    x = s.x.copy()
    x[S.POSITION, 0] = position
    x[S.EULER, 0] = 0.0
    x[S.BODY_VELOCITY, 0] = velocity_world
    x[S.BODY_RATES, 0] = 0.0
    omega = env.params.omega_hover_rad_s if rotors == "hover" else 0.0
    x[S.ROTORS, 0] = omega
    env.task_state = s._replace(x=x)
    cmd = np.full((env.num_envs, 4), env.params.omega_hover_cmd_rad_s if rotors == "hover" else 0)
    for _ in range(steps):
        _, _, term, trunc, info = env.step(env.rotor_command_to_action(cmd))
        if term[0] or trunc[0]:
            break
    return env.task_state.task_fields["race"][:, 0], info


def test_through_the_gate_centre_is_a_pass():
    env = race_env()
    stats, _ = fly(env, near_gate0(-0.3, 0, 0), [10.0, 0, 0], steps=3)
    assert stats[0] == 1 and stats[1] == 0  # one gate, no contact
    env.close()


def test_the_progress_reward_charges_the_exit_side_of_the_next_gate_by_beyond():
    """race.reward.beyond adds that much progress distance per metre past the next gate's
    plane: flying back towards the plane from the exit side (gate 0 not passed) earns
    beyond x the distance gained along the normal on top of the plain progress; in front
    of the plane the reward is the same."""
    rewards = {}
    for beyond in (0.0, 2.0):
        for along in (0.5, -0.5):
            env = race_env(reward={"beyond": beyond})
            env.reset(seed=0)
            s = env.task_state
            x = s.x.copy()
            x[S.POSITION, 0], x[S.EULER, 0], x[S.BODY_RATES, 0] = near_gate0(along, 0, 0), 0, 0
            x[S.BODY_VELOCITY, 0], x[S.ROTORS, 0] = (-1.0, 0.0, 0.0), env.params.omega_hover_rad_s
            env.task_state = s._replace(x=x)
            cmd = np.full((1, 4), env.params.omega_hover_cmd_rad_s)
            reward = env.step(env.rotor_command_to_action(cmd))[1][0]
            gained = along - (env.state[0, S.POSITION][0] - GATE0[0])
            rewards[beyond, along] = reward, gained
    (r0, gained), (r2, _) = rewards[0.0, 0.5], rewards[2.0, 0.5]
    assert 0.015 < gained < 0.025  # 1 m/s for one 20 ms step, no pass
    np.testing.assert_allclose(r2 - r0, 2.0 * gained, rtol=1e-6)
    np.testing.assert_allclose(rewards[2.0, -0.5][0], rewards[0.0, -0.5][0], rtol=1e-12)


def test_through_the_frame_edge_is_a_gate_frame_collision():
    env = race_env()
    _, info = fly(env, near_gate0(-0.3, 0.8, 0), [10.0, 0, 0])  # the side bar is 0.75..0.95 m
    assert info["reason"][0] == "collision" and info["collision_kind"][0] == "gate_frame"
    assert info["gates_passed"][0] == 0 and not info["is_success"][0]
    env.close()


def test_around_the_gate_is_no_pass_and_no_contact():
    env = race_env()
    stats, _ = fly(env, near_gate0(-0.3, 2.0, 0), [10.0, 0, 0], steps=3)
    assert stats[0] == 0 and stats[1] == 0
    env.close()


def test_backwards_through_the_gate_is_no_pass():
    env = race_env()
    stats, _ = fly(env, near_gate0(0.3, 0, 0), [-10.0, 0, 0], steps=3)
    assert stats[0] == 0 and stats[1] == 0
    env.close()


def test_a_crossing_inside_a_control_step_is_found_on_its_substeps():
    """Rotors off at 4 Hz control: the ballistic arc crosses the gate plane a quarter into
    the step 0.32 m below the centre (inside the opening shrunk by 0.4 m: 0.35 m); the
    chord between the control-step positions crosses 0.38 m below, within the vehicle
    radius of the bottom bar. Substeps follow the arc; one segment sees a frame contact."""
    start, vel = near_gate0(-0.5, 0, 0.3), [8.0, 0, 0]
    cfg = {"control_hz": 4.0, "race": {"track": "loop4"}}
    fine = QuadVectorEnv(1, task="race", **cfg, physics_substeps=20)
    stats, _ = fly(fine, start, vel, rotors="off")
    assert stats[0] == 1 and stats[1] == 0
    coarse = QuadVectorEnv(1, task="race", **cfg, physics_substeps=1)
    _, info = fly(coarse, start, vel, rotors="off")
    assert info["collision_kind"][0] == "gate_frame"
    fine.close()
    coarse.close()


def test_pole_and_ground_contacts_name_their_kind():
    env = race_env(track="technical")
    pole = np.array([3.99, 1.61, -1.5])  # technical's first pole, radius 0.15 m
    _, info = fly(env, pole - np.array([0.65, 0, 0]), [10.0, 0, 0])
    assert info["reason"][0] == "collision" and info["collision_kind"][0] == "pole"
    _, info = fly(env, [-2.5, 0.0, -0.5], [0, 0, 10.0])
    assert info["reason"][0] == "collision" and info["collision_kind"][0] == "ground"
    env.close()


def test_all_gates_of_all_laps_complete_the_race():
    env = race_env(laps=1)
    env.reset(seed=0)
    s = env.task_state
    stats = s.task_fields["race"].copy()
    stats[0] = 3  # three of loop4's four gates passed
    env.task_state = s._replace(task_fields={**s.task_fields, "race": stats})
    s = env.task_state
    x = s.x.copy()
    x[S.POSITION, 0] = [0.0, 4.1, -1.5]  # gate 3 at (0, 4) is passed heading west
    x[S.EULER, 0] = 0.0
    x[S.BODY_VELOCITY, 0] = [0, -10.0, 0]
    x[S.ROTORS, 0] = env.params.omega_hover_rad_s
    env.task_state = s._replace(x=x)
    cmd = np.full((1, 4), env.params.omega_hover_cmd_rad_s)
    _, _, term, _, info = env.step(env.rotor_command_to_action(cmd))
    assert term[0] and info["reason"][0] == "completed" and info["is_success"][0]
    assert info["gates_passed"][0] == 4 and info["laps_completed"][0] == 1
    env.close()


def test_a_track_error_is_one_line_naming_the_field(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("gates:\n  - {center_m: [1.0, 0.0, -1.5], colour: red}\n")
    with pytest.raises(ConfigError, match=r"race.track .*track.gates\[0\].colour"):
        gym.make("quadgym/Race-v0", config={"race": {"track": str(bad)}})
    out = subprocess.run(
        [*CLI, "--task", "race", "--controller", "lqr", "--set", f"race.track={bad}"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "track.gates[0].colour" in lines[0], out.stderr


def perturbed_gates(seed, **cfg):
    env = QuadVectorEnv(4, task="race", **cfg)
    env.reset(seed=seed)
    gates = env.task_state.task_fields["track_gates"].copy()
    env.close()
    return gates


def test_level2_perturbation_is_seeded_and_needs_the_randomization_switch():
    level2 = {"race": {"track": "technical", "level": 2}, "randomization": {"mass": 0.1}}
    a, b, c = (perturbed_gates(s, **level2) for s in (3, 3, 4))
    nominal = perturbed_gates(3, race={"track": "technical"})
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    moved = np.abs(a - nominal).reshape(6, 9, 4)  # per gate: centre 3, yaw, pitch, ...
    assert 0 < moved[:, 0:2].max() <= 0.15 and moved[:, 2].max() == 0  # +-0.15 m in x, y
    assert 0 < moved[:, 3].max() <= 0.1 and moved[:, 4:].max() == 0  # +-0.1 rad yaw
    off = perturbed_gates(3, race={"track": "technical", "level": 2})  # randomization off
    assert np.array_equal(off, nominal)


def test_evaluation_flies_the_nominal_track_unless_asked(tmp_path):
    from quadgym.evaluation.experiment import EvalRequest, resolve

    cfg = tmp_path / "level2.yaml"
    cfg.write_text("task: race\nrace: {track: technical, level: 2}\nrandomization: {mass: 0.1}\n")

    def mass(**req):
        plan = resolve(EvalRequest(config=str(cfg), controller=("lqr",), **req), warn=print)
        return plan.conditions[0][0].config.randomization.mass

    assert mass() == 0.0  # switched off: the env perturbs nothing (test above)
    assert mass(keep_randomization=True) == 0.1
    assert mass(overrides=("randomization.mass=0.05",)) == 0.05


@pytest.mark.parametrize("level", [0, 3])
def test_leg_starts_sit_on_a_leg_heading_to_its_gate_clear_of_every_solid(level):
    """race.random_start: a share of the episodes starts between gate k-1 (or the track's
    start) and gate k, facing gate k, with the counter at k; the rest at the track start."""
    from quadgym.geometry import contacts
    from quadgym.tasks.race_tracks import LEG_START_CLEARANCE_M

    n, race = 600, {"track": "technical", "random_start": 0.6, "level": level}
    env = QuadVectorEnv(n, task="race", race=race, randomization={"mass": 0.1})
    env.reset(seed=4)
    core, f = env.task_core, env.task_state.task_fields
    batch, counter = core.tracks(f), f["race"][0].astype(int)
    start, home = f["start"], core.pool_starts[np.zeros(n, int)].T
    on_leg = np.any(start != home, axis=0) if level == 0 else counter > 0
    assert 0.4 < on_leg.mean() < 0.6  # 0.6 of them, less the legs a pole blocks
    g, rows = batch.num_gates, np.arange(n)
    gate = batch.gate_center_m[rows, counter % g]
    prev = np.where(
        (counter == 0)[:, None], start[:3].T, batch.gate_center_m[rows, counter % g - 1]
    )
    if level == 0:
        prev[counter == 0] = home[:3, counter == 0].T
    leg, to_start = gate - prev, start[:3].T - prev
    u = np.einsum("ij,ij->i", to_start, leg) / np.einsum("ij,ij->i", leg, leg)
    off_line = np.linalg.norm(to_start - u[:, None] * leg, axis=1)
    assert np.all(off_line[on_leg] < 1e-9) and np.all((u[on_leg] > 0.1 - 1e-9) & (u[on_leg] < 0.9))
    heading = np.arctan2(leg[:, 1], leg[:, 0])
    assert np.allclose(np.angle(np.exp(1j * (start[3] - heading)))[on_leg], 0.0, atol=1e-9)
    assert np.all(counter[~on_leg] == 0)
    assert set(counter[on_leg]) <= set(range(core.total_gates))
    assert len(set(counter[on_leg])) >= core.total_gates - 1  # every gate (one leg blocked)
    near = core.race.vehicle_radius_m + LEG_START_CLEARANCE_M
    hit = contacts(batch, np.stack([start[:3].T] * 2), radius_m=near)
    assert np.all(hit.kind == 0)
    env.close()


def test_leg_starts_fly_towards_their_gate_at_up_to_the_start_speed():
    """race.random_start_speed_m_s: a leg start's world velocity points at its gate's centre
    with a speed in [0, max] (spread over the range); starts off the legs are at rest."""
    n, top = 400, 6.0
    race = {"track": "loop4", "random_start": 0.7, "random_start_speed_m_s": top}
    env = QuadVectorEnv(n, task="race", race=race, init={"velocity_m_s": 0.0})
    env.reset(seed=2)
    core, f = env.task_core, env.task_state.task_fields
    _, vel = core.kinematics(env.task_state.x)
    vel = np.asarray(vel)
    counter, start = f["race"][0].astype(int), f["start"]
    on_leg = np.any(start != core.pool_starts[np.zeros(n, int)].T, axis=0)
    assert on_leg.sum() > 0.4 * n
    gate = core.tracks(f).gate_center_m[np.arange(n), counter % core.world.pool.num_gates].T
    ahead = gate - start[:3]
    speed = np.linalg.norm(vel, axis=0)
    along = np.einsum("in,in->n", vel, ahead)
    cos = along / np.maximum(speed * np.linalg.norm(ahead, axis=0), 1e-12)
    assert np.all(cos[on_leg & (speed > 1e-6)] > 1 - 1e-9)
    assert np.all(speed <= top + 1e-9) and speed[on_leg].max() > 0.8 * top
    assert np.all(speed[~on_leg] < 1e-9)
    assert np.allclose(vel, f["start_velocity"], atol=1e-12)
    env.close()
    with pytest.raises(ConfigError, match=r"race\.random_start_speed_m_s.*>= 0"):
        QuadVectorEnv(2, task="race", race={"random_start_speed_m_s": -1.0})


def test_hermite_legs_leave_and_enter_along_the_given_directions():
    """The curve starts at p0 heading n0, ends at p1 heading n1, and is the straight line
    (at constant speed) when both directions are the chord's."""
    from quadgym.tasks.race_tracks import hermite_legs

    rng = np.random.default_rng(0)
    p0, p1 = rng.normal(size=(5, 3)), rng.normal(size=(5, 3))
    n0, n1 = (v / np.linalg.norm(v, axis=1, keepdims=True) for v in rng.normal(size=(2, 5, 3)))
    for u, p, n in ((0.0, p0, n0), (1.0, p1, n1)):
        point, tangent = hermite_legs(p0, n0, p1, n1, np.full(5, u))
        assert np.allclose(point, p, atol=1e-12)
        unit = tangent / np.linalg.norm(tangent, axis=1, keepdims=True)
        assert np.allclose(unit, n, atol=1e-12)
    chord = (p1 - p0) / np.linalg.norm(p1 - p0, axis=1, keepdims=True)
    u = rng.uniform(size=5)
    point, tangent = hermite_legs(p0, chord, p1, chord, u)
    assert np.allclose(point, p0 + u[:, None] * (p1 - p0), atol=1e-12)
    assert np.allclose(tangent, p1 - p0, atol=1e-12)


def test_curve_leg_starts_sit_on_the_curve_and_fly_along_it():
    """race.random_start_path: curve: every leg start lies on the Hermite curve from gate
    k-1 (its normal) to gate k (its normal), heading and flying along the curve's tangent."""
    from quadgym.tasks.race_tracks import hermite_legs

    n, top = 300, 4.0
    race = {"track": "figure8", "random_start": 0.8, "random_start_speed_m_s": top}
    race["random_start_path"] = "curve"
    env = QuadVectorEnv(n, task="race", race=race, init={"velocity_m_s": 0.0})
    env.reset(seed=5)
    core, f = env.task_core, env.task_state.task_fields
    batch, counter, start = core.tracks(f), f["race"][0].astype(int), f["start"]
    home = core.pool_starts[np.zeros(n, int)].T
    on_leg = np.flatnonzero(np.any(start != home, axis=0))
    assert on_leg.size > 0.5 * n
    g, normal = batch.num_gates, batch.gate_rotation[..., :, 0]
    first = counter[on_leg] == 0
    p1, n1 = batch.gate_center_m[on_leg, counter[on_leg] % g], normal[on_leg, counter[on_leg] % g]
    p0 = batch.gate_center_m[on_leg, counter[on_leg] % g - 1]
    n0 = normal[on_leg, counter[on_leg] % g - 1]
    p0[first], n0[first] = home[:3, on_leg[first]].T, [np.cos(home[3, 0]), np.sin(home[3, 0]), 0]
    grid = np.linspace(0.1, 0.9, 8001)
    points, tangents = zip(*(hermite_legs(p0, n0, p1, n1, np.full(len(p0), u)) for u in grid))
    gap = np.linalg.norm(np.stack(points) - start[:3, on_leg].T, axis=2)  # (U, M)
    at = gap.argmin(axis=0)
    assert gap.min(axis=0).max() < 2e-3  # on the curve, to the grid's spacing
    tangent = np.stack(tangents)[at, np.arange(on_leg.size)]
    heading = np.arctan2(tangent[:, 1], tangent[:, 0])
    assert np.allclose(np.angle(np.exp(1j * (start[3, on_leg] - heading))), 0.0, atol=2e-3)
    vel = f["start_velocity"][:, on_leg].T
    speed = np.linalg.norm(vel, axis=1)
    cos = np.einsum("ij,ij->i", vel, tangent) / (speed * np.linalg.norm(tangent, axis=1))
    assert np.all(cos[speed > 1e-6] > 1 - 1e-5) and np.all(speed <= top + 1e-9)
    env.close()
    with pytest.raises(ConfigError, match=r"race\.random_start_path.*one of"):
        QuadVectorEnv(2, task="race", race={"random_start_path": "spline"})


def test_random_start_is_training_only(tmp_path):
    """Off in the periodic/final evaluations of a training run and in quadgym-evaluate of
    a config that has it (unless kept or set explicitly)."""
    from quadgym.evaluation.experiment import EvalRequest, resolve
    from quadgym.training import load_train_config

    cfg = load_train_config("race_ppo", {"env": {"race": {"random_start": 0.5}}})
    assert cfg.env.race.random_start == 0.5 and cfg.env.race.random_start_path == "curve"
    assert cfg.eval_env == dataclasses.replace(
        cfg.env,
        race=dataclasses.replace(cfg.env.race, random_start=0.0, random_start_path="line"),
    )
    path = tmp_path / "legs.yaml"
    path.write_text("task: race\nrace: {random_start: 0.5}\n")

    def flown(**req):
        plan = resolve(EvalRequest(config=str(path), controller=("lqr",), **req), warn=print)
        return plan.conditions[0][0].config.race.random_start, plan.notes

    value, notes = flown()
    assert value == 0.0 and any("race.random_start=0.5" in n for n in notes), notes
    assert flown(keep_randomization=True)[0] == 0.5
    assert flown(overrides=("race.random_start=0.25",))[0] == 0.25


def test_level3_draws_a_random_track_and_its_start_per_episode():
    cfg = {"race": {"level": 3, "random_pool": 6, "random_seed": 2}}
    env = QuadVectorEnv(8, task="race", **cfg)
    env.reset(seed=5)
    f = env.task_state.task_fields
    distinct = {tuple(np.round(f["track_gates"][:, i], 9)) for i in range(8)}
    assert len(distinct) > 1  # envs fly different tracks of the pool
    pool = env.task_core.pool
    centres = f["track_gates"].reshape(-1, 9, 8)[:, 0:3]  # (G, 3, N)
    for i in range(8):  # each env's gates are one pool track's, its start that track's
        k = [k for k in range(pool.num_envs) if np.allclose(pool.gate_center_m[k], centres[..., i])]
        assert k and np.allclose(env.task_core.pool_starts[k[0]], f["start"][:, i])
    assert np.abs(env.state[:, S.POSITION] - f["start"][:3].T).max() <= 0.1 + 1e-9
    env.close()


def test_observation_terms_are_the_geometry_helpers_in_the_body_frame():
    from quadgym.geometry import next_gates_body, range_sensor
    from quadgym.tasks.race import fibonacci_directions

    env = QuadVectorEnv(3, task="race", race={"track": "technical", "range_rays": 16})
    obs, _ = env.reset(seed=1)
    layout, x = env.observation_layout, env.state
    rot = np.stack([euler_rotation(*e) for e in x[:, S.EULER]])
    batch = env.task_core.tracks(env.task_state.task_fields)
    centre, normal = next_gates_body(batch, np.zeros(3, int), x[:, S.POSITION], rot, 2)
    gates = np.concatenate([centre, normal], axis=-1).reshape(3, -1)
    np.testing.assert_allclose(obs[:, layout.slices["gates"]], gates, atol=1e-5)
    rays = range_sensor(batch, x[:, S.POSITION], rot, fibonacci_directions(16), 5.0)
    np.testing.assert_allclose(obs[:, layout.slices["rays"]], rays, atol=1e-5)
    assert layout.names[layout.slices["rays"]][-1] == "ray15"
    # the race baselines' premise: err is the position relative to the track's start
    start = np.array(env.task_core.track.start.position_m)
    decoded = layout.decode_state(obs)[:, S.POSITION] + start
    np.testing.assert_allclose(decoded, x[:, S.POSITION], atol=1e-5)
    env.close()


def turned(track, angle, shift):
    """``track`` turned by ``angle`` about the vertical through the origin, then moved by
    ``shift`` (north, east): every gate, pole, box and the start."""
    c, s = float(np.cos(angle)), float(np.sin(angle))

    def move(p):
        x, y = c * p[0] - s * p[1] + shift[0], s * p[0] + c * p[1] + shift[1]
        return (x, y, *p[2:])

    def yawed(shape, **kw):
        return dataclasses.replace(shape, yaw_rad=shape.yaw_rad + angle, **kw)

    return dataclasses.replace(
        track,
        start=yawed(track.start, position_m=move(track.start.position_m)),
        gates=tuple(yawed(g, center_m=move(g.center_m)) for g in track.gates),
        poles=tuple(dataclasses.replace(p, position_m=move(p.position_m)) for p in track.poles),
        boxes=tuple(yawed(b, center_m=move(b.center_m)) for b in track.boxes),
    )


def test_the_body_frame_observation_is_the_same_on_a_turned_and_moved_track(tmp_path):
    """race.observation_frame=body: the same flight (same seed, same actions) on the
    technical track and on a copy turned by 1 rad and moved 3 m sees the same observation;
    the world frame's does not; the world frame's decoder refuses it in one line."""
    from quadgym.geometry import load_track, save_track

    path = tmp_path / "turned.yaml"
    save_track(turned(load_track("technical"), 1.0, (3.0, -2.0)), path)
    init = {"position_m": 0.0, "velocity_m_s": 0.0, "attitude_rad": 0.2, "yaw_rad": 0.2}
    seen = {}
    for frame in ("body", "world"):
        for track in ("technical", str(path)):
            env = QuadVectorEnv(
                4, task="race", init=init, race={"track": track, "observation_frame": frame}
            )
            obs, rows = env.reset(seed=3)[0], []
            actions = np.random.default_rng(0).uniform(-0.3, 0.3, (20, 4, 4))
            for a in actions:
                rows.append(obs)
                obs = env.step(a)[0]
            seen[frame, track] = np.stack(rows)
    layout = env.observation_layout
    body = QuadVectorEnv(1, task="race", race={"observation_frame": "body"}).observation_layout
    assert body.names[:7] == ["height", "u", "v", "w", "g_x", "g_y", "g_z"]
    assert not {"err", "vel", "attitude"} & set(body.slices)
    np.testing.assert_allclose(seen["body", "technical"], seen["body", str(path)], atol=2e-4)
    assert np.abs(seen["world", "technical"] - seen["world", str(path)]).max() > 0.5
    assert {"err", "vel", "attitude"} <= set(layout.slices)
    with pytest.raises(ValueError, match="no err/vel/attitude term"):
        body.decode_state(np.zeros(body.dim))


@pytest.mark.parametrize("level", [0, 3])
def test_min_snap_agents_see_the_world_state_in_a_body_frame_observation(level):
    """In a body-frame race the minimum-snap agent rebuilds the world state from the next
    gate's body-frame pose and gravity: equal to the true state (to float32 rounding) along
    its own flight, through gate passes, and it flies as in a world-frame race."""
    from quadgym.evaluation.baselines import make_controller_agents

    paths = {}
    for frame in ("world", "body"):
        race = {"track": "loop4", "observation_frame": frame, "level": level}
        env = QuadVectorEnv(4, task="race", race=race)
        (agent,) = make_controller_agents(["minsnap-lqr"], env.params)
        obs, _ = env.reset(seed=5)
        agent.check(env)
        agent.reset(env)
        path, gates = [], 0
        for _ in range(250):
            seen, true = agent.world_state(obs, env), env.state
            np.testing.assert_allclose(seen[:, :12], true[:, :12], atol=2e-4)
            np.testing.assert_allclose(seen[:, S.ROTORS], true[:, S.ROTORS], rtol=1e-5)
            obs = env.step(agent.act(obs, env))[0]
            path.append(env.state[:, S.POSITION])
            gates = env.task_state.task_fields["race"][COUNTER]
        assert gates.min() >= 2  # the check ran through gate passes
        paths[frame] = np.stack(path)
    np.testing.assert_allclose(paths["body"], paths["world"], atol=1e-3)


def test_a_bad_observation_frame_is_one_line_naming_the_field():
    with pytest.raises(ConfigError, match=r"race.observation_frame.*one of \('world', 'body'\)"):
        QuadVectorEnv(1, task="race", race={"observation_frame": "gate"})


def euler_rotation(phi, theta, psi):
    """Body-to-world R = Rz(psi) Ry(theta) Rx(phi) (docs/model.md), written out here."""
    cx, sx, cy, sy = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta)
    cz, sz = np.cos(psi), np.sin(psi)
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rz @ ry @ rx


def test_race_baselines_refuse_other_tasks():
    from quadgym.evaluation.baselines import make_controller_agents

    (agent,) = make_controller_agents(["minsnap-lqr"], QuadVectorEnv(1).params)
    with pytest.raises(ValueError, match="flies the race task only"):
        agent.check(QuadVectorEnv(1, task="hover"))


def test_race_baselines_fly_each_level3_env_on_the_plan_of_its_own_track():
    """Level 3: each env's reference is the min-snap plan of the pool track it drew (the
    task field track_index), from that track's start, the plans evaluated per track."""
    from quadgym.controllers.minsnap import Limits
    from quadgym.evaluation.baselines import make_controller_agents
    from quadgym.evaluation.race_baselines import cached_plan

    env = QuadVectorEnv(6, task="race", race={"level": 3, "random_pool": 2, "random_seed": 3})
    env.reset(seed=1)
    (agent,) = make_controller_agents(["minsnap-lqr"], env.params)
    agent.check(env)
    agent.reset(env)
    world, index = env.task_core.world, env.task_state.task_fields["track_index"]
    assert set(index) == {0, 1}  # both pool tracks flown
    t = np.linspace(0.0, 3.0, 6)
    ref = agent.reference(t, env.dt)
    limits = Limits(max_tilt_rad=agent.tilt_rad, vehicle_radius_m=env.cfg.race.vehicle_radius_m)
    for i in range(6):
        plan = cached_plan(world.tracks[index[i]], env.params, limits)
        alone = plan.trajectory.reference(t[i : i + 1])
        np.testing.assert_array_equal(ref["position"][i], alone["position"][0])
        np.testing.assert_array_equal(ref["yaw"][i], alone["yaw"][0])
    np.testing.assert_array_equal(agent.start, world.pool_starts[index, :3])
    first = agent.reference(np.zeros(6), env.dt)["position"]
    np.testing.assert_allclose(first, world.pool_starts[index, :3], atol=1e-9)
    env.close()


def test_min_snap_best_effort_is_the_clearest_plan_where_none_keeps_the_margin():
    """A random track on which no candidate allocation keeps the margin: plan_track names
    the best clearance; with best_effort it plans on from that candidate (what the race
    baselines fly), at least as clear as it, through every gate forwards."""
    from quadgym.controllers.minsnap import Limits, plan_track

    env = QuadVectorEnv(1, task="race", race={"level": 3, "random_pool": 2, "random_seed": 3})
    limits = Limits(max_tilt_rad=0.25, vehicle_radius_m=env.cfg.race.vehicle_radius_m)
    failed = []
    for track in env.task_core.world.tracks:
        try:
            plan_track(track, env.params, limits)
        except ValueError as exc:
            failed.append((track, str(exc)))
    assert failed  # the premise: this pool has such a track
    track, message = failed[0]
    plan = plan_track(track, env.params, limits, best_effort=True)
    best = float(message.rsplit("(best ", 1)[1].split(" m)")[0])
    assert plan.clearance_m >= best - 5e-4 and np.isfinite(plan.clearance_m)
    env.close()


# ----------------------------------------------------------------- the fast paths, checked
FAR = np.array([12.0, -6.0, -3.0])  # technical: more than 5 m from every solid
POLE0, POLE_R, VEHICLE_R = np.array([3.99, 1.61, -1.5]), 0.15, 0.4


def edge_flights(n=32):
    """Start ``(n, 3)`` and world velocity ``(n, 3)`` on technical at 25 m/s (0.5 m per
    control step): env 0 through gate 0, its plane crossed mid-step; env 1 past pole 0 with
    its axis 2 cm inside the vehicle sphere at the closest approach (mid-step), env 2 2 cm
    outside; the rest hover far from every solid (the broad phase skips them)."""
    start, vel = np.tile(FAR, (n, 1)), np.zeros((n, 3))
    start[0], vel[0] = [0.76, 0.1, -1.5], [25.0, 0.0, 0.0]  # gate 0 at x = 1 m
    for env, miss in ((1, -0.02), (2, 0.02)):
        start[env] = POLE0 + np.array([-0.25, -(POLE_R + VEHICLE_R + miss), 0.0])
        vel[env] = [25.0, 0.0, 0.0]
    return start, vel


def place(env, start, vel):
    """Every env at ``start`` moving at ``vel`` (level, yaw 0: body = world), rotors at hover."""
    env.reset(seed=0)
    s = env.task_state
    x = s.x.copy()
    x[S.POSITION], x[S.EULER], x[S.BODY_VELOCITY], x[S.BODY_RATES] = start.T, 0.0, vel.T, 0.0
    x[S.ROTORS] = env.params.omega_hover_rad_s
    env.task_state = s._replace(x=x)
    return x


def fine_path(env, x, steps=1, per_step=400):
    """Positions ``(steps per_step + 1, N, 3)`` of the same flight at 50 us RK4 steps."""
    from quadgym.dynamics import QuadrotorDynamics

    dyn = QuadrotorDynamics(env.task_core.plant, env.task_core.dt / per_step, 1, "rk4")
    cmd = np.full((4, x.shape[1]), env.params.omega_hover_cmd_rad_s)
    out = [x[S.POSITION].T]
    for _ in range(steps * per_step):
        x = dyn.step_soa(x, cmd)
        out.append(x[S.POSITION].T)
    return np.array(out)


def brute_events(path):
    """From a fine path: did it cross gate 0 (x = 1 m) inside its opening shrunk by the
    vehicle radius, and the smallest distance from pole 0's surface to the sphere."""
    before, after = path[:-1], path[1:]
    cross = (before[..., 0] < 1.0) & (after[..., 0] >= 1.0)
    inside = (np.abs(after[..., 1]) <= 0.75 - VEHICLE_R) & (np.abs(after[..., 2] + 1.5) <= 0.35)
    passed = (cross & inside).any(axis=0)
    axis = np.hypot(path[..., 0] - POLE0[0], path[..., 1] - POLE0[1]).min(axis=0)
    return passed, axis - POLE_R - VEHICLE_R


@pytest.mark.parametrize("substeps", [1, 2])
def test_a_fast_gate_pass_and_a_pole_graze_are_caught_as_at_fine_time_steps(substeps):
    """The race env at its own substeps (the broad phase culling most envs) against the
    same flights at 50 us steps checked sample by sample: the pass mid-step counts, the
    graze 2 cm inside the sphere is a pole contact, 2 cm outside is none; and the fields
    equal those of the checks without the culling grid."""
    start, vel = edge_flights()
    env = QuadVectorEnv(32, task="race", race={"track": "technical"}, physics_substeps=substeps)
    x = place(env, start, vel)
    passed, margin = brute_events(fine_path(env, x))
    assert passed[0] and not passed[1:].any()
    assert margin[1] < -0.015 and margin[2] > 0.015 and (margin[3:] > 5.0).all()
    cmd = np.full((32, 4), env.params.omega_hover_cmd_rad_s)
    _, _, term, _, info = env.step(env.rotor_command_to_action(cmd))
    stats = env.task_state.task_fields["race"]
    assert stats[0, 0] == 1 and stats[1, 0] == 0  # the pass, no contact
    assert term[1] and info["collision_kind"][1] == "pole"
    assert stats[1, 2] == 0 and not term[2] and stats[0, 3:].sum() == 0
    assert stats[2, 2] == pytest.approx(margin[2], abs=2e-3)  # the clearance of the graze
    plain = QuadVectorEnv(32, task="race", race={"track": "technical"}, physics_substeps=substeps)
    plain.task_core.world.grid = None  # every env through the per-solid checks
    place(plain, start, vel)
    plain.step(env.rotor_command_to_action(cmd))
    np.testing.assert_array_equal(plain.task_state.task_fields["race"], stats)
    env.close()
    plain.close()
