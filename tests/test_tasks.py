"""Task behaviour inside the env: episode ends, LQR hover, observation parameterizations,
waypoints, wind, domain randomization, IMU."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from fused_step import check_fused_step
from setups import CALM

from quadgym.controllers.lqr import LQRController
from quadgym.dynamics import state as S
from quadgym.envs import QuadEnv, QuadVectorEnv
from quadgym.tasks.core import quaternion_to_rotation


def run_until_done(env: QuadEnv, action, max_steps: int = 1000):
    """Step the single env with a constant action until the episode ends; returns the last
    step's (obs, reward, terminated, truncated, info) and the number of steps."""
    for k in range(1, max_steps + 1):
        out = env.step(np.asarray(action, np.float32))
        if out[2] or out[3]:
            return out, k
    raise AssertionError("episode did not end")


# --------------------------------------------------------------------------- episode ends
def test_full_thrust_climbs_out_of_bounds():
    env = QuadEnv(init=CALM)
    env.reset(seed=0)
    (obs, _, term, trunc, info), k = run_until_done(env, [1, 1, 1, 1])
    assert term and not trunc and info["reason"] == "out_of_bounds"
    assert info["is_success"] is False
    assert env.state[S.Z] < -2.0 - 4.9  # climbed (z is down) past max_distance_m = 5
    assert np.isfinite(obs).all() and k < 200


def test_zero_thrust_falls_to_the_ground():
    env = QuadEnv(init=CALM)
    env.reset(seed=0)
    (_, rew, term, _, info), k = run_until_done(env, [-1, -1, -1, -1])
    assert term and info["reason"] == "ground"
    assert env.state[S.Z] > 0.0
    # Free fall from 2 m takes >= sqrt(2 h / g) = 0.64 s (32 steps); the rotor lag adds more.
    assert 32 <= k < 100
    assert rew < -5  # the crash penalty (10) is charged once


def test_strong_roll_command_flips():
    env = QuadEnv(init=CALM)
    env.reset(seed=0)
    # rotor 4 (left) fast, rotor 2 (right) slow: a positive roll moment (docs/model.md mixer)
    (_, _, term, _, info), k = run_until_done(env, [0, -1, 0, 1])
    assert term and info["reason"] == "flipped"
    phi, theta = env.state[S.PHI], env.state[S.THETA]
    assert phi > 1.0 and math.cos(phi) * math.cos(theta) < math.cos(1.2)
    assert k < 50


def test_wrench_mode_roll_command_flips():
    env = QuadEnv(init=CALM, action_mode="wrench")
    env.reset(seed=0)
    (_, _, term, _, info), _ = run_until_done(env, [0, -1, 0, 0])
    assert term and info["reason"] == "flipped" and env.state[S.PHI] < -1.0


def test_hover_at_rest_truncates_at_the_time_limit():
    env = QuadEnv(init=CALM, episode_s=2.0)
    env.reset(seed=0)
    (_, _, term, trunc, info), k = run_until_done(env, [0, 0, 0, 0])
    assert k == 100 and trunc and not term
    assert info["reason"] == "time_limit" and info["is_success"] is True
    assert info["final_error_m"] < 1e-9


@pytest.mark.parametrize("n", [1, 3])
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_nonfinite_state_terminates_with_finite_observation(n, bad):
    env = QuadVectorEnv(n, autoreset_mode="disabled")
    env.reset(seed=0)
    x = env.task_state.x.copy()
    x[S.THETA, 0] = bad
    env.task_state = env.task_state._replace(x=x)  # an angle: sin/cos of it are not finite either
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # reported as a reason, not as NumPy/math errors
        obs, rew, term, trunc, info = env.step(np.zeros((n, 4), np.float32))
        assert term[0] and not trunc[0] and info["reason"][0] == "nonfinite"
        assert np.isfinite(obs).all() and np.isfinite(rew).all()
        assert np.isfinite(env.state).all()
        assert info["is_success"][0] == False  # noqa: E712
        if n > 1:  # the other environments are unaffected
            assert not term[1:].any() and list(info["reason"][1:]) == ["", ""]
        obs, *_ = env.step(np.zeros((n, 4), np.float32))  # and it keeps going
        assert np.isfinite(obs).all()


def test_observations_stay_finite_under_random_actions():
    env = QuadVectorEnv(64)
    env.reset(seed=0)
    actions = np.random.default_rng(0).uniform(-1, 1, (300, 64, 4)).astype(np.float32)
    reasons = set()
    for a in actions:
        obs, rew, _, _, info = env.step(a)
        assert np.isfinite(obs).all() and np.isfinite(rew).all()
        assert env.single_observation_space.contains(obs[0])
        reasons.update(info.get("reason", [""]))
    assert {"ground", "flipped"} <= reasons


# --------------------------------------------------------------------------- LQR baseline
@pytest.mark.parametrize("design", ["rigid_body", "lag_aware"])
def test_lqr_holds_hover_from_100_seeded_starts(design):
    env = QuadVectorEnv(100, autoreset_mode="disabled")
    ctrl = LQRController.from_config(env.params, design=design)
    env.reset(seed=2024)
    success = np.zeros(100, dtype=bool)
    ended = np.zeros(100, dtype=bool)
    for _ in range(env.max_steps):
        _, _, term, trunc, info = env.step(
            env.rotor_command_to_action(ctrl.act(env.state, env.target))
        )
        new = (term | trunc) & ~ended
        if new.any():
            assert not term[new].any(), f"crashed: {set(info['reason'][new & term])}"
            success[new] = info["is_success"][new]
        ended |= term | trunc
    assert ended.all()  # every episode reached the time limit
    assert success.mean() >= 0.99


# --------------------------------------------------------------------------- observations
WILD = {
    "position_m": 1.0,
    "attitude_rad": 1.1,
    "yaw_rad": 3.1,
    "velocity_m_s": 0.5,
    "body_rate_rad_s": 2.0,
}


def _obs_part(env, obs, names):
    idx = [env.observation_names.index(n) for n in names]
    return obs[:, idx].astype(np.float64)


def test_quaternion_and_rotation_matrix_observations_agree():
    quat = QuadVectorEnv(32, observation={"attitude": "quaternion"}, init=WILD)
    mat = QuadVectorEnv(32, observation={"attitude": "rotation_matrix"}, init=WILD)
    oq, _ = quat.reset(seed=5)
    om, _ = mat.reset(seed=5)
    actions = np.random.default_rng(1).uniform(-0.5, 0.5, (20, 32, 4)).astype(np.float32)
    rnames = [f"R{i}{j}" for i in range(3) for j in range(3)]
    for k in range(len(actions) + 1):
        q = _obs_part(quat, oq, ["q0", "q1", "q2", "q3"])
        np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-6)
        assert (q[:, 0] >= 0).all()
        rot = np.stack(quaternion_to_rotation(*q.T), axis=1)
        np.testing.assert_allclose(rot, _obs_part(mat, om, rnames), atol=2e-6)
        # the shared parts are identical
        np.testing.assert_array_equal(oq[:, :6], om[:, :6])
        if k < len(actions):
            oq, *_ = quat.step(actions[k])
            om, *_ = mat.step(actions[k])
    # large yaw: many q0 would be negative without the sign convention
    assert (np.abs(quat.state[:, S.PSI]) > 2.5).any()


def test_rotation_matrix_observation_is_orthonormal_body_to_world():
    env = QuadVectorEnv(16, init=WILD)
    obs, _ = env.reset(seed=3)
    R = _obs_part(env, obs, [f"R{i}{j}" for i in range(3) for j in range(3)]).reshape(-1, 3, 3)
    np.testing.assert_allclose(
        R @ R.transpose(0, 2, 1), np.broadcast_to(np.eye(3), R.shape), atol=1e-6
    )
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-6)
    # world velocity = R @ body velocity
    st = env.state
    vel = _obs_part(env, obs, ["vel_x", "vel_y", "vel_z"])
    np.testing.assert_allclose(vel, np.einsum("nij,nj->ni", R, st[:, S.BODY_VELOCITY]), atol=1e-5)


def test_euler_sin_cos_observation_is_consistent():
    env = QuadVectorEnv(32, observation={"attitude": "euler"}, init=WILD)
    obs, _ = env.reset(seed=7)
    for _ in range(10):
        obs, *_ = env.step(np.zeros((32, 4), np.float32))
    st = env.state
    for k, angle in enumerate(("phi", "theta", "psi")):
        s, c = _obs_part(env, obs, [f"sin_{angle}", f"cos_{angle}"]).T
        np.testing.assert_allclose(s * s + c * c, 1.0, atol=1e-6)
        np.testing.assert_allclose(np.arctan2(s, c), np.angle(np.exp(1j * st[:, k])), atol=1e-6)


def test_rotor_observation_equals_action_at_steady_state():
    env = QuadEnv(init=CALM, episode_s=20.0, termination={"max_distance_m": 50.0})
    env.reset(seed=0)
    a = np.array([0.2, 0.2, 0.2, 0.2], np.float32)
    for _ in range(200):  # 4 s = 22 rotor time constants
        obs, *_ = env.step(a)
    idx = [env.observation_names.index(f"rotor{i}") for i in range(1, 5)]
    np.testing.assert_allclose(obs[idx], a, atol=1e-5)


# --------------------------------------------------------------------------- waypoints
def test_waypoint_switching_bonus_and_completion():
    wps = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
    kw = {"task": "waypoint", "autoreset_mode": "disabled", "init": CALM}
    env = QuadVectorEnv(1, waypoint={"waypoints": wps, "radius_m": 0.2}, **kw)
    no_bonus = QuadVectorEnv(
        1, waypoint={"waypoints": wps, "radius_m": 0.2}, reward={"waypoint": 0.0}, **kw
    )
    home = np.array(env.cfg.target_position_m)
    wp1, wp2 = home + wps[0], home + wps[1]
    obs, _ = env.reset(seed=0)
    no_bonus.reset(seed=0)
    err = _obs_part(env, obs, ["err_x", "err_y", "err_z"])[0]
    nxt = _obs_part(env, obs, ["next_x", "next_y", "next_z"])[0]
    np.testing.assert_allclose(err, home - wp1, atol=1e-6)
    np.testing.assert_allclose(nxt, wp2 - wp1, atol=1e-6)
    zero = np.zeros((1, 4), np.float32)

    def place(e, pos):
        x = e.task_state.x.copy()
        x[S.POSITION, 0] = pos
        e.task_state = e.task_state._replace(x=x)

    # just outside the radius: no switch
    for e in (env, no_bonus):
        place(e, wp1 + np.array([0.25, 0.0, 0.0]))
    obs, rew, term, _, info = env.step(zero)
    _, rew0, *_ = no_bonus.step(zero)
    np.testing.assert_allclose(env.target[0], wp1)
    assert rew[0] == rew0[0] and not term[0]
    # inside the radius: the observed error now refers to the second waypoint
    for e in (env, no_bonus):
        place(e, wp1 + np.array([0.1, 0.0, 0.0]))
    obs, rew, term, _, info = env.step(zero)
    _, rew0, *_ = no_bonus.step(zero)
    np.testing.assert_allclose(env.target[0], wp2)
    pos = env.state[0, S.POSITION]
    err = _obs_part(env, obs, ["err_x", "err_y", "err_z"])[0]
    np.testing.assert_allclose(err, pos - wp2, atol=1e-5)
    assert rew[0] - rew0[0] == pytest.approx(env.cfg.reward.waypoint) and not term[0]
    assert info == {}
    # the last one: completed, success
    for e in (env, no_bonus):
        place(e, wp2)
    obs, rew, term, trunc, info = env.step(zero)
    _, rew0, *_ = no_bonus.step(zero)
    assert term[0] and not trunc[0]
    assert info["reason"][0] == "completed" and info["is_success"][0]
    assert rew[0] - rew0[0] == pytest.approx(env.cfg.reward.waypoint)


def test_progress_pays_the_distance_closed_on_the_target_flown_toward():
    """reward.progress adds w (d_before - d_after), both to the target of the step: on the
    step that reaches waypoint 1 that is still waypoint 1, not the next one."""
    wps = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
    kw = {"task": "waypoint", "autoreset_mode": "disabled", "init": CALM}
    kw["waypoint"] = {"waypoints": wps, "radius_m": 0.2}
    paid, plain = (QuadVectorEnv(2, reward={"progress": p}, **kw) for p in (2.5, 0.0))
    home = np.array(paid.cfg.target_position_m)
    wp1 = home + wps[0]
    starts = [wp1 + np.array([0.6, 0.0, 0.0]), wp1 + np.array([0.1, 0.0, 0.0])]  # env 1 reaches it
    for e in (paid, plain):
        e.reset(seed=3)
        x = e.task_state.x.copy()
        x[S.POSITION] = np.array(starts).T
        x[S.EULER] = 0.0  # level, yaw 0: body axes = world axes
        x[S.BODY_VELOCITY] = [[-2.0, -2.0], [0.0, 0.0], [0.0, 0.0]]  # towards waypoint 1
        e.task_state = e.task_state._replace(x=x)
    full = np.full((2, 4), 0.3, np.float32)
    _, r_paid, *_ = paid.step(full)
    _, r_plain, *_ = plain.step(full)
    before = np.linalg.norm(np.array(starts) - wp1, axis=1)
    after = np.linalg.norm(paid.state[:, S.POSITION] - wp1, axis=1)
    assert np.all(before - after > 0.01)  # it closed in on waypoint 1
    np.testing.assert_allclose(r_paid - r_plain, 2.5 * (before - after), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(paid.target[1], home + wps[1])  # env 1 moved on
    np.testing.assert_allclose(paid.target[0], wp1)


def test_random_waypoints_differ_per_env_and_stay_in_the_box():
    env = QuadVectorEnv(16, task="waypoint")
    env.reset(seed=1)
    home = np.array(env.cfg.target_position_m)
    box = np.array(env.cfg.waypoint.random_box_m)
    t = env.task_state.targets  # (K, 3, N)
    assert t.shape == (env.cfg.waypoint.num_random, 3, 16)
    assert (np.abs(t - home[None, :, None]) <= box[None, :, None]).all()
    assert len({tuple(np.round(t[0, :, i], 9)) for i in range(16)}) == 16


# --------------------------------------------------------------------------- wind
def test_wind_disturbance_nonzero_differs_per_env_and_moves_the_vehicle():
    kw = {"init": CALM, "autoreset_mode": "disabled"}
    windy = QuadVectorEnv(8, wind={"enabled": True}, **kw)
    calm = QuadVectorEnv(8, **kw)
    windy.reset(seed=0)
    calm.reset(seed=0)
    zero = np.zeros((8, 4), np.float32)
    d0 = windy.disturbance
    for _ in range(50):
        windy.step(zero)
        calm.step(zero)
    d = windy.disturbance
    assert d.shape == (8, 6)
    assert (np.linalg.norm(d[:, :3], axis=1) > 0.05).all()  # ~0.3 N/(m/s) * 3 m/s
    np.testing.assert_array_equal(d[:, 3:], 0.0)  # a force through the centre of mass
    assert len({tuple(np.round(row, 9)) for row in d[:, :3]}) == 8
    assert not np.allclose(d, d0)  # gusts change it over time
    np.testing.assert_array_equal(calm.disturbance, 0.0)
    drift = np.linalg.norm(windy.state[:, S.POSITION] - calm.state[:, S.POSITION], axis=1)
    assert (drift > 0.05).all()


def test_wind_acts_from_the_first_step_of_every_episode():
    env = QuadVectorEnv(4, wind={"enabled": True}, init=CALM)
    env.reset(seed=0)
    d_first = env.disturbance
    assert (np.linalg.norm(d_first[:, :3], axis=1) > 0.05).all()
    env.reset(seed=1)
    assert not np.allclose(env.disturbance, d_first)  # this episode's wind, not the last one's


# --------------------------------------------------------------------------- randomization
def test_domain_randomization_per_env_within_fractions_and_per_episode():
    frac = {"mass": 0.2, "inertia": 0.1, "k_f": 0.05, "k_m": 0.05, "tau_motor": 0.3}
    env = QuadVectorEnv(32, randomization=frac)
    env.reset(seed=0)
    p = env.params
    groups = {
        "mass_kg": "mass",
        "ixx_kg_m2": "inertia",
        "izz_kg_m2": "inertia",
        "k_f_N_s2": "k_f",
        "k_m_Nm_s2": "k_m",
        "tau_motor_s": "tau_motor",
    }
    first = {}
    for field, group in groups.items():
        values = env.task_state.randomized[field]
        nominal = getattr(p, field)
        assert values.shape == (32,)
        assert (np.abs(values / nominal - 1) <= frac[group] + 1e-12).all()
        assert np.unique(values).size == 32
        assert np.std(values / nominal) > frac[group] / 4  # spread over the range
        first[field] = values.copy()
    s = env.task_state
    np.testing.assert_allclose(s.coeffs.inv_m, 1.0 / s.randomized["mass_kg"])
    env.reset(seed=1)
    for field in groups:
        assert not np.allclose(env.task_state.randomized[field], first[field])
    # it changes the dynamics: the same hover command no longer holds everyone still
    env.reset(seed=0)
    env.task_state = env.task_state._replace(x=np.repeat(env.task_state.x[:, :1], 32, axis=1))
    for _ in range(25):
        env.step(np.zeros((32, 4), np.float32))
    assert np.ptp(env.state[:, S.Z]) > 0.05


# --------------------------------------------------------------------------- IMU
def test_imu_attitude_is_a_close_estimate_and_accelerometer_reads_gravity():
    n = 16
    env = QuadVectorEnv(
        n, observation={"imu": True, "attitude": "euler"}, autoreset_mode="disabled"
    )
    ctrl = LQRController.from_config(env.params, design="lag_aware")
    env.reset(seed=0)
    errors = []
    for k in range(250):  # 5 s under LQR: converges near hover
        obs, _, term, _, _ = env.step(env.rotor_command_to_action(ctrl.act(env.state, env.target)))
        assert not term.any()
        if k >= 150:
            s = _obs_part(env, obs, ["sin_phi", "sin_theta"])
            c = _obs_part(env, obs, ["cos_phi", "cos_theta"])
            errors.append(np.arctan2(s, c) - env.state[:, :2])
    err = np.abs(np.array(errors))
    assert err.max() < np.deg2rad(3.0)  # within a few degrees ...
    assert err.mean() > 1e-4  # ... but an estimate, not the truth
    rates = _obs_part(env, obs, ["p", "q", "r"])
    assert not np.array_equal(rates, env.state[:, S.BODY_RATES])  # noisy gyro
    np.testing.assert_allclose(rates, env.state[:, S.BODY_RATES], atol=0.06)
    acc = _obs_part(env, obs, ["acc_x", "acc_y", "acc_z"])
    g = env.params.gravity_m_s2
    np.testing.assert_allclose(acc, np.broadcast_to([0.0, 0.0, g], acc.shape), atol=0.25)


def test_imu_accelerometer_at_exact_hover_reads_plus_g():
    env = QuadVectorEnv(64, observation={"imu": True}, init=CALM)
    obs, _ = env.reset(seed=0)
    for _ in range(20):
        obs, *_ = env.step(np.zeros((64, 4), np.float32))
    acc = _obs_part(env, obs, ["acc_x", "acc_y", "acc_z"])
    noise = env.cfg.observation.accel_noise_std_m_s2
    np.testing.assert_allclose(
        acc.mean(axis=0), [0.0, 0.0, env.params.gravity_m_s2], atol=4 * noise / 8
    )
    assert 0.5 * noise < acc[:, 0].std() < 2 * noise


# --------------------------------------------------------------------------- observation layout
@pytest.mark.parametrize("attitude", ["rotation_matrix", "quaternion", "euler"])
@pytest.mark.parametrize("task", ["hover", "waypoint"])
def test_decode_state_round_trips_the_true_state_relative_to_the_target(attitude, task):
    env = QuadVectorEnv(
        32, task=task, observation={"attitude": attitude}, init=WILD, autoreset_mode="disabled"
    )
    layout = env.observation_layout
    obs, _ = env.reset(seed=4)
    actions = np.random.default_rng(2).uniform(-0.3, 0.3, (15, 32, 4)).astype(np.float32)
    for k in range(len(actions) + 1):
        want = env.state
        want[:, S.POSITION] -= env.target
        want[:, S.PSI] = np.angle(np.exp(1j * want[:, S.PSI]))  # decoded psi is in [-pi, pi]
        got = layout.decode_state(obs)
        assert got.shape == (32, 16) and got.dtype == np.float64
        np.testing.assert_allclose(got, want, rtol=1e-5, atol=1e-5)
        np.testing.assert_array_equal(layout.decode_state(obs[0]), got[0])
        if k < len(actions):
            obs, *_ = env.step(actions[k])
    assert np.abs(env.state[:, S.PHI]).max() > 0.5  # the attitude is far from level


def test_decode_state_in_imu_mode_reports_the_estimate_and_the_gyro():
    env = QuadVectorEnv(8, observation={"imu": True, "attitude": "quaternion"})
    obs, _ = env.reset(seed=0)
    for _ in range(10):
        obs, *_ = env.step(np.zeros((8, 4), np.float32))
    got = env.observation_layout.decode_state(obs)
    sl = env.observation_layout.slices
    np.testing.assert_allclose(got[:, S.BODY_RATES], obs[:, sl["rates"]], rtol=1e-6)
    est = env.task_state.attitude_est.T
    np.testing.assert_allclose(got[:, S.EULER], est, atol=1e-5)
    assert not np.allclose(got[:, S.EULER], env.state[:, S.EULER], atol=1e-6)
    with pytest.raises(ValueError, match="entries"):
        env.observation_layout.decode_state(obs[:, :-1])


def test_observation_bounds_and_slices_come_from_the_layout_terms():
    env = QuadVectorEnv(2, task="waypoint", observation={"imu": True})
    layout = env.observation_layout
    assert env.unwrapped.observation_layout is layout  # QuadEnv passes it through as well
    assert QuadEnv().observation_layout.names == QuadEnv().observation_names
    assert list(layout.slices) == [t.name for t in layout.terms]
    assert env.observation_names == [n for t in layout.terms for n in t.names]
    np.testing.assert_array_equal(env.single_observation_space.high, layout.high)
    np.testing.assert_array_equal(env.single_observation_space.low, -layout.high)
    far = 2 * env.cfg.termination.max_distance_m + 10
    p = env.params
    rotor = max(1.0, p.omega_hover_cmd_rad_s / (p.omega_cmd_max_rad_s - p.omega_hover_cmd_rad_s))
    want = {
        "err": far,
        "vel": 100,
        "attitude": 1,
        "rates": 100,
        "rotors": rotor,
        "acc": 100,
        "prev_action": 1,
        "next_target": far,
    }
    for name, sl in layout.slices.items():
        np.testing.assert_allclose(layout.high[sl], want[name], rtol=1e-7)
    # the body rate "q" is a rate (100), not a quaternion entry (1)
    assert layout.high[layout.index("q")] == 100


# --------------------------------------------------------------------------- task core
def test_reward_config_defaults_are_the_shipped_hover_weights():
    from quadgym.config import CONFIG_DIR, load_yaml, to_dict
    from quadgym.tasks.config import RewardConfig

    assert to_dict(RewardConfig()) == load_yaml(CONFIG_DIR / "task" / "hover.yaml")["reward"]


def test_fused_step_equals_the_pure_functions():
    noisy = {
        "wind": {"enabled": True},
        "observation": {"imu": True},
        "randomization": {"mass": 0.1},
        "waypoint": {"radius_m": 1.5, "waypoints": [[0.2, 0, 0], [2, 2, 0]]},
    }
    env = QuadVectorEnv(1, task="waypoint", **noisy)
    env.reset(seed=3)
    core, state = env.task_core, env.task_state
    a = np.array([[0.3], [-0.2], [0.1], [0.4]])
    fields = ("x", "targets", "target_index", "steps", "gust", "disturbance", "attitude_est")
    fused, nxt = check_fused_step(core, state, a, fields)
    assert not core.info(nxt)["_reason"].any()  # still flying: no env ended
    at_limit = nxt._replace(steps=np.full(1, core.max_steps))
    assert list(core.info(at_limit)["reason"]) == ["time_limit"]
    assert fused.state.target_index[0] == 1  # a waypoint was reached in that step
    assert state.target_index[0] == 0  # and the input state was not modified


def test_a_new_task_is_one_class_and_one_registration():
    from quadgym.tasks import TASKS, register
    from quadgym.tasks.hover import HoverTask

    class HighHover(HoverTask):
        """Hover 1 m above the configured point."""

        name = "high_hover"

        def sample_targets(self, rng, n):
            return super().sample_targets(rng, n) + np.array([0.0, 0.0, -1.0])[None, :, None]

    register(HighHover)
    try:
        env = QuadVectorEnv(2, task="high_hover", config={"task": "high_hover"}, init=CALM)
        env.reset(seed=0)
        np.testing.assert_allclose(env.target[:, 2], env.cfg.target_position_m[2] - 1.0)
        _, _, term, _, _ = env.step(np.zeros((2, 4), np.float32))
        assert not term.any()
    finally:
        del TASKS["high_hover"]

    class Other(HoverTask):
        name = "hover"

    with pytest.raises(ValueError, match="already registered"):
        register(Other)
