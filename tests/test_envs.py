"""Env API conformance: checkers, registration, seeding, autoreset, SB3 adapter, pickling,
action validation, the default physics step's accuracy and rendering (the task behaviour
itself is in ``test_tasks.py``)."""

from __future__ import annotations

import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode
from setups import CALM

from quadgym.config import ConfigError
from quadgym.controllers.lqr import LQRController
from quadgym.dynamics import state as S
from quadgym.envs import QuadEnv, QuadVectorEnv
from quadgym.envs.sb3 import SB3VecEnv
from quadgym.tasks import task_classes

# Start exactly at rest on the target: zero action then holds hover forever (rotors at hover).
# Every source of randomness on at once (start, wind, gusts, IMU noise, parameters).
NOISY = {
    "wind": {"enabled": True},
    "observation": {"imu": True},
    "randomization": {"mass": 0.1, "inertia": 0.1, "k_f": 0.05, "k_m": 0.05, "tau_motor": 0.2},
}


def random_actions(n_steps: int, n: int | None = None, seed: int = 0, scale: float = 1.0):
    """Pre-drawn actions ``(T, 4)`` or ``(T, N, 4)`` float32 in [-scale, scale]."""
    shape = (n_steps, 4) if n is None else (n_steps, n, 4)
    return (scale * np.random.default_rng(seed).uniform(-1, 1, shape)).astype(np.float32)


def rollout(env, actions, reset_seed=None):
    """Step ``env`` through ``actions``; returns the list of step outputs (copied)."""
    out = []
    if reset_seed is not None:
        env.reset(seed=reset_seed)
    for a in actions:
        obs, rew, term, trunc, info = env.step(a)
        out.append((np.copy(obs), np.copy(rew), np.copy(term), np.copy(trunc), info))
    return out


def assert_same_rollout(a, b):
    """Bit-identical observations, rewards and flags, equal info keys."""
    assert len(a) == len(b)
    for (oa, ra, ta, tra, ia), (ob, rb, tb, trb, ib) in zip(a, b):
        np.testing.assert_array_equal(oa, ob)
        np.testing.assert_array_equal(ra, rb)
        np.testing.assert_array_equal(ta, tb)
        np.testing.assert_array_equal(tra, trb)
        assert ia.keys() == ib.keys()


# --------------------------------------------------------------------------- checkers
SINGLE_AGENT_IDS = [
    c.env_id for c in task_classes() if c.env_id and c.episode_rows(c.config_class()) == 1
]


@pytest.mark.parametrize("env_id", SINGLE_AGENT_IDS)
def test_gymnasium_and_sb3_env_checkers_pass_without_warnings(env_id):
    from gymnasium.utils.env_checker import check_env as gym_check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gym_check_env(gym.make(env_id).unwrapped)
        sb3_check_env(gym.make(env_id).unwrapped, warn=True)
        # The checkers also reseed and compare: every randomness source must follow the seed.
        gym_check_env(gym.make(env_id, **NOISY).unwrapped)


# --------------------------------------------------------------------------- registration
def test_a_fleet_id_in_gym_make_says_to_use_make_vec_or_pettingzoo():
    with pytest.raises(ConfigError, match=r"flies 4 drones per episode.*make_vec"):
        gym.make("quadgym/Swap-v0", fleet={"num_drones": 4})
    venv = gym.make_vec("quadgym/Swap-v0", num_envs=8, fleet={"num_drones": 4})
    assert venv.num_envs == 8 and venv.reset(seed=0)[0].shape[0] == 8


def test_make_by_id_and_module_prefixed_id():
    cases = (
        ("quadgym/Hover-v0", "hover"),
        ("quadgym:quadgym/Hover-v0", "hover"),
        ("quadgym/Waypoint-v0", "waypoint"),
    )
    for env_id, task in cases:
        env = gym.make(env_id)
        assert isinstance(env.unwrapped, QuadEnv)
        obs, _ = env.reset(seed=0)
        assert env.observation_space.contains(obs)
        assert env.unwrapped.cfg.task == task


def test_make_vec_returns_the_native_vector_env():
    env = gym.make_vec("quadgym/Hover-v0", num_envs=5)
    assert isinstance(env, QuadVectorEnv)
    assert not isinstance(env, gym.vector.SyncVectorEnv)
    assert env.num_envs == 5
    obs, _ = env.reset(seed=0)
    assert obs.shape == (5, len(env.observation_names)) and obs.dtype == np.float32
    assert env.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    assert isinstance(env.metadata["autoreset_mode"], AutoresetMode)
    wp = gym.make_vec("quadgym/Waypoint-v0", num_envs=2, control_hz=25)
    assert isinstance(wp, QuadVectorEnv) and wp.cfg.task == "waypoint" and wp.cfg.control_hz == 25


def test_make_kwargs_reach_the_config():
    base = gym.make("quadgym/Hover-v0")
    env = gym.make(
        "quadgym/Hover-v0",
        control_hz=100,
        wind={"enabled": True},
        observation={"attitude": "quaternion"},
    )
    cfg = env.unwrapped.cfg
    assert cfg.control_hz == 100 and cfg.dt == pytest.approx(0.01)
    assert cfg.max_steps == 2 * base.unwrapped.cfg.max_steps
    assert cfg.wind.enabled and not base.unwrapped.cfg.wind.enabled
    assert cfg.wind.mean_speed_m_s == base.unwrapped.cfg.wind.mean_speed_m_s  # merged, not replaced
    # rotation matrix (9) -> quaternion (4)
    assert env.observation_space.shape[0] == base.observation_space.shape[0] - 5
    assert env.unwrapped.observation_names[6:10] == ["q0", "q1", "q2", "q3"]
    assert env.unwrapped.metadata["render_fps"] == 100
    vec = gym.make_vec("quadgym/Hover-v0", num_envs=3, observation={"attitude": "euler"})
    assert vec.single_observation_space.shape[0] == base.observation_space.shape[0] - 3


@pytest.mark.parametrize(
    "kwargs, key",
    [
        ({"contorl_hz": 100}, "contorl_hz"),
        ({"wind": {"enabld": True}}, "wind.enabld"),
        ({"observation": {"attitude": "euler", "colour": 1}}, "observation.colour"),
    ],
)
def test_unknown_kwargs_raise_config_error_naming_the_key(kwargs, key):
    with pytest.raises(ConfigError, match=f"'{key}'"):
        gym.make("quadgym/Hover-v0", **kwargs)
    with pytest.raises(ConfigError, match=f"'{key}'"):
        gym.make_vec("quadgym/Hover-v0", num_envs=2, **kwargs)


def test_bad_config_value_raises_config_error():
    with pytest.raises(ConfigError, match=r"observation\.attitude"):
        gym.make("quadgym/Hover-v0", observation={"attitude": "axis_angle"})


# --------------------------------------------------------------------------- seeding
@pytest.mark.parametrize("overrides", [{}, NOISY], ids=["default", "noisy"])
def test_same_seed_identical_different_seed_differs_single(overrides):
    actions = random_actions(120, scale=0.5)
    a = rollout(QuadEnv(**overrides), actions, reset_seed=3)
    b = rollout(QuadEnv(**overrides), actions, reset_seed=3)
    c = rollout(QuadEnv(**overrides), actions, reset_seed=4)
    assert_same_rollout(a, b)
    assert not np.array_equal(a[0][0], c[0][0])


@pytest.mark.parametrize("overrides", [{}, NOISY], ids=["default", "noisy"])
def test_same_seed_identical_different_seed_differs_vector(overrides):
    actions = random_actions(150, 6)  # full-range actions: crashes and autoresets happen
    a = rollout(QuadVectorEnv(6, **overrides), actions, reset_seed=11)
    b = rollout(QuadVectorEnv(6, **overrides), actions, reset_seed=11)
    c = rollout(QuadVectorEnv(6, **overrides), actions, reset_seed=12)
    assert any(np.any(step[2]) for step in a), "want episode ends inside the rollout"
    assert_same_rollout(a, b)
    assert not np.array_equal(a[-1][0], c[-1][0])


@pytest.mark.parametrize("overrides", [{}, NOISY], ids=["default", "noisy"])
def test_reseeding_a_used_env_reproduces_a_fresh_one(overrides):
    # Nothing of the previous episode (wind force, filter state, parameters) may leak.
    actions = random_actions(60, 3, scale=0.3)
    used = QuadVectorEnv(3, **overrides)
    rollout(used, random_actions(40, 3, seed=5), reset_seed=99)
    obs_used, _ = used.reset(seed=1)
    fresh = QuadVectorEnv(3, **overrides)
    obs_fresh, _ = fresh.reset(seed=1)
    np.testing.assert_array_equal(obs_used, obs_fresh)
    assert_same_rollout(rollout(used, actions), rollout(fresh, actions))


def test_vector_n1_matches_single_env_step_for_step():
    # Single env: the caller resets after an episode end. Vector (NEXT_STEP): the step after
    # the end returns that reset observation with reward 0 and ignores the action.
    single = QuadEnv(episode_s=0.5)
    vec = QuadVectorEnv(1, episode_s=0.5)
    actions = random_actions(200, scale=0.8)
    s_obs, _ = single.reset(seed=21)
    v_obs, _ = vec.reset(seed=21)
    np.testing.assert_array_equal(v_obs[0], s_obs)
    ends, pending_reset = 0, False
    for a in actions:
        v_obs, v_rew, v_term, v_trunc, _ = vec.step(a[None])
        if pending_reset:
            s_obs, _ = single.reset()
            s_rew, s_term, s_trunc = 0.0, False, False
            pending_reset = False
        else:
            s_obs, s_rew, s_term, s_trunc, _ = single.step(a)
            pending_reset = s_term or s_trunc
            ends += pending_reset
        np.testing.assert_array_equal(v_obs[0], s_obs)
        assert (v_rew[0], bool(v_term[0]), bool(v_trunc[0])) == (s_rew, s_term, s_trunc)
    assert ends >= 3


def test_vector_rows_with_identical_states_step_identically():
    # N stacked envs are the same physics: equal rows stay bit-equal, and match N = 1
    # (which runs the Python-float kernel) to rounding.
    n = 8
    vec = QuadVectorEnv(n, autoreset_mode="disabled")
    one = QuadVectorEnv(1, autoreset_mode="disabled")
    vec.reset(seed=0)
    one.reset(seed=0)
    vec.task_state = vec.task_state._replace(x=np.repeat(one.task_state.x, n, axis=1))
    actions = random_actions(50, scale=0.4)
    for a in actions:
        obs, rew, term, _, _ = vec.step(np.tile(a, (n, 1)))
        _, rew1, term1, _, _ = one.step(a[None])
        assert (obs == obs[0]).all() and (rew == rew[0]).all() and (term == term[0]).all()
        np.testing.assert_allclose(vec.state, np.repeat(one.state, n, 0), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(rew[0], rew1[0], rtol=1e-12)
        assert term[0] == term1[0]


# --------------------------------------------------------------------------- autoreset
def test_next_step_autoreset_returns_reset_obs_and_ignores_action():
    a = QuadVectorEnv(2, episode_s=0.2)
    b = QuadVectorEnv(2, episode_s=0.2)
    a.reset(seed=5)
    b.reset(seed=5)
    zeros = np.zeros((2, 4), np.float32)
    for _ in range(10):
        final, ra, ta, tra, ia = a.step(zeros)
        b.step(zeros)
    assert tra.all() and not ta.any() and list(ia["reason"]) == ["time_limit"] * 2
    np.testing.assert_allclose(a.episode_time_s(), 0.2)
    # The reset step: any action gives the same reset observation, reward 0, no flags.
    oa, ra, ta, tra, ia = a.step(zeros)
    ob, _, tb, trb, ib = b.step(np.ones((2, 4), np.float32))
    np.testing.assert_array_equal(oa, ob)
    np.testing.assert_array_equal(ra, [0.0, 0.0])
    assert not (ta.any() or tra.any() or tb.any() or trb.any())
    assert ia == {} and ib == {}
    assert (a.episode_time_s() == 0).all()
    np.testing.assert_array_equal(a.state, b.state)
    # a fresh episode: not the terminal observation, and the next step is an ordinary one
    assert not np.array_equal(oa, final)
    _, ra2, _, _, _ = a.step(zeros)
    assert (ra2 != 0).all()


def test_next_step_reset_obs_is_the_reset_distribution():
    # The reset observation comes from a fresh start: previous-action slots are zero.
    env = QuadVectorEnv(3, episode_s=0.1)
    env.reset(seed=0)
    ones = np.full((3, 4), 0.5, np.float32)
    for _ in range(5):
        obs, *_ = env.step(ones)
    prev = [env.observation_names.index(f"prev_a{i}") for i in range(1, 5)]
    np.testing.assert_array_equal(obs[:, prev], 0.5)
    obs, *_ = env.step(ones)  # reset step
    np.testing.assert_array_equal(obs[:, prev], 0.0)


def test_same_step_autoreset_final_obs_and_info():
    same = QuadVectorEnv(3, episode_s=0.2, autoreset_mode="same_step")
    ref = QuadVectorEnv(3, episode_s=0.2, autoreset_mode="disabled")
    assert same.metadata["autoreset_mode"] is AutoresetMode.SAME_STEP
    same.reset(seed=2)
    ref.reset(seed=2)
    zeros = np.zeros((3, 4), np.float32)
    for _ in range(9):
        o_s, *_, info = same.step(zeros)
        o_r, *_ = ref.step(zeros)
        assert info == {}
        np.testing.assert_array_equal(o_s, o_r)
    o_s, r_s, t_s, tr_s, info = same.step(zeros)
    o_r, r_r, _, _, info_r = ref.step(zeros)
    np.testing.assert_array_equal(r_s, r_r)
    assert tr_s.all() and not t_s.any()
    assert info["_final_obs"].all() and info["_final_info"].all()
    for i in range(3):
        np.testing.assert_array_equal(info["final_obs"][i], o_r[i])
    assert list(info["final_info"]["reason"]) == ["time_limit"] * 3
    np.testing.assert_array_equal(info["final_info"]["is_success"], info_r["is_success"])
    # the returned observation is already the next episode's first one
    assert not np.array_equal(o_s, o_r)
    assert (same.episode_time_s() == 0).all()
    prev = [same.observation_names.index(f"prev_a{i}") for i in range(1, 5)]
    assert (o_s[:, prev] == 0).all()


def test_disabled_autoreset_waits_for_masked_reset():
    env = QuadVectorEnv(3, episode_s=0.1, autoreset_mode="disabled")
    assert env.metadata["autoreset_mode"] is AutoresetMode.DISABLED
    env.reset(seed=0)
    zeros = np.zeros((3, 4), np.float32)
    for _ in range(5):
        _, _, _, trunc, _ = env.step(zeros)
    assert trunc.all()
    # keeps stepping the ended episodes (no reset on its own)
    _, _, _, trunc, _ = env.step(zeros)
    assert trunc.all()
    np.testing.assert_allclose(env.episode_time_s(), 0.12)
    before = env.state
    mask = np.array([True, False, True])
    env.reset(options={"reset_mask": mask})
    after = env.state
    np.testing.assert_array_equal(after[1], before[1])
    assert not np.array_equal(after[0], before[0]) and not np.array_equal(after[2], before[2])
    np.testing.assert_array_equal(env.episode_time_s(), [0.0, 0.12, 0.0])
    _, _, _, trunc, _ = env.step(zeros)
    np.testing.assert_array_equal(trunc, [False, True, False])
    with pytest.raises(ValueError, match="reset_mask"):
        env.reset(options={"reset_mask": np.array([1, 0, 1])})


def test_record_episode_statistics_reports_time_limit_lengths():
    from gymnasium.wrappers.vector import RecordEpisodeStatistics

    env = RecordEpisodeStatistics(
        gym.make_vec("quadgym/Hover-v0", num_envs=4, episode_s=0.3, init=CALM)
    )
    env.reset(seed=0)
    zeros = np.zeros((4, 4), np.float32)
    lengths, total = [], np.zeros(4)
    for _ in range(2 * 15 + 1):  # two episodes + the NEXT_STEP reset step
        _, rew, _, trunc, info = env.step(zeros)
        total += rew
        if "episode" in info:
            assert trunc.all() and info["_episode"].all()
            lengths.append(info["episode"]["l"])
            np.testing.assert_allclose(info["episode"]["r"], total, rtol=1e-5)
            total = np.zeros(4)
    assert len(lengths) == 2
    for ln in lengths:
        np.testing.assert_array_equal(ln, [15, 15, 15, 15])


# --------------------------------------------------------------------------- SB3 adapter
def _lqr_actions(env, ctrl):
    return env.rotor_command_to_action(ctrl.act(env.state, env.target))


def test_sb3_adapter_terminal_observation_and_time_limit_flag():
    # env 0 is driven into the ground (crash), envs 1-3 hover under LQR until the time limit.
    # The DISABLED-mode twin shows what the true last observation of each episode is.
    n, kw = 4, {"episode_s": 1.2}
    sb3 = SB3VecEnv(num_envs=n, **kw)
    ref = QuadVectorEnv(n, autoreset_mode="disabled", **kw)
    sb3.seed(17)
    obs = sb3.reset()
    ref_obs, _ = ref.reset(seed=17)
    np.testing.assert_array_equal(obs, ref_obs)
    ctrl = LQRController.from_config(ref.params, design="lag_aware")
    seen = {}
    for _ in range(ref.max_steps):
        actions = _lqr_actions(ref, ctrl)
        actions[0] = -1.0
        sb3.step_async(actions)
        obs, rew, dones, infos = sb3.step_wait()
        ref_obs, ref_rew, _, trunc, ref_info = ref.step(actions)
        assert obs.dtype == np.float32 and rew.dtype == np.float32
        for i in np.flatnonzero(dones):
            if i in seen:
                continue
            seen[i] = infos[i]
            np.testing.assert_array_equal(infos[i]["terminal_observation"], ref_obs[i])
            assert rew[i] == np.float32(ref_rew[i])
            assert infos[i]["TimeLimit.truncated"] == bool(trunc[i])
            for key in ("reason", "is_success", "final_error_m"):
                assert infos[i][key] == ref_info[key][i]
            # the returned observation starts the next episode
            assert not np.array_equal(obs[i], ref_obs[i])
        for i in np.flatnonzero(~dones):
            assert infos[i] == {}
    assert set(seen) == {0, 1, 2, 3}
    assert seen[0]["reason"] == "ground" and seen[0]["TimeLimit.truncated"] is False
    for i in (1, 2, 3):
        assert seen[i]["reason"] == "time_limit" and seen[i]["TimeLimit.truncated"] is True


def test_sb3_adapter_in_vecmonitor_and_vecnormalize():
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    env = VecNormalize(
        VecMonitor(SB3VecEnv(num_envs=4, episode_s=0.2, init=CALM)), norm_obs=True, norm_reward=True
    )
    env.seed(0)
    obs = env.reset()
    assert obs.shape == (4, env.observation_space.shape[0])
    episodes = []
    zeros = np.zeros((4, 4), np.float32)
    for _ in range(25):
        env.step_async(zeros)
        obs, rew, dones, infos = env.step_wait()
        assert np.isfinite(obs).all() and np.isfinite(rew).all()
        for i in np.flatnonzero(dones):
            episodes.append(infos[i]["episode"])
            assert infos[i]["TimeLimit.truncated"]
            assert np.isfinite(infos[i]["terminal_observation"]).all()
    assert len(episodes) == 8
    assert all(ep["l"] == 10 for ep in episodes)
    assert env.obs_rms.count > 25 * 4  # statistics were updated
    assert env.get_attr("num_envs") == [4] * 4
    assert env.env_method("episode_time_s")[0].shape == (4,)


def test_sb3_ppo_learns_for_256_steps():
    from stable_baselines3 import PPO

    env = SB3VecEnv(num_envs=4)
    model = PPO("MlpPolicy", env, n_steps=64, batch_size=64, n_epochs=1, seed=0, device="cpu")
    model.learn(256)
    assert model.num_timesteps == 256
    action, _ = model.predict(env.reset(), deterministic=True)
    assert action.shape == (4, 4)


# --------------------------------------------------------------------------- pickling
def test_pickle_single_env_mid_episode_continues_identically():
    env = gym.make("quadgym/Hover-v0", **NOISY)
    env.reset(seed=8)
    actions = random_actions(80, scale=0.3)
    rollout(env, actions[:20])
    clone = pickle.loads(pickle.dumps(env))
    assert_same_rollout(rollout(env, actions[20:]), rollout(clone, actions[20:]))


def test_pickle_vector_env_mid_episode_continues_identically():
    env = QuadVectorEnv(5, **NOISY)
    env.reset(seed=8)
    actions = random_actions(120, 5)
    rollout(env, actions[:30])
    clone = pickle.loads(pickle.dumps(env))
    a, b = rollout(env, actions[30:]), rollout(clone, actions[30:])
    assert_same_rollout(a, b)
    assert any(step[4] for step in a), "want autoresets after the round trip"


# --------------------------------------------------------------------------- actions
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_nonfinite_actions_raise(bad):
    single = QuadEnv()
    single.reset(seed=0)
    vec = QuadVectorEnv(3)
    vec.reset(seed=0)
    a = np.zeros(4, np.float32)
    a[2] = bad
    with pytest.raises(ValueError, match="NaN or inf"):
        single.step(a)
    actions = np.zeros((3, 4), np.float32)
    actions[1, 0] = bad
    with pytest.raises(ValueError, match="NaN or inf"):
        vec.step(actions)


@pytest.mark.parametrize("shape", [(3,), (5,), (1, 4), (2, 4), (4, 1)])
def test_wrong_action_shape_raises(shape):
    single = QuadEnv()
    single.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        single.step(np.zeros(shape, np.float32))
    vec = QuadVectorEnv(2)
    vec.reset(seed=0)
    if shape != (2, 4):
        with pytest.raises(ValueError, match="shape"):
            vec.step(np.zeros(shape, np.float32))


def test_out_of_range_actions_are_clipped():
    big = np.array([5.0, -7.0, 1.5, 100.0], np.float32)
    clipped = np.array([1.0, -1.0, 1.0, 1.0], np.float32)
    a, b = QuadEnv(), QuadEnv()
    ra = rollout(a, [big] * 30, reset_seed=4)
    rb = rollout(b, [clipped] * 30, reset_seed=4)
    assert_same_rollout(ra, rb)
    va, vb = QuadVectorEnv(2), QuadVectorEnv(2)
    both = [np.stack([big, -big])] * 30
    both_clipped = [np.stack([clipped, -clipped])] * 30
    assert_same_rollout(rollout(va, both, reset_seed=4), rollout(vb, both_clipped, reset_seed=4))


@pytest.mark.parametrize("dtype", [np.float32, np.float64, np.int64, np.bool_])
def test_one_env_checks_its_action_as_a_batch_does(dtype):
    # N = 1 checks and clips on Python floats: the same float64 (4, 1), signed zeros included
    rows = np.array([[0.3, -2.0, 7.0, -0.0], [1.0, -1.0, 0.5, 2.5], [0.0, 1e-8, -0.7, 3.0]])
    rows = rows.astype(dtype)
    batch = QuadVectorEnv(3)._check_actions(rows)
    one_env = QuadVectorEnv(1)
    for i, row in enumerate(rows):
        for given in (row, row[None]):
            one = one_env._check_actions(given)
            assert one.dtype == np.float64 and one.shape == (4, 1)
            assert np.array_equal(one[:, 0], batch[:, i])
            assert np.array_equal(np.signbit(one[:, 0]), np.signbit(batch[:, i]))


@pytest.mark.parametrize("mode", ["rotor", "wrench"])
def test_rotor_command_to_action_round_trips(mode):
    env = QuadVectorEnv(50, action_mode=mode)
    hover = env.params.omega_hover_cmd_rad_s
    cmd = hover + np.random.default_rng(0).uniform(-15.0, 15.0, (50, 4))
    action = env.rotor_command_to_action(cmd)
    assert action.dtype == np.float32 and action.shape == (50, 4) and np.abs(action).max() < 1
    back = env.action_to_rotor_command(action.T.astype(np.float64)).T
    np.testing.assert_allclose(back, cmd, atol=1e-4)  # float32 action rounding
    np.testing.assert_allclose(env.rotor_command_to_action(np.full((1, 4), hover)), 0, atol=1e-6)
    saturated = env.rotor_command_to_action(np.full((1, 4), 10 * hover))
    assert saturated.max() == 1.0 and saturated.min() >= -1.0


@pytest.mark.parametrize(
    "value, mode",
    [
        ("next_step", AutoresetMode.NEXT_STEP),
        ("SameStep", AutoresetMode.SAME_STEP),
        ("disabled", AutoresetMode.DISABLED),
        (AutoresetMode.SAME_STEP, AutoresetMode.SAME_STEP),
    ],
)
def test_autoreset_mode_spellings(value, mode):
    env = QuadVectorEnv(2, autoreset_mode=value)
    assert env.autoreset_mode is mode and env.metadata["autoreset_mode"] is mode
    assert QuadVectorEnv.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP  # class untouched
    with pytest.raises(ValueError, match="autoreset_mode"):
        QuadVectorEnv(2, autoreset_mode="sometimes")


def test_step_before_reset_raises():
    with pytest.raises(RuntimeError, match="reset"):
        QuadVectorEnv(2).step(np.zeros((2, 4), np.float32))


# --------------------------------------------------------------------------- physics step
def _replay(actions: np.ndarray, substeps: int, integrator: str = "rk4"):
    """Replay ``actions`` open loop: final state ``(N, 16)``, "ever terminated" ``(N,)`` and
    the largest roll/pitch magnitude (rad) and body speed (m/s) on the way."""
    env = QuadVectorEnv(
        actions.shape[1],
        physics_substeps=substeps,
        integrator=integrator,
        autoreset_mode="disabled",
    )
    env.reset(seed=0)
    ended = np.zeros(actions.shape[1], dtype=bool)
    tilt = speed = 0.0
    for a in actions:
        _, _, term, _, _ = env.step(a)
        ended |= term
        tilt = max(tilt, np.abs(env.state[:, :2]).max())
        speed = max(speed, np.linalg.norm(env.state[:, S.BODY_VELOCITY], axis=1).max())
    return env.state, ended, tilt, speed


def test_default_rk4_step_matches_a_fine_reference():
    # Why 1 RK4 step per 20 ms control period is enough: the commands are held over the period
    # (zero-order hold) and the model is smooth between steps, so the local error is O(dt^5).
    # The fastest mode is the rotor lag (tau = 0.178 s, dt/tau ~ 0.11), far inside RK4's
    # stability region. Reference: the same rollout with 20 RK4 substeps (error ~1e-5 of it).
    # The actions are LQR + uniform(-0.8, 0.8) noise (clipped to the full range), recorded
    # once and replayed open loop: aggressive (tilts ~0.5 rad, ~2 m/s) yet inside the flight
    # envelope, where the Euler-angle state is regular (an open-loop random rollout tumbles
    # through pitch = 90 deg within 2 s, and there no fixed-step method is accurate).
    n = 16
    env = QuadVectorEnv(n, physics_substeps=20, autoreset_mode="disabled")
    ctrl = LQRController.from_config(env.params, design="lag_aware")
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    actions = []
    for _ in range(100):  # 2 s
        a = env.rotor_command_to_action(ctrl.act(env.state, env.target))
        a = np.clip(a + rng.uniform(-0.8, 0.8, a.shape), -1, 1).astype(np.float32)
        actions.append(a)
        env.step(a)
    actions = np.array(actions)
    assert actions.std() > 0.4 and (np.abs(actions) == 1).mean() > 0.01  # limits are hit
    coarse, ended, tilt, speed = _replay(actions, 1)
    fine, ended_fine, *_ = _replay(actions, 20)
    euler, *_ = _replay(actions, 1, "euler")
    assert not ended.any() and not ended_fine.any()
    assert tilt > 0.3 and speed > 1.0
    pos_err = np.abs(coarse[:, S.POSITION] - fine[:, S.POSITION]).max()
    assert pos_err < 1e-4
    np.testing.assert_allclose(coarse[:, S.RIGID], fine[:, S.RIGID], atol=2e-4)
    # the comparison can tell integrators apart: explicit Euler at 50 Hz is centimetres off
    assert np.abs(euler[:, S.POSITION] - fine[:, S.POSITION]).max() > 100 * pos_err


# --------------------------------------------------------------------------- rendering
def test_rgb_array_render_changes_with_state():
    env = gym.make("quadgym/Hover-v0", render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8
    assert frame.shape[0] > 32 and frame.shape[1] > 32
    np.testing.assert_array_equal(env.render(), frame)  # same state -> same picture
    vec = env.unwrapped.vector_env
    x = vec.task_state.x.copy()
    x[9:12, 0] += (0.8, -0.6, -0.5)
    x[0, 0] += 0.6
    vec.task_state = vec.task_state._replace(x=x)
    moved = env.render()
    assert moved.shape == frame.shape and (moved != frame).any()
    env.close()
    assert QuadEnv().render() is None


def test_plant_differs_from_interface_vehicle():
    """``plant=`` changes the simulated physics only; the action/observation scale stays nominal."""
    nominal = QuadEnv().vector_env.params
    heavy = nominal.replace(mass_kg=1.3 * nominal.mass_kg)
    envs = {
        name: QuadVectorEnv(2, plant=plant, init=CALM, randomization={"mass": 0.1})
        for name, plant in (("nominal", None), ("heavy", heavy))
    }
    obs = {}
    for name, env in envs.items():
        env.reset(seed=3)
        for _ in range(25):
            obs[name] = env.step(np.zeros((2, 4), np.float32))[0]
    assert envs["heavy"].params == nominal  # the interface is the nominal vehicle
    # Same seed, same action 0 = nominal hover command: the heavier plant sinks faster (z down).
    assert np.all(obs["heavy"][:, 5] > obs["nominal"][:, 5] + 0.5)
    # Randomization draws around the plant, not around the nominal vehicle.
    masses = 1.0 / np.asarray(envs["heavy"].task_state.coeffs.inv_m)
    assert np.all(np.abs(masses / heavy.mass_kg - 1.0) <= 0.1 + 1e-12)


# --------------------------------------------------------------------------- issue 8 (env)
def test_make_vec_honours_max_episode_steps():
    env = gym.make_vec("quadgym/Hover-v0", num_envs=3, max_episode_steps=10, init=CALM)
    assert env.max_steps == 10
    env.reset(seed=0)
    zeros = np.zeros((3, 4), np.float32)
    for k in range(1, 11):
        _, _, term, trunc, info = env.step(zeros)
        assert trunc.all() == (k == 10) and not term.any()
    assert list(info["reason"]) == ["time_limit"] * 3
    # same limit as the single env from gym.make (its TimeLimit wrapper)
    single = gym.make("quadgym/Hover-v0", max_episode_steps=10, init=CALM)
    single.reset(seed=0)
    assert [single.step(np.zeros(4, np.float32))[3] for _ in range(10)][-1] is True
    with pytest.raises(ValueError, match="max_episode_steps"):
        QuadVectorEnv(2, max_episode_steps=0)


def test_vehicle_and_plant_accept_name_path_dict_and_params():
    from quadgym.config import CONFIG_DIR
    from quadgym.dynamics import QuadrotorParams

    nominal = QuadrotorParams.default()
    path = CONFIG_DIR / "vehicle" / "iron_drone.yaml"
    for value in ("iron_drone", str(path), path, nominal):
        env = gym.make("quadgym/Hover-v0", vehicle=value)
        assert env.unwrapped.params == nominal
    env = gym.make("quadgym/Hover-v0", vehicle={"mass_kg": 3.0})
    assert env.unwrapped.params == nominal.replace(mass_kg=3.0)
    assert env.unwrapped.plant == env.unwrapped.params
    env = gym.make("quadgym/Hover-v0", plant={"mass_kg": 3.2})
    assert env.unwrapped.params == nominal and env.unwrapped.plant.mass_kg == 3.2
    vec = gym.make_vec("quadgym/Hover-v0", num_envs=2, vehicle="iron_drone", plant=str(path))
    assert vec.params == nominal and vec.plant == nominal
    with pytest.raises(ConfigError, match=r"'vehicle\.masss'"):
        gym.make("quadgym/Hover-v0", vehicle={"masss": 3.0})
    with pytest.raises(ConfigError, match="plant must be a vehicle name"):
        QuadVectorEnv(1, plant=3.0)
    with pytest.raises(ConfigError, match=r"no packaged config named 'nosuch_drone'"):
        gym.make("quadgym/Hover-v0", vehicle="nosuch_drone")


def test_unknown_task_names_the_registered_tasks():
    for make in (
        lambda: SB3VecEnv(task="hoverr"),
        lambda: QuadVectorEnv(2, task="hoverr"),
        lambda: QuadEnv(task="hoverr"),
    ):
        with pytest.raises(ConfigError, match=r"unknown task 'hoverr'; registered tasks: .*hover,"):
            make()


def test_reset_options_are_checked():
    vec = QuadVectorEnv(2, autoreset_mode="disabled")
    vec.reset(seed=0)
    with pytest.raises(
        ValueError,
        match=r"unknown reset option\(s\) \['mask'\]; allowed: "
        r"\['reset_mask'\]",
    ):
        vec.reset(options={"mask": np.ones(2, bool)})
    single = gym.make("quadgym/Hover-v0")
    for env in (vec, single):
        with pytest.raises(TypeError, match="options must be a dict or None, got list"):
            env.reset(options=[1])
    assert vec.reset(options={})[0].shape == (2, len(vec.observation_names))


def test_import_dynamics_without_gymnasium():
    import subprocess
    import sys

    code = (
        "import sys; sys.modules['gymnasium'] = None\n"  # any import of it now fails
        "import quadgym.dynamics, quadgym.disturbances.wind, quadgym.sensors.imu\n"
        "from quadgym.dynamics import QuadrotorParams, step, hover_state\n"
        "p = QuadrotorParams.default()\n"
        "print(step(hover_state(p), [[p.omega_hover_cmd_rad_s] * 4], p)[0, 11])\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert abs(float(out.stdout)) < 1e-9  # hover stays put


@pytest.mark.parametrize("n", [1, 3])
def test_extreme_actions_do_not_warn_and_complex_actions_raise(n):
    huge = np.full((n, 4), 1e308)
    huge[:, 1] = -1e308
    ones = np.sign(huge)
    a, b = QuadVectorEnv(n), QuadVectorEnv(n)
    a.reset(seed=1)
    b.reset(seed=1)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for _ in range(5):
            out_a, out_b = a.step(huge), b.step(ones)
            np.testing.assert_array_equal(out_a[0], out_b[0])
            np.testing.assert_array_equal(out_a[1], out_b[1])
        with pytest.raises(ValueError, match="actions must be real numbers, got dtype complex"):
            a.step(np.zeros((n, 4)) + 1j)
    single = QuadEnv()
    single.reset(seed=0)
    with pytest.raises(ValueError, match="real numbers"):
        single.step(np.array([0, 0, 0, 1j]))


def test_sb3_adapter_refuses_and_does_not_modify_an_env_in_another_mode():
    env = QuadVectorEnv(2)
    with pytest.raises(ValueError, match="autoreset_mode='same_step'"):
        SB3VecEnv(env)
    assert env.autoreset_mode is AutoresetMode.NEXT_STEP
    assert env.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    with pytest.raises(ValueError, match="same_step"):
        SB3VecEnv(num_envs=2, autoreset_mode="next_step")
    same = QuadVectorEnv(2, autoreset_mode="same_step")
    assert SB3VecEnv(same).env is same


def test_render_draws_the_chosen_envs():
    env = QuadVectorEnv(4, render_mode="rgb_array", init={"position_m": 0.9})
    env.reset(seed=0)
    (first,) = env.render()
    env.render_envs = [0, 3]
    frames = env.render()
    assert len(frames) == 2 and (frames[0] == first).all() and (frames[1] != first).any()
    env.render_envs = "all"
    assert len(env.render()) == 4
    picked = QuadVectorEnv(4, render_mode="rgb_array", render_envs=[3], init={"position_m": 0.9})
    picked.reset(seed=0)
    np.testing.assert_array_equal(picked.render()[0], frames[1])
    sb3 = SB3VecEnv(
        QuadVectorEnv(4, render_mode="rgb_array", render_envs=[1, 3], autoreset_mode="same_step")
    )
    sb3.reset()
    images = sb3.get_images()
    assert [im is None for im in images] == [True, False, True, False]
    for bad in ([4], [], "some", [0.5]):
        with pytest.raises(ValueError, match="render_envs"):
            env.render_envs = bad
    env.close()
    picked.close()
