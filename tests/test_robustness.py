"""Robustness features: baselines with integral action in the registry, plant errors,
latency, observation noise, the error integral, Dryden wind in the task, evaluation grids."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from fused_step import array_kernel_only, task_dynamics
from setups import CALM

from quadgym.config import ConfigError
from quadgym.disturbances import dryden
from quadgym.dynamics import QuadrotorParams
from quadgym.dynamics.model import Coefficients, rotor_wrench
from quadgym.envs import QuadVectorEnv
from quadgym.evaluation import EvalRequest, resolve
from quadgym.evaluation.baselines import make_controller_agents
from quadgym.evaluation.rollout import compare
from quadgym.tasks.config import load_task_config

ALL_RANDOM = {
    "mass": 0.3,
    "inertia": 0.2,
    "tau_motor": 0.5,
    "motor_gain": 0.05,
    "drag": 0.3,
    "motor_asymmetry": 0.05,
    "com_offset_m": 0.01,
    "action_latency_steps": 2,
    "observation_latency_steps": 2,
    "wind_speed_m_s": 1.0,
}


# ------------------------------------------------------------------ baselines
def _run(names, episodes=100, plant=None, **overrides):
    cfg = load_task_config(**overrides)
    agents = make_controller_agents(names, QuadrotorParams.default(), dt=cfg.dt)
    return dict(zip(names, compare(agents, cfg, episodes, seed=0, plant=plant)))


def test_every_baseline_holds_nominal_hover_through_the_observation():
    trajs = _run(["lqr-rigid", "lqr-lag", "lqi", "pid"])
    for name, tr in trajs.items():
        assert tr.success.mean() >= 0.99, name


def test_integral_action_removes_the_mass_offset_the_lqr_keeps():
    plant = dataclasses.replace(QuadrotorParams.default(), mass_kg=1.3 * 2.677)
    trajs = _run(["lqr-lag", "lqr-rigid", "lqi", "pid"], episodes=20, plant=plant, episode_s=15)
    for name in ("lqi", "pid"):
        assert trajs[name].final_error_m.max() < 0.02, name
        assert trajs[name].success.all(), name
    for name in ("lqr-lag", "lqr-rigid"):
        assert np.median(trajs[name].final_error_m) > 0.5, name


def test_a_controller_built_for_another_period_is_refused():
    env = QuadVectorEnv(2, control_hz=100.0)
    (agent,) = make_controller_agents(["lqi"], env.params)  # dt 0.02 s
    with pytest.raises(ValueError, match=r"built for dt = 0\.02 s but the env steps 0\.01 s"):
        agent.check(env)


# ------------------------------------------------------------------ plant errors
def test_asymmetric_mixer_reduces_to_the_symmetric_one_and_adds_the_com_torque():
    p = QuadrotorParams.default()
    sym = Coefficients.from_params(p)
    omega = np.array([700.0, 710.0, 690.0, 705.0])
    base = np.array(rotor_wrench(*omega, sym))
    same = Coefficients.from_params(p, rotor_k_f=[p.k_f_N_s2] * 4)
    np.testing.assert_allclose(rotor_wrench(*omega, same), base, rtol=1e-12)
    a, cx, cy = 0.05, 0.01, -0.02
    c = Coefficients.from_params(
        p, rotor_k_f=p.k_f_N_s2 * (1 + a * np.array([-1, -1, 1, 1])), com_xy_m=[cx, cy]
    )
    f = p.k_f_N_s2 * (1 + a * np.array([-1, -1, 1, 1])) * omega**2
    f_t, tx, ty, tz, _ = rotor_wrench(*omega, c)
    assert f_t == pytest.approx(f.sum(), rel=1e-12)
    assert tx == pytest.approx(p.arm_length_m * (f[3] - f[1]) + cy * f.sum(), rel=1e-12)
    assert ty == pytest.approx(p.arm_length_m * (f[0] - f[2]) - cx * f.sum(), rel=1e-12)
    assert tz == pytest.approx(base[3], rel=1e-12)  # drag torque coefficients unchanged


def test_fixed_motor_asymmetry_tilts_a_vehicle_held_at_hover_commands():
    env = QuadVectorEnv(
        1,
        asymmetry={"motor": 0.05},
        init={
            k: 0.0
            for k in ("position_m", "attitude_rad", "yaw_rad", "velocity_m_s", "body_rate_rad_s")
        },
    )
    env.reset(seed=0)
    for _ in range(10):
        env.step(np.zeros((1, 4)))
    p, q = env.state[0, 3:5]
    # rotors 1, 2 weak, 3, 4 strong: tau_x = arm (f4 - f2) > 0, tau_y = arm (f1 - f3) < 0
    assert p > 0.05 and q < -0.05


def test_randomization_draws_are_per_env_reproducible_and_in_range():
    def draw(seed):
        env = QuadVectorEnv(256, randomization=ALL_RANDOM, wind={"enabled": True})
        env.reset(seed=seed)
        s = env.task_state
        return s.randomized, s.action_delay, s.obs_delay, np.hypot(*s.air_mean[:2])

    r0, a0, o0, w0 = draw(0)
    r0b, a0b, o0b, w0b = draw(0)
    r1, *_ = draw(1)
    p = QuadrotorParams.default()
    for name, values in r0.items():
        np.testing.assert_array_equal(values, r0b[name])
        assert np.unique(values).size == 256, name  # one draw per env
        assert not np.array_equal(values, r1[name]), name
    np.testing.assert_array_equal(a0, a0b)
    np.testing.assert_array_equal(o0, o0b)
    np.testing.assert_array_equal(w0, w0b)
    assert set(a0) == {0, 1, 2} and set(o0) == {0, 1, 2}
    assert np.all(np.abs(r0["mass_kg"] / p.mass_kg - 1) <= 0.3)
    assert np.all(np.abs(r0["tau_motor_s"] / p.tau_motor_s - 1) <= 0.5)
    assert np.all(np.abs(r0["rotor_k_f_scale_3"] - 1) <= 0.05)
    assert np.all(np.abs(r0["com_y_m"]) <= 0.01)
    assert np.all((w0 >= 2.0) & (w0 <= 4.0))  # mean 3 +/- 1 m/s


def test_a_factor_range_draws_one_sided_factors_and_evaluation_switches_it_off(tmp_path):
    env = QuadVectorEnv(4096, randomization={"tau_motor": [0.4, 2.4], "mass": 0.2})
    env.reset(seed=3)
    p = QuadrotorParams.default()
    tau = env.task_state.randomized["tau_motor_s"] / p.tau_motor_s
    mass = env.task_state.randomized["mass_kg"] / p.mass_kg
    assert tau.min() >= 0.4 and tau.max() <= 2.4
    assert tau.min() < 0.45 and tau.max() > 2.35 and abs(tau.mean() - 1.4) < 0.03  # U(0.4, 2.4)
    assert mass.min() >= 0.8 and mass.max() <= 1.2  # the fraction form, unchanged
    path = tmp_path / "task.yaml"
    path.write_text("task: hover\nrandomization: {tau_motor: [0.4, 2.4]}\n")
    plan = resolve(EvalRequest(config=str(path), controller=["lqi"], out=str(tmp_path / "o")))
    assert plan.conditions[0][0].config.randomization.tau_motor == 0.0
    with pytest.raises(
        ConfigError,
        match=r"randomization.tau_motor must be a fraction in \[0, "
        r"1\) or a factor range \[low, high\] with 0 < low <= high, got \[2.0",
    ):
        load_task_config(randomization={"tau_motor": [2.0, 1.0]})
    with pytest.raises(
        ConfigError,
        match=r"randomization.mass: \[1.0\] fits none of: expected a"
        r" number, got \[1.0\]; expected 2 values, got 1",
    ):
        load_task_config(randomization={"mass": [1.0]})


@pytest.mark.parametrize(
    ("task", "extra"),
    [("hover", {}), ("track", {}), ("hover", {"action_mode": "ctbr", "physics_substeps": 2})],
)
def test_float_physics_equals_the_array_kernel_with_every_feature_on(task, extra, monkeypatch):
    # the robustness features compose with the tracking task and the ctbr inner loop
    kw = dict(
        task=task,
        **extra,
        randomization=ALL_RANDOM,
        wind={
            "enabled": True,
            "model": "dryden",
            "mean_speed_m_s": 4.0,
            "moment_per_rate_Nm_s_rad": 0.01,
        },
        observation={
            "noise_std": {"err": 0.01, "rates": 0.02, "acc": 0.05},
            "error_integral": True,
            "error_integral_radius_m": 1.0,
            "history_steps": 2,
            "accelerometer": True,
        },
        asymmetry={"motor": 0.02, "com_x_m": 0.005},
    )
    fast, slow = QuadVectorEnv(1, **kw), QuadVectorEnv(1, **kw)
    array_kernel_only(monkeypatch, *task_dynamics(slow.task_core))
    fast.reset(seed=4)
    slow.reset(seed=4)
    actions = np.random.default_rng(1).uniform(-0.4, 0.4, (40, 1, 4))
    for a in actions:  # the N = 1 physics runs on Python floats in one env only
        got, want = fast.step(a), slow.step(a)
        for g, w in zip(got[:4], want[:4]):
            np.testing.assert_array_equal(g, w)
    np.testing.assert_array_equal(fast.task_state.x, slow.task_state.x)


# ------------------------------------------------------------------ latency
@pytest.mark.parametrize("n", [1, 3])
@pytest.mark.parametrize("k", [1, 2])
def test_action_latency_applies_the_action_of_exactly_k_steps_ago(n, k):
    actions = np.random.default_rng(2).uniform(-0.5, 0.5, (25, n, 4)).astype(np.float32)
    late = QuadVectorEnv(n, latency={"action_steps": k})
    ref = QuadVectorEnv(n)
    late.reset(seed=5)
    ref.reset(seed=5)
    shifted = np.concatenate([np.zeros((k, n, 4), np.float32), actions[:-k]])  # a = 0 hovers
    for a, b in zip(actions, shifted):
        late.step(a)
        ref.step(b)
        np.testing.assert_array_equal(late.state, ref.state)


def test_randomized_action_latency_delays_each_env_by_its_own_draw():
    n = 12
    late = QuadVectorEnv(n, randomization={"action_latency_steps": 2})
    late.reset(seed=3)
    delay = late.task_state.action_delay
    assert set(delay) == {0, 1, 2}
    actions = np.random.default_rng(2).uniform(-0.5, 0.5, (15, n, 4))
    ref = QuadVectorEnv(n)
    ref.reset(seed=3)
    for t in range(len(actions)):
        b = np.zeros((n, 4))
        for i, d in enumerate(delay):
            b[i] = actions[t - d, i] if t >= d else 0.0
        late.step(actions[t])
        ref.step(b)
    np.testing.assert_array_equal(late.state, ref.state)


def test_observation_latency_shows_the_observation_of_k_steps_ago():
    n, k = 4, 2
    late = QuadVectorEnv(n, latency={"observation_steps": k})
    ref = QuadVectorEnv(n)
    obs_late = [late.reset(seed=8)[0]]
    obs_ref = [ref.reset(seed=8)[0]]
    actions = np.random.default_rng(3).uniform(-0.3, 0.3, (12, n, 4))
    for a in actions:
        obs_late.append(late.step(a)[0])
        obs_ref.append(ref.step(a)[0])
        np.testing.assert_array_equal(late.state, ref.state)
    for t in range(len(obs_late)):
        np.testing.assert_array_equal(obs_late[t], obs_ref[max(0, t - k)])


# ------------------------------------------------------------------ observation
def test_observation_noise_has_the_configured_std_on_its_term_only():
    n = 4000
    noisy = QuadVectorEnv(n, observation={"noise_std": {"err": 0.05}})
    clean = QuadVectorEnv(n)
    noisy.reset(seed=1)
    clean.reset(seed=1)
    a = np.zeros((n, 4))
    for _ in range(3):
        diff = noisy.step(a)[0] - clean.step(a)[0]
    err = noisy.observation_layout.slices["err"]
    assert np.std(diff[:, err]) == pytest.approx(0.05, rel=0.03)
    rest = np.ones(diff.shape[1], bool)
    rest[err] = False
    assert np.all(diff[:, rest] == 0)


def test_error_integral_is_the_clipped_sum_of_the_error_and_restarts_at_reset():
    env = QuadVectorEnv(5, observation={"error_integral": True, "error_integral_limit_m_s": 0.05})
    obs, _ = env.reset(seed=2)
    sl = env.observation_layout.slices
    assert np.all(obs[:, sl["err_integral"]] == 0)
    total = np.zeros((5, 3))
    for _ in range(6):
        obs, *_ = env.step(np.zeros((5, 4)))
        total = np.clip(total + env.dt * (env.state[:, 9:12] - env.target), -0.05, 0.05)
    np.testing.assert_allclose(obs[:, sl["err_integral"]], total, atol=1e-6)
    assert np.any(np.abs(total) == 0.05)  # the clip was reached
    obs, _ = env.reset(seed=3)
    assert np.all(obs[:, sl["err_integral"]] == 0)


def test_conditional_error_integral_sums_only_inside_the_radius():
    env = QuadVectorEnv(64, observation={"error_integral": True, "error_integral_radius_m": 0.8})
    obs, _ = env.reset(seed=5)
    sl = env.observation_layout.slices
    total = np.zeros((64, 3))
    for _ in range(10):
        obs, *_ = env.step(np.zeros((64, 4)))
        err = env.state[:, 9:12] - env.target
        inside = np.linalg.norm(err, axis=1) < 0.8
        total = total + env.dt * err * inside[:, None]
    np.testing.assert_allclose(obs[:, sl["err_integral"]], total, atol=1e-6)
    assert np.any(np.all(total == 0, axis=1)) and np.any(np.all(total != 0, axis=1))


def test_accelerometer_term_reads_the_wind_force_and_the_thrust_per_mass():
    # Level, at rest, rotors at hover speed, a steady 3 m/s wind: the reading is minus the
    # non-gravitational force per mass, body frame: -k v_air / m in x, y and +g in z.
    env = QuadVectorEnv(
        3,
        init=CALM,
        observation={"accelerometer": True},
        wind={"enabled": True, "mean_speed_m_s": 3.0, "gust_std_m_s": 0.0},
        randomization={"mass": 0.3},
    )
    obs, _ = env.reset(seed=2)
    s, p = env.task_state, QuadrotorParams.default()
    mass = s.randomized["mass_kg"]
    acc = obs[:, env.observation_layout.slices["acc"]]
    np.testing.assert_allclose(acc[:, :2], (-0.3 * s.air_mean[:2] / mass).T, rtol=1e-5)
    np.testing.assert_allclose(acc[:, 2], p.mass_kg * p.gravity_m_s2 / mass, rtol=1e-5)
    assert env.observation_layout.names[-3:] == ["acc_x", "acc_y", "acc_z"]


def test_default_hover_observation_layout_is_unchanged():
    env = QuadVectorEnv(3)
    assert [t.name for t in env.observation_layout.terms] == [
        "err",
        "vel",
        "attitude",
        "rates",
        "rotors",
        "prev_action",
    ]
    env.reset(seed=0)
    s = env.task_state
    assert (s.turbulence, s.action_queue, s.obs_queue, s.err_integral) == (None,) * 4


# ------------------------------------------------------------------ Dryden
def test_dryden_wind_in_the_env_has_the_configured_gust_std():
    n, speed = 6000, 4.0
    env = QuadVectorEnv(
        n, wind={"enabled": True, "model": "dryden", "mean_speed_m_s": speed, "altitude_m": 2.0}
    )
    env.reset(seed=0)
    for _ in range(25):
        env.step(np.zeros((n, 4)))
    s = env.task_state
    heading = np.arctan2(s.air_mean[1], s.air_mean[0])
    c, sn = np.cos(heading), np.sin(heading)
    u = c * s.gust[0] + sn * s.gust[1]  # along the mean wind
    v = -sn * s.gust[0] + c * s.gust[1]
    params = dryden.DrydenParams.from_wind(speed, 2.0)
    for comp, sigma in (
        (u, params.sigma_u_m_s),
        (v, params.sigma_v_m_s),
        (s.gust[2], params.sigma_w_m_s),
    ):
        assert np.std(comp) == pytest.approx(sigma, rel=0.05)
    np.testing.assert_allclose(np.hypot(*s.air_mean[:2]), speed)


# ------------------------------------------------------------------ configs and grids
@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"latency": {"action_steps": 11}}, "latency.action_steps must be an integer in"),
        ({"randomization": {"action_latency_steps": -1}}, "randomization.action_latency_steps"),
        ({"asymmetry": {"motor": 1.5}}, r"asymmetry.motor must be in \[0, 1\)"),
        ({"wind": {"model": "karman"}}, "wind.model"),
        ({"wind": {"altitude_m": 500.0}}, "wind.altitude_m must be in"),
        ({"observation": {"noise_std": {"err": -1.0}}}, "observation.noise_std.err"),
    ],
)
def test_bad_robustness_config_names_the_field(overrides, message):
    with pytest.raises(ConfigError, match=message):
        load_task_config(**overrides)


def test_unknown_noise_term_is_refused_with_the_allowed_terms():
    with pytest.raises(ConfigError, match=r"unknown term 'gps'; allowed: \['err', 'vel'"):
        QuadVectorEnv(1, observation={"noise_std": {"gps": 0.1}})


def test_evaluation_switches_every_new_randomization_off_and_presets_resolve(tmp_path):
    path = tmp_path / "task.yaml"
    path.write_text(
        "task: hover\nrandomization: {"
        + ", ".join(f"{k}: {v}" for k, v in ALL_RANDOM.items())
        + "}\n"
    )
    plan = resolve(
        EvalRequest(
            config=str(path), controller=["lqi"], preset="robustness", out=str(tmp_path / "out")
        )
    )
    names = [g.name for g in plan.grids]
    assert names == ["mass_x_wind", "tau_motor_x_latency", "motor_asymmetry_x_mass"]
    for conds in plan.conditions:
        for cond in conds:
            assert not any(dataclasses.asdict(cond.config.randomization).values())
    lat = plan.conditions[1]
    assert [c.config.latency.action_steps for c in lat] == [0, 1, 2] * 3
    asym = plan.conditions[2]
    assert sorted({c.config.asymmetry.motor for c in asym}) == [0, 0.05, 0.1]


@pytest.mark.parametrize("n", [1, 3])
def test_history_term_holds_the_rotors_and_actions_of_the_previous_steps(n):
    env = QuadVectorEnv(n, observation={"history_steps": 2})
    obs = [env.reset(seed=0)[0]]
    for a in np.random.default_rng(0).uniform(-0.3, 0.3, (5, n, 4)):
        obs.append(env.step(a)[0])
    sl = env.observation_layout.slices
    now = obs[-1][:, sl["history"]]
    for k in (1, 2):  # entry k: the rotor term and previous action k steps ago
        block = now[:, 8 * (k - 1) : 8 * k]
        np.testing.assert_array_equal(block[:, :4], obs[-1 - k][:, sl["rotors"]])
        np.testing.assert_array_equal(block[:, 4:], obs[-1 - k][:, sl["prev_action"]])


def test_packaged_robust_config_builds_its_training_env():
    from quadgym.training import load_train_config

    cfg = load_train_config("hover_robust_ppo")
    env = QuadVectorEnv(16, config=cfg.env)
    obs, _ = env.reset(seed=0)
    names = env.observation_layout.names
    assert names[-3:] == ["acc_x", "acc_y", "acc_z"] and "int_x" in names and "h3_a4" in names
    assert cfg.env.randomization.tau_motor == (0.4, 3.0)
    p = QuadrotorParams.default()
    tau = env.task_state.randomized["tau_motor_s"] / p.tau_motor_s
    assert np.all((tau >= 0.4) & (tau <= 3.0)) and set(env.task_state.action_delay) <= {0, 1, 2, 3}
    for _ in range(5):
        obs, *_ = env.step(np.zeros((16, 4)))
    assert obs.shape == (16, len(names)) and np.all(np.isfinite(obs))
