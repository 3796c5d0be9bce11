"""Curricula: ``QuadVectorEnv.set_task_config`` and the train config's ``curriculum`` stages."""

from __future__ import annotations

import copy
import dataclasses
import json

import numpy as np
import pytest
import yaml
from stable_baselines3.common.callbacks import BaseCallback

from quadgym.config import ConfigError
from quadgym.envs import QuadVectorEnv
from quadgym.training import load_train_config, train

ROBUST = dict(
    wind={"enabled": True, "mean_speed_m_s": 2.0},
    randomization={"mass": 0.3, "action_latency_steps": 2},
    observation={"history_steps": 2, "error_integral": True},
)


def _roll(env, actions):
    out = [env.step(a) for a in actions]
    return np.array([o[0] for o in out]), np.array([o[1] for o in out])


@pytest.mark.parametrize("n", [1, 5])
def test_switching_mid_episode_equals_an_env_built_with_the_new_config(n):
    # Path A: build with body_rate 0.05, step, switch to 0.5 and alive 2, step on.
    # Path B: build with the new config, take over A's state (and RNG) at the switch.
    rng = np.random.default_rng(1)
    actions = rng.uniform(-0.2, 0.2, (30, n, 4)).astype(np.float32)
    a = QuadVectorEnv(n, reward={"body_rate": 0.05}, **ROBUST)
    a.reset(seed=4)
    _roll(a, actions[:10])
    b = QuadVectorEnv(n, reward={"body_rate": 0.5, "alive": 2.0}, **ROBUST)
    b.reset(seed=0)
    b.task_state, b.np_random = a.task_state, copy.deepcopy(a.np_random)
    a.set_task_config(reward={"body_rate": 0.5, "alive": 2.0})
    obs_a, rew_a = _roll(a, actions[10:])
    obs_b, rew_b = _roll(b, actions[10:])
    np.testing.assert_array_equal(obs_a, obs_b)
    np.testing.assert_array_equal(rew_a, rew_b)
    assert a.cfg.reward.body_rate == 0.5 and a.cfg.reward.alive == 2.0
    assert a.cfg.wind.mean_speed_m_s == 2.0  # the rest of the config is kept


def test_switching_before_reset_equals_building_with_it():
    a = QuadVectorEnv(4, randomization={"mass": 0.3})
    a.set_task_config(randomization={"mass": 0.1}, init={"position_m": 0.3})
    b = QuadVectorEnv(4, randomization={"mass": 0.1}, init={"position_m": 0.3})
    oa, _ = a.reset(seed=7)
    ob, _ = b.reset(seed=7)
    np.testing.assert_array_equal(oa, ob)
    np.testing.assert_array_equal(a.task_state.coeffs.inv_m, b.task_state.coeffs.inv_m)


def test_a_fleet_switches_its_swap_radius_like_a_fleet_built_with_it():
    """A curriculum stage of a fleet task (its K drones are one episode) is checked and
    applied like any other: the next episodes start on the stage's circle."""
    fleet = lambda r: {"num_drones": 4, "swap": {"radius_m": r}}  # noqa: E731
    a = QuadVectorEnv(8, task="swap", fleet=fleet(4.0))
    a.set_task_config(fleet=fleet(1.5))
    b = QuadVectorEnv(8, task="swap", fleet=fleet(1.5))
    np.testing.assert_array_equal(a.reset(seed=3)[0], b.reset(seed=3)[0])
    centre = np.asarray(a.cfg.fleet.centre_m)
    radial = np.linalg.norm(a.task_state.targets[0, :2].T - centre[:2], axis=1)
    np.testing.assert_allclose(radial, 1.5, atol=1e-9)
    cfg = load_train_config(
        "swap_ppo", {"curriculum": [{"until_timesteps": 1000, "env": {"fleet": fleet(1.5)}}]}
    )
    assert cfg.env_at(0).fleet.swap.radius_m == 1.5 and cfg.env_at(1000).fleet.swap.radius_m == 4


def test_a_switched_episode_limit_applies_to_running_episodes():
    env = QuadVectorEnv(2, episode_s=2.0)
    env.reset(seed=0)
    hover = env.rotor_command_to_action(np.full((2, 4), env.params.omega_hover_cmd_rad_s))
    for _ in range(30):
        env.step(hover)
    env.set_task_config(episode_s=0.62)  # 31 steps at 50 Hz
    _, _, term, trunc, _ = env.step(hover)
    assert trunc.all() and not term.any()


@pytest.mark.parametrize(
    ("change", "named"),
    [
        ({"observation": {"history_steps": 1}}, "observation terms: without ['h2_rotor1'"),
        ({"wind": {"enabled": False}}, "state air_mean: (3,) -> None"),
        ({"randomization": {"mass": 0.0}}, "randomized vehicle fields: without ['mass_kg']"),
        ({"randomization": {"action_latency_steps": 3}}, "state action_queue: (3, 4) -> (4, 4)"),
        ({"control_hz": 100.0}, "control_hz: 50.0 -> 100.0"),
        ({"action_mode": "wrench"}, "action_mode: 'rotor' -> 'wrench'"),
        ({"termination": {"max_distance_m": 3.0}}, "observation bounds differ"),
    ],
)
def test_a_switch_that_changes_the_interface_is_refused(change, named):
    env = QuadVectorEnv(3, **ROBUST)
    env.reset(seed=0)
    before = env.task_state
    with pytest.raises(ValueError, match="may change values, not") as err:
        env.set_task_config(**change)
    assert named in str(err.value)
    assert env.task_state is before and env.cfg.observation.history_steps == 2


def test_a_bad_key_in_a_switch_is_a_config_error():
    env = QuadVectorEnv(1)
    with pytest.raises(ConfigError, match="body_ratee"):
        env.set_task_config(reward={"body_ratee": 1.0})


STAGES = [
    {"until_timesteps": 100, "env": {"reward": {"alive": 3.0}}},
    {"until_timesteps": 200, "env": {"reward": {"alive": 2.0}, "randomization": {"mass": 0.05}}},
]


def _cfg(*sets, stages=STAGES):
    return load_train_config(
        "hover_ppo",
        {
            "curriculum": stages,
            "env": {"episode_s": 1.0, "randomization": {"mass": 0.2}},
            "train": {
                "num_envs": 8,
                "eval_freq": 0,
                "checkpoint_freq": 0,
                "eval_episodes": 2,
                "total_timesteps": 256,
                "progress_bar": False,
                "tensorboard": False,
            },
            "ppo": {
                "n_steps": 8,
                "batch_size": 64,
                "n_epochs": 1,
                "policy_kwargs": {"net_arch": [8]},
            },
        },
    )


def test_env_at_gives_each_stage_then_the_task():
    cfg = _cfg()
    assert [cfg.stage_at(t) for t in (0, 99, 100, 199, 200, 10**9)] == [0, 0, 1, 1, 2, 2]
    assert cfg.env_at(0).reward.alive == 3.0 and cfg.env_at(0).randomization.mass == 0.2
    assert cfg.env_at(150).reward.alive == 2.0 and cfg.env_at(150).randomization.mass == 0.05
    assert cfg.env_at(200) is cfg.env and cfg.env.reward.alive == 1.0
    assert cfg.env_at(0).episode_s == 1.0  # a stage changes only what it names


@pytest.mark.parametrize(
    ("stages", "message"),
    [
        ({"until_timesteps": 5}, "curriculum: expected a list of {until_timesteps"),
        ([5], "curriculum[0]: expected {until_timesteps"),
        ([{"until": 5}], "unknown config key 'curriculum[0].until'"),
        ([{"until_timesteps": 0}], "curriculum[0].until_timesteps must be an integer >= 1"),
        (
            [{"until_timesteps": 9}, {"until_timesteps": 9}],
            "curriculum[1].until_timesteps must be above curriculum[0].until_timesteps (9)",
        ),
        (
            [{"until_timesteps": 9, "env": {"reward": {"alve": 1}}}],
            "unknown config key 'curriculum[0].env.reward.alve'",
        ),
        (
            [{"until_timesteps": 9, "env": {"reward": {"alive": "x"}}}],
            "curriculum[0].env.reward.alive: expected a number",
        ),
        (
            [{"until_timesteps": 9, "env": {"task": "waypoint"}}],
            "curriculum[0].env.task: a stage keeps the run's task ('hover')",
        ),
        (
            [{"until_timesteps": 9, "env": {"randomization": {"mass": 0.0}}}],
            "curriculum[0].env: set_task_config may change values",
        ),
    ],
)
def test_bad_curricula_are_config_errors_naming_the_key(stages, message):
    with pytest.raises(ConfigError) as err:
        _cfg(stages=stages)
    assert message in str(err.value)


class _Record(BaseCallback):
    """(num_timesteps, alive weight and mass randomization of the training env) per step."""

    def __init__(self):
        super().__init__()
        self.seen = []

    def _on_training_start(self):
        self._log()

    def _on_step(self):
        self._log()
        return True

    def _log(self):
        cfg = self.training_env.get_attr("cfg")[0]
        self.seen.append((self.model.num_timesteps, cfg.reward.alive, cfg.randomization.mass))


def test_training_switches_stages_and_a_resume_starts_on_its_stage(tmp_path):
    cfg, run, lines = _cfg(), tmp_path / "run", []
    rec = _Record()
    train(cfg, run_dir=run, log=lines.append, extra_callbacks=[rec])
    by_step = {t: (alive, mass) for t, alive, mass in rec.seen}
    assert by_step[0] == by_step[96] == (3.0, 0.2)  # stage 0 up to 100 steps
    assert by_step[104] == by_step[192] == (2.0, 0.05)  # first step at or after 100
    assert by_step[200] == by_step[256] == (1.0, 0.2)  # then env itself
    assert [ln for ln in lines if ln.startswith("curriculum")] == [
        "curriculum: from 104 steps, stage 1",
        "curriculum: from 200 steps, the task itself (env)",
    ]
    data = yaml.safe_load((run / "config.yaml").read_text())
    assert data["curriculum"] == STAGES
    assert json.loads((run / "summary.json").read_text())["timesteps"] == 256

    # a run stopped inside stage 1 resumes on stage 1
    run2, rec2 = tmp_path / "run2", _Record()
    train(_with_total(cfg, 128), run_dir=run2, log=None)
    train(_with_total(cfg, 256), run_dir=run2, resume=True, log=None, extra_callbacks=[rec2])
    assert rec2.seen[0] == (128, 2.0, 0.05) and rec2.seen[-1] == (256, 1.0, 0.2)


def _with_total(cfg, total):
    return dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, total_timesteps=total))


def test_a_run_without_curriculum_writes_no_curriculum_key(tmp_path):
    cfg = _cfg(stages=None)
    assert cfg.curriculum == () and cfg.env_at(0) is cfg.env
    train(cfg, run_dir=tmp_path / "run", log=None)
    assert "curriculum" not in yaml.safe_load((tmp_path / "run" / "config.yaml").read_text())
