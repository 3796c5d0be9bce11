"""The ctbr action mode: collective thrust + body rates through the physics-rate loop."""

from __future__ import annotations

import json
import warnings

import gymnasium as gym
import numpy as np
import pytest
from setups import CALM

from quadgym.config import ConfigError
from quadgym.dynamics import QuadrotorDynamics
from quadgym.dynamics import state as S
from quadgym.dynamics.rate_control import rate_control
from quadgym.envs import QuadVectorEnv
from quadgym.tasks import actions as action_modes
from quadgym.tasks.config import load_task_config
from quadgym.tasks.core import physics_step
from quadgym.tasks.state import scatter

CTBR = {"action_mode": "ctbr", "physics_substeps": 4}


def test_zero_action_holds_hover_exactly_from_rest():
    env = QuadVectorEnv(2, init=CALM, **CTBR)
    env.reset(seed=0)
    start = env.state.copy()
    p = env.params
    np.testing.assert_allclose(
        env.action_to_rotor_command(np.zeros((4, 2))), p.omega_hover_cmd_rad_s, rtol=1e-12
    )
    for _ in range(100):
        _, _, term, trunc, _ = env.step(np.zeros((2, 4), np.float32))
        assert not (term.any() or trunc.any())
    np.testing.assert_allclose(env.state, start, atol=1e-9)  # position, attitude, rotors
    assert np.abs(env.task_state.rate_integral).max() < 1e-12


def test_body_rate_commands_are_flown_on_every_axis():
    far = {"target_position_m": (0.0, 0.0, -100.0), "termination": {"max_distance_m": 1e3}}
    env = QuadVectorEnv(3, init=CALM, **CTBR, **far)  # tilting drifts: room to fly
    env.reset(seed=0)
    a = np.zeros((3, 4), np.float32)
    a[0, 1], a[1, 2], a[2, 3] = 0.06, -0.06, 0.5  # env k: axis k (roll, pitch, yaw rate)
    want = np.array([0.06 * 3.0, -0.06 * 3.0, 0.5 * 1.5])
    for _ in range(150):  # 3 s, as tests/test_rate_control.py (the slow PI tail has decayed)
        _, _, term, _, _ = env.step(a)
        assert not term.any()
    rates = env.state[:, S.BODY_RATES]
    np.testing.assert_allclose(np.diag(rates), want, rtol=0.08)  # as test_rate_control.py
    assert np.abs(rates - np.diag(np.diag(rates))).max() < 0.05  # the other axes stay near 0


def test_the_rate_loop_runs_before_every_physics_substep():
    """One env step = rate_control + a dt/4 physics step, four times by hand (bit for bit)."""
    env = QuadVectorEnv(2, init=CALM, **CTBR)
    env.reset(seed=1)
    a = np.array([[0.2, 0.3, -0.1, 0.4], [-0.1, -0.2, 0.25, -0.3]], np.float32)
    x, integral = env.task_state.x.copy(), env.task_state.rate_integral.copy()
    start = x.copy()
    env.step(a)
    p, cfg = env.params, env.cfg
    inner = QuadrotorDynamics(p, cfg.dt / 4, 1, cfg.integrator)
    aa = a.T.astype(np.float64)
    thrust = p.hover_thrust_N + p.hover_thrust_N * aa[0]
    rates_cmd = aa[1:] * np.array(cfg.rate_control.max_rate_rad_s)[:, None]
    cmds = []
    for _ in range(4):
        cmd, integral = rate_control(
            thrust, rates_cmd, x[S.BODY_RATES], integral, cfg.dt / 4, cfg.rate_control, p
        )
        x = inner.step_soa(x, cmd)
        cmds.append(cmd)
    np.testing.assert_array_equal(env.task_state.x, x)
    np.testing.assert_array_equal(env.task_state.rate_integral, integral)
    # the first command held for the whole step flies elsewhere
    held = QuadrotorDynamics(p, cfg.dt, 4, cfg.integrator).step_soa(start, cmds[0])
    assert np.abs(held - x).max() > 1e-6


def test_saturation_keeps_rotor_commands_within_limits_and_the_integral_bounded(monkeypatch):
    env = QuadVectorEnv(4, init=CALM, **CTBR)
    env.reset(seed=0)
    core, state = env.task_core, env.task_state
    cmds = []

    def spy(dynamics, x, cmd, d, coeffs):
        cmds.append(cmd)
        return physics_step(dynamics, x, cmd, d, coeffs)

    monkeypatch.setattr(action_modes, "physics_step", spy)

    a = np.array(
        [
            [1.0, -1.0, 0.0, 1.0],
            [1.0, 1.0, 1.0, 1.0],
            [-1.0, 1.0, -1.0, -1.0],
            [0.5, 0.0, 0.0, -1.0],
        ]
    ).T
    for _ in range(10):
        state = core._advance(state, a, None)[0]
    cmds = np.array(cmds)
    p, g = env.params, env.cfg.rate_control
    assert len(cmds) == 40  # one command per substep
    assert cmds.min() >= p.omega_cmd_min_rad_s - 1e-9
    assert cmds.max() <= p.omega_max_rad_s / p.motor_gain + 1e-9
    assert np.abs(state.rate_integral).max() <= g.integral_limit_rad + 1e-12
    assert np.isfinite(state.x).all()


def test_pure_functions_equal_the_fused_step():
    env = QuadVectorEnv(1, **CTBR, wind={"enabled": True}, randomization={"mass": 0.1})
    env.reset(seed=3)
    core, state = env.task_core, env.task_state
    state = state._replace(rate_integral=np.array([[0.1], [-0.05], [0.02]]))
    a = np.array([[0.3], [-0.2], [0.1], [0.4]])
    fused = core.step(state, a, np.random.default_rng(7))
    nxt = core.transition(state, a, np.random.default_rng(7))
    for name in ("x", "rate_integral", "disturbance"):
        np.testing.assert_array_equal(getattr(nxt, name), getattr(fused.state, name))
    np.testing.assert_array_equal(core.observation(nxt), fused.observation)
    np.testing.assert_array_equal(core.reward(state, a, nxt), fused.reward)


def test_one_env_equals_a_column_of_two():
    # the N = 1 env (the physics on Python floats) equals an N = 2 env (array kernel)
    one, two = QuadVectorEnv(1, **CTBR), QuadVectorEnv(2, **CTBR)
    one.reset(seed=5)
    two.reset(seed=5)
    same = ("x", "targets", "rate_integral")
    two.task_state = two.task_state._replace(
        **{k: np.repeat(getattr(one.task_state, k), 2, -1) for k in same}
    )
    act = np.array([[0.1, 0.2, -0.3, 0.05]], np.float32)
    for _ in range(5):
        o1 = one.step(act)[0]
        o2 = two.step(np.repeat(act, 2, 0))[0]
    np.testing.assert_array_equal(o1[0], o2[0])
    np.testing.assert_array_equal(
        one.task_state.rate_integral[:, 0], two.task_state.rate_integral[:, 0]
    )


def test_reset_zeroes_the_integrator_of_the_reset_envs_only():
    env = QuadVectorEnv(3, init=CALM, **CTBR)
    env.reset(seed=0)
    a = np.tile(np.array([[0.0, 0.2, 0.2, 0.3]], np.float32), (3, 1))
    for _ in range(5):
        env.step(a)
    state = env.task_state
    assert (np.abs(state.rate_integral) > 0).all()
    fresh = env.task_core.initial(np.random.default_rng(0), 1)
    mixed = state._replace(**scatter(state, np.array([1]), fresh))
    assert not mixed.rate_integral[:, 1].any()
    np.testing.assert_array_equal(mixed.rate_integral[:, [0, 2]], state.rate_integral[:, [0, 2]])
    env.reset(seed=1)
    assert not env.task_state.rate_integral.any()


def test_gym_make_and_check_env_are_clean_in_ctbr_mode():
    from gymnasium.utils.env_checker import check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gym.make("quadgym/Hover-v0", action_mode="ctbr")
        check_env(env.unwrapped)
        check_env(gym.make("quadgym/Hover-v0", **CTBR, wind={"enabled": True}).unwrapped)
    assert env.unwrapped.cfg.action_mode == "ctbr"
    desc = env.unwrapped.task_core.actions.describe()
    assert desc["max_rate_rad_s"] == [3.0, 3.0, 1.5] and desc["rate_loop_hz"] == 50.0
    assert desc["rate_control"]["kp_1_s"] == env.unwrapped.cfg.rate_control.kp_1_s
    assert json.loads(json.dumps(desc))["rate_control"]["ki_1_s2"] == [0.5, 0.5, 0.3]  # sidecar


def test_rotor_command_to_action_inverts_the_command_from_rest():
    env = QuadVectorEnv(1, init=CALM, **CTBR)
    a = np.array([[0.1, 0.05, -0.08, 0.1]])
    cmd = env.action_to_rotor_command(a.T).T
    np.testing.assert_allclose(env.rotor_command_to_action(cmd), a, atol=1e-6)


@pytest.mark.parametrize(
    ("section", "key"),
    [
        ({"kp_1_s": [1.0, -1.0, 1.0]}, "rate_control.kp_1_s"),
        ({"max_rate_rad_s": [1.0, 2.0]}, "rate_control.max_rate_rad_s"),
        ({"integral_limit_rad": -1.0}, "rate_control.integral_limit_rad"),
        ({"kp": 1.0}, "rate_control.kp"),
    ],
)
def test_bad_gains_name_the_key(section, key):
    with pytest.raises(ConfigError, match=key):
        load_task_config(action_mode="ctbr", rate_control=section)


def test_unknown_action_mode_lists_ctbr():
    with pytest.raises(ConfigError, match=r"action_mode.*ctbr"):
        load_task_config(action_mode="rates")


def test_a_rotor_speed_baseline_flies_a_ctbr_env_through_the_inverse():
    from quadgym.controllers import LQRController

    env = QuadVectorEnv(8, **CTBR, autoreset_mode="disabled")
    env.reset(seed=0)
    ctrl = LQRController.from_config(env.params, design="lag_aware")
    for _ in range(300):
        a = env.rotor_command_to_action(ctrl.act(env.state, env.target, None))
        _, _, term, _, _ = env.step(a)
        assert not term.any()
    err = np.linalg.norm(env.state[:, S.POSITION] - env.target, axis=1)
    assert np.median(err) < 0.01
