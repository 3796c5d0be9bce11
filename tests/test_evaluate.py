"""Evaluation: agents, vectorized rollouts, metrics and the ``quadgym-evaluate`` CLI."""

from __future__ import annotations

import csv
import json
import math
import os
import pickle
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from quadgym.cli.evaluate import main
from quadgym.config import ConfigError, dump_yaml, to_dict
from quadgym.envs import QuadVectorEnv, load_task_config
from quadgym.evaluation import (
    PPOAgent,
    Trajectories,
    compare,
    episode_metrics,
    make_env,
    rollout,
)
from quadgym.evaluation import metrics as M
from quadgym.evaluation.agents import Agent
from quadgym.evaluation.baselines import make_controller_agents
from quadgym.evaluation.grid import parse_axis
from quadgym.runs import resolve_run

PNGS = ("trajectories_3d.png", "trajectories_axes.png", "error_vs_time.png", "summary.png")
ROW_FIELDS = (
    "agent",
    "success_rate",
    "crash_rate",
    "reasons",
    "final_error_mean_m",
    "final_error_median_m",
    "final_error_p95_m",
    "rms_error_mean_m",
    "settling_time_median_s",
    "overshoot_mean_m",
    "max_tilt_mean_deg",
    "effort_mean",
    "smoothness_mean",
)
SHORT = ["--set", "episode_s=2"]


# --------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A tiny PPO run directory written by hand (the run-directory contract)."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    from quadgym.envs.sb3 import SB3VecEnv

    d = tmp_path_factory.mktemp("run") / "tiny_ppo"
    cfg = load_task_config("hover", episode_s=2.0)
    venv = VecNormalize(SB3VecEnv(num_envs=4, config=cfg), norm_obs=True, norm_reward=True)
    ppo_kwargs = {
        "n_steps": 32,
        "batch_size": 64,
        "n_epochs": 1,
        "policy_kwargs": {"net_arch": [16, 16]},
    }
    model = PPO("MlpPolicy", venv, seed=0, device="cpu", verbose=0, **ppo_kwargs)
    model.learn(256)
    d.mkdir(parents=True)
    config = {"env": to_dict(cfg), "ppo": ppo_kwargs, "train": {"num_envs": 4, "seed": 0}}
    (d / "config.yaml").write_text(dump_yaml(config))
    model.save(d / "model.zip")
    venv.save(d / "vecnormalize.pkl")
    (d / "best").mkdir()
    shutil.copy(d / "model.zip", d / "best" / "best_model.zip")
    shutil.copy(d / "vecnormalize.pkl", d / "best" / "vecnormalize.pkl")
    (d / "summary.json").write_text(json.dumps({"timesteps": 256}))
    return d


def _read_csv(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


# --------------------------------------------------------------------------- agents
def test_ppo_agent_normalizes_with_saved_stats(run_dir):
    agent = PPOAgent.from_run(run_dir)
    assert agent.name == "ppo-tiny_ppo" and agent.files.model.name == "model.zip"
    with open(run_dir / "vecnormalize.pkl", "rb") as fh:
        vn = pickle.load(fh)
    env = QuadVectorEnv(6, config=agent.task_config)
    obs, _ = env.reset(seed=3)
    np.testing.assert_allclose(agent.normalizer(obs), vn.normalize_obs(obs), atol=1e-6)
    expected, _ = agent.model.predict(vn.normalize_obs(obs), deterministic=True)
    actions = agent.act(obs, env)
    assert actions.shape == (6, 4) and actions.dtype == np.float32
    np.testing.assert_allclose(actions, expected, atol=1e-6)
    best = PPOAgent.from_run(run_dir, best=True)
    assert best.files.model == run_dir / "best" / "best_model.zip"
    assert best.name.endswith("-best")
    assert resolve_run(run_dir / "best").config == run_dir / "config.yaml"


def test_resolve_run_missing_files(run_dir, tmp_path):
    only_final = tmp_path / "final_only"
    only_final.mkdir()
    shutil.copy(run_dir / "model.zip", only_final / "model.zip")
    files = resolve_run(only_final)
    assert files.vecnormalize is None and files.config is None
    with pytest.raises(FileNotFoundError, match="best"):
        resolve_run(only_final, best=True)
    with pytest.raises(FileNotFoundError, match=r"model\.zip"):
        resolve_run(tmp_path)


def test_ppo_agent_rejects_other_observation_layout(run_dir):
    agent = PPOAgent.from_run(run_dir)
    with pytest.raises(ValueError, match="observes shape"):
        agent.check(QuadVectorEnv(2, observation={"imu": True}))
    # Same size, other meaning: next_target (+3) instead of imu (+3).
    a = QuadVectorEnv(1, observation={"imu": True})
    b = QuadVectorEnv(1, observation={"next_target": True})
    assert a.single_observation_space.shape == b.single_observation_space.shape

    class Stub:
        observation_space = b.single_observation_space
        action_space = b.single_action_space

    with pytest.raises(ValueError, match="different observation layout"):
        PPOAgent(Stub(), None, b.cfg, "x").check(a)
    with pytest.raises(FileNotFoundError, match="does not exist"):
        PPOAgent.from_run(run_dir / "nope")
    assert resolve_run(run_dir / "best" / "best_model.zip").best


def test_ppo_agent_rejects_another_error_integral_radius():
    """Same layout, another quantity in int_*: the check names the key and its value."""
    trained = QuadVectorEnv(1, observation={"error_integral": True, "error_integral_radius_m": 0.5})
    plain = QuadVectorEnv(1, observation={"error_integral": True})
    assert trained.observation_names == plain.observation_names

    class Stub:
        observation_space = trained.single_observation_space
        action_space = trained.single_action_space

    agent = PPOAgent(Stub(), None, trained.cfg, "x")
    agent.check(trained)  # its own settings pass
    named = r"observation\.error_integral_radius_m=0\.5, the env has 0\.0"
    with pytest.raises(ValueError, match=named):
        agent.check(plain)


def test_controller_agents_oracle_reads_true_state_others_the_observation():
    env = QuadVectorEnv(4)
    obs, _ = env.reset(seed=0)
    seen, oracle = make_controller_agents(["lqr-lag", "lqr-lag-oracle"], env.params)
    assert (seen.observes, oracle.observes) == ("observation", "true_state")
    assert not seen.oracle and oracle.oracle and oracle.name == "lqr-lag-oracle"
    cmd = oracle.controller.act(env.state, env.target)
    np.testing.assert_array_equal(oracle.act(obs, env), env.rotor_command_to_action(cmd))
    # without IMU the observation holds the exact error state: both agents act alike
    np.testing.assert_allclose(seen.act(obs, env), oracle.act(obs, env), atol=1e-5)
    with pytest.raises(ValueError, match="unknown controller 'no-such-controller'"):
        make_controller_agents(["no-such-controller"], env.params)


def test_observation_agents_see_the_imu_estimates_like_a_policy(tmp_path):
    env = QuadVectorEnv(8, observation={"imu": True})
    obs, _ = env.reset(seed=1)
    seen, oracle = make_controller_agents(["lqr-lag", "lqr-lag-oracle"], env.params)
    for _ in range(25):
        obs, *_ = env.step(seen.act(obs, env))
    decoded = env.observation_layout.decode_state(obs)
    cmd = seen.controller.act(decoded, np.zeros((8, 3)))
    np.testing.assert_array_equal(seen.act(obs, env), env.rotor_command_to_action(cmd))
    truth = env.state.copy()
    truth[:, 9:12] -= env.target
    assert np.abs(decoded[:, 0:3] - truth[:, 0:3]).max() > 1e-3  # estimated attitude
    assert np.abs(seen.act(obs, env) - oracle.act(obs, env)).max() > 1e-3
    out = tmp_path / "imu"
    argv = [
        "--controller",
        "lqr-lag",
        "lqr-lag-oracle",
        "--set",
        "observation.imu=true",
        "episode_s=2",
        "--episodes",
        "8",
        "--no-plots",
        "--out",
        str(out),
    ]
    assert main(argv) == 0
    rows = {r["agent"]: r for r in json.loads((out / "metrics.json").read_text())["rows"]}
    assert rows["lqr-lag"]["observes"] == "observation" and not rows["lqr-lag"]["oracle"]
    assert rows["lqr-lag-oracle"]["observes"] == "true_state" and rows["lqr-lag-oracle"]["oracle"]
    assert rows["lqr-lag"]["rms_error_mean_m"] != rows["lqr-lag-oracle"]["rms_error_mean_m"]


class _Integrator:
    """A stateful controller: remembers how often it was reset and with which mask."""

    def __init__(self, params):
        self.hover = params.omega_hover_cmd_rad_s
        self.resets = []

    def reset(self, mask):
        self.resets.append(np.asarray(mask).copy())

    def act(self, state, target_position=None, target_yaw=None):
        return np.full((state.shape[0], 4), self.hover)


def test_rollout_resets_a_stateful_controller_once_per_rollout():
    from quadgym.evaluation.baselines import ControllerAgent

    cfg = load_task_config("hover", episode_s=0.2)
    env = make_env(cfg, 3)
    ctrl = _Integrator(env.params)
    agent = ControllerAgent(ctrl, "integrator")
    rollout(agent, cfg, episodes=3, seed=0, env=env)
    rollout(agent, cfg, episodes=3, seed=1, env=env)
    assert len(ctrl.resets) == 2 and all(m.tolist() == [True] * 3 for m in ctrl.resets)


# --------------------------------------------------------------------------- rollout
class _Recorder(Agent):
    """Constant actions (per env); remembers the initial state it saw."""

    def __init__(self, name, action=0.0):
        self.name = name
        self.action = action
        self.seen = None

    def act(self, obs, env):
        if self.seen is None:
            self.seen = env.state
        a = np.broadcast_to(np.asarray(self.action, dtype=np.float32), (env.num_envs,))
        return np.repeat(a[:, None], 4, axis=1)


def test_same_seed_same_initial_states_across_agents():
    cfg = load_task_config("hover", episode_s=1.0, wind={"enabled": True})
    env = make_env(cfg, 16)
    agents = [
        _Recorder("zero"),
        *make_controller_agents(["lqr-rigid"], env.params),
        _Recorder("z2"),
    ]
    trajs = compare(agents, cfg, episodes=16, seed=7)
    for tr in trajs[1:]:
        assert np.array_equal(tr.initial_state, trajs[0].initial_state)
    assert np.array_equal(agents[0].seen, agents[2].seen)
    assert np.array_equal(agents[0].seen, trajs[0].initial_state)
    other = rollout(_Recorder("z"), cfg, episodes=16, seed=8)
    assert not np.array_equal(other.initial_state, trajs[0].initial_state)


def test_rollout_freezes_finished_episodes():
    cfg = load_task_config("hover", episode_s=3.0)
    falling = np.arange(8) % 2 == 0  # minimum thrust: these hit the ground early
    tr = rollout(_Recorder("mixed", np.where(falling, -1.0, 0.0)), cfg, episodes=8, seed=0)
    assert tr.position.shape[1:] == (8, 3) and tr.actions.shape[1:] == (8, 4)
    assert np.all(tr.length[falling] < cfg.max_steps)
    assert set(tr.reason[falling]) == {"ground"}
    assert tr.position.shape[0] == cfg.max_steps + 1  # the others ran to the time limit
    for i in np.flatnonzero(falling):  # frozen after the end
        k = tr.length[i]
        assert np.all(tr.position[k:, i] == tr.position[k, i])
        assert tr.position[k, i, 2] > 0.0  # below the ground (z down)
    ep = episode_metrics(tr)
    assert ep["crashed"][falling].all() and not ep["success"][falling].any()
    assert np.isnan(ep["settling_time_s"][falling]).all()
    np.testing.assert_array_equal(ep["episode_s"], tr.length * cfg.dt)


# --------------------------------------------------------------------------- metrics
def _synthetic(err, dt=0.1, length=None, target=(0.0, 0.0, -2.0), actions=None):
    """Trajectories whose position error is ``err`` (T+1, N, 3)."""
    err = np.asarray(err, dtype=float)
    t1, n = err.shape[:2]
    tgt = np.broadcast_to(np.asarray(target), err.shape).copy()
    acts = np.zeros((t1 - 1, n, 4)) if actions is None else actions
    length = np.full(n, t1 - 1) if length is None else np.asarray(length)
    return Trajectories(
        agent="syn",
        task="hover",
        dt=dt,
        position=tgt + err,
        target=tgt,
        attitude=np.zeros((t1, n, 3)),
        velocity=np.zeros((t1, n, 3)),
        actions=acts,
        rotor_commands=np.full((t1 - 1, n, 4), 150.0),
        length=length,
        reason=np.array(["time_limit"] * n),
        success=np.ones(n, bool),
        final_error_m=np.linalg.norm(err[length, np.arange(n)], axis=-1),
        returns=np.zeros(n),
        initial_state=np.zeros((n, 16)),
        hover_command=150.0,
        success_radius_m=0.1,
    )


def test_exponential_decay_settling_and_rms():
    dt, tau, e0 = 0.01, 0.5, 1.0
    t = np.arange(1001) * dt
    e = e0 * np.exp(-t / tau)
    err = np.zeros((t.size, 1, 3))
    err[:, 0, 0] = e
    ep = episode_metrics(_synthetic(err, dt=dt), settle_tol_m=0.1)
    # e < 0.1 from t = tau ln(10) on, sampled at dt
    expected = math.ceil(tau * math.log(10) / dt - 1e-9) * dt
    assert ep["settling_time_s"][0] == pytest.approx(expected, abs=1e-9)
    rms = math.sqrt(np.mean(e**2))
    assert ep["rms_error_m"][0] == pytest.approx(rms, rel=1e-12)
    # continuous limit: sqrt(e0^2 tau / (2 T))
    assert rms == pytest.approx(math.sqrt(tau / (2 * t[-1])), rel=0.02)
    assert ep["overshoot_m"][0] == 0.0 and ep["overshoot_pct"][0] == 0.0
    assert ep["final_error_m"][0] == pytest.approx(e[-1])


def test_settling_nan_when_not_settled_and_zero_when_always_inside():
    err = np.zeros((11, 3, 3))
    err[:, 0, 2] = 0.05  # always inside
    err[:, 1, 2] = np.linspace(1, 0.2, 11)  # never inside
    err[:, 2, 2] = np.r_[np.ones(5), np.zeros(5), 1.0]  # leaves again at the end
    st = episode_metrics(_synthetic(err), settle_tol_m=0.1)["settling_time_s"]
    assert st[0] == 0.0 and np.isnan(st[1]) and np.isnan(st[2])
    # only samples inside the episode count: end the third episode at step 9
    st = M.settling_time(np.linalg.norm(err, axis=-1), np.array([10, 10, 9]), 0.1, 0.1)
    assert st[2] == pytest.approx(0.5)


def test_known_overshoot_along_initial_direction_and_per_axis():
    dt = 0.01
    t = np.arange(801) * dt
    zeta, wn = 0.3, 4.0
    wd = wn * math.sqrt(1 - zeta**2)
    phi = math.atan2(zeta, math.sqrt(1 - zeta**2))
    # step response of a 2nd-order system from 1 to 0: overshoot exp(-pi zeta / sqrt(1-z^2))
    s = np.exp(-zeta * wn * t) * np.cos(wd * t - phi) / math.cos(phi)
    direction = np.array([3.0, 0.0, -4.0]) / 5.0
    err = (2.0 * s)[:, None, None] * direction[None, None, :]
    ep = episode_metrics(_synthetic(err, dt=dt))
    expected = math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2))
    assert ep["overshoot_pct"][0] == pytest.approx(100 * expected, rel=1e-3)
    assert ep["overshoot_m"][0] == pytest.approx(2.0 * expected, rel=1e-3)
    assert ep["overshoot_x_m"][0] == pytest.approx(2.0 * 0.6 * expected, rel=1e-3)
    assert ep["overshoot_z_m"][0] == pytest.approx(2.0 * 0.8 * expected, rel=1e-3)
    assert np.isnan(ep["overshoot_y_m"][0])  # starts within 1 cm


def test_effort_smoothness_and_tilt():
    n_steps = 10
    acts = np.zeros((n_steps, 1, 4))
    acts[:, 0, 0] = np.tile([0.5, -0.5], n_steps // 2)
    tr = _synthetic(np.zeros((n_steps + 1, 1, 3)) + 0.01, actions=acts)
    tr.attitude[3, 0] = [0.3, 0.4, 1.0]
    ep = episode_metrics(tr)
    assert ep["effort"][0] == pytest.approx(0.25)
    assert ep["smoothness"][0] == pytest.approx(1.0)
    assert ep["max_tilt_deg"][0] == pytest.approx(
        math.degrees(math.acos(math.cos(0.3) * math.cos(0.4)))
    )


# --------------------------------------------------------------------------- CLI
def test_cli_lqr_hover_100_episodes(tmp_path, capsys):
    out = tmp_path / "lqr"
    assert main(["--controller", "lqr", "--episodes", "100", "--seed", "0", "--out", str(out)]) == 0
    table = capsys.readouterr().out
    assert "lqr-rigid" in table and "lqr-lag" in table
    doc = json.loads((out / "metrics.json").read_text())
    rows = {r["agent"]: r for r in doc["rows"]}
    assert set(rows) == {"lqr-rigid", "lqr-lag"}
    for row in rows.values():
        assert row["episodes"] == 100
        assert row["success_rate"] >= 0.99, row
        assert row["crash_rate"] == 0.0
        assert row["design_model"] == "nominal" and row["observes"] == "observation"
        for key in ROW_FIELDS:
            assert key in row
    csv_rows = _read_csv(out / "metrics.csv")
    assert [r["agent"] for r in csv_rows] == ["lqr-rigid", "lqr-lag"]
    assert "reason_time_limit" in csv_rows[0]
    for png in PNGS:
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(out.glob(".*.tmp"))


def test_cli_policy_and_lqr(run_dir, tmp_path, capsys):
    out = tmp_path / "ppo"
    argv = [
        "--policy",
        str(run_dir),
        "--controller",
        "lqr-lag",
        "--episodes",
        "8",
        "--out",
        str(out),
        "--save-trajectories",
    ]
    assert main(argv) == 0
    doc = json.loads((out / "metrics.json").read_text())
    assert [r["agent"] for r in doc["rows"]] == ["ppo-tiny_ppo", "lqr-lag"]
    assert doc["config"]["episode_s"] == 2.0  # the run's config.yaml
    assert doc["rows"][0]["kind"] == "ppo" and doc["rows"][0]["episodes"] == 8
    for png in PNGS:
        assert (out / png).is_file()
    data = np.load(out / "trajectories.npz")
    assert data["ppo-tiny_ppo/position"].shape[1:] == (8, 3)
    np.testing.assert_array_equal(data["ppo-tiny_ppo/initial_state"], data["lqr-lag/initial_state"])
    assert (
        main(
            [
                "--policy",
                str(run_dir / "best"),
                "--episodes",
                "2",
                "--no-plots",
                "--out",
                str(tmp_path / "best"),
            ]
        )
        == 0
    )
    assert "ppo-tiny_ppo-best" in capsys.readouterr().out


def test_cli_mass_sweep_one_row_per_agent_and_value(tmp_path):
    out = tmp_path / "sweep"
    common = [
        "--controller",
        "lqr",
        "--episodes",
        "4",
        "--sweep",
        "mass=1.0,1.3",
        "--set",
        "episode_s=6",
    ]
    assert main([*common, "--out", str(out), "--samples", "2"]) == 0
    rows = json.loads((out / "metrics.json").read_text())["rows"]
    keys = [(r["agent"], r["cell"]["mass"]) for r in rows]
    assert sorted(keys) == sorted((a, v) for a in ("lqr-rigid", "lqr-lag") for v in (1.0, 1.3))
    assert len(_read_csv(out / "metrics.csv")) == 4
    assert (out / "sweep.png").is_file() and (out / "mass=1.3" / "summary.png").is_file()
    # Nominal design on a heavier plant: the missing trim thrust shows as a height offset.
    err = {(r["agent"], r["cell"]["mass"]): r["final_error_median_m"] for r in rows}
    assert err[("lqr-rigid", 1.3)] > 0.5 > 10 * err[("lqr-rigid", 1.0)]
    # --retune (alias --lqr-retune) designs on the changed plant, an oracle so named
    out2 = tmp_path / "retune"
    assert main([*common, "--out", str(out2), "--lqr-retune", "--no-plots"]) == 0
    rows2 = json.loads((out2 / "metrics.json").read_text())["rows"]
    assert {r["agent"] for r in rows2} == {"lqr-rigid-retune-oracle", "lqr-lag-retune-oracle"}
    r = next(
        r for r in rows2 if r["agent"] == "lqr-rigid-retune-oracle" and r["cell"]["mass"] == 1.3
    )
    assert r["design_model"] == "cell_plant" and r["oracle"] is True
    assert r["final_error_median_m"] < 0.5 * err[("lqr-rigid", 1.3)]


def test_parse_axis_forms():
    s = parse_axis("mass=0.7,1.0,1.3")
    assert (s.kind, s.values) == ("scale", (0.7, 1.0, 1.3))
    assert s.changes(0.7) == ({}, {"mass_kg": ("scale", 0.7)})
    s = parse_axis("vehicle.mass_kg=2.0,3.4")
    assert s.kind == "vehicle" and s.changes(2.0)[1] == {"mass_kg": ("abs", 2.0)}
    s = parse_axis("wind.mean_speed_m_s=0,2,4")
    assert s.kind == "task" and s.changes(2) == ({"wind": {"mean_speed_m_s": 2}}, {})
    for bad in (
        "mass",
        "mass=",
        "mass=1,,2",
        "mass=a,b",
        "=1,2",
        "vehicle.wings=1,2",
        "mass=0,1",
        "mass=1,1",
        "control_hz=.inf",
        "episode_s=1,.nan",
    ):
        with pytest.raises(ConfigError):
            parse_axis(bad)


@pytest.mark.parametrize(
    ("argv", "arg"),
    [
        (["--controller", "no-such-controller"], "--controller"),
        (["--policy", "/nonexistent/run"], "--policy"),
        (["--sweep", "mass"], "--sweep"),
        (["--sweep", "mass=1,x"], "--sweep"),
        (["--sweep", "nosuchkey=1,2"], "--sweep"),
        (["--sweep", "vehicle.mass_kg=-1,2"], "--sweep"),
        (["--set", "episode_s"], "--set"),
        (["--set", "wind.nope=1"], "--set"),
        (["--episodes", "0"], "--episodes"),
        (["--config", "/nonexistent.yaml"], "--config"),
    ],
)
def test_cli_bad_arguments_exit_2(argv, arg, tmp_path, capsys):
    assert main([*argv, "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert arg in err, err
    assert not (tmp_path / "x" / "metrics.json").exists()


def test_cli_policy_observation_mismatch_exit_2(run_dir, tmp_path, capsys):
    argv = ["--policy", str(run_dir), "--set", "observation.imu=true", "--out", str(tmp_path)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "--policy" in err and "observes shape" in err


# --------------------------------------------------------------------------- CLI, user mistakes
# Issue 8: through the real console script, each a user mistake -> one line, exit 2, no rollout.
CLI = str(Path(sys.executable).with_name("quadgym-evaluate"))


def _cli(*argv, timeout=120):
    proc = subprocess.run([CLI, *map(str, argv)], capture_output=True, text=True, timeout=timeout)
    assert "Traceback" not in proc.stderr, proc.stderr
    return proc


def _refused(proc, *needles):
    """Exit 2, the error on one line naming ``needles``, and no rollout ran."""
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    last = proc.stderr.strip().splitlines()[-1]
    assert last.startswith("quadgym-evaluate: error:"), proc.stderr
    for needle in needles:
        assert needle in last, last
    assert "episodes in" not in proc.stderr  # no cell was rolled out
    return last


def test_cli_missing_or_corrupt_vecnormalize(run_dir, tmp_path):
    run = tmp_path / "run"
    shutil.copytree(run_dir, run)
    (run / "vecnormalize.pkl").unlink()
    out = tmp_path / "out"
    _refused(_cli("--policy", run, "--out", out), "--policy", "vecnormalize.pkl", "missing")
    assert not out.exists()
    argv = [
        "--policy",
        str(run),
        "--out",
        str(out),
        "--allow-unnormalized",
        "--episodes",
        "2",
        "--no-plots",
        "--set",
        "episode_s=0.2",
    ]
    assert main(argv) == 0  # in-process: one torch start-up less
    (run / "vecnormalize.pkl").write_bytes(b"\x80\x04not a pickle at all")
    last = _refused(_cli("--policy", run, "--out", out), "--policy", "vecnormalize.pkl", "corrupt")
    assert "cannot load the model" not in last


def test_cli_config_paths_must_exist_and_be_valid_yaml(tmp_path):
    _refused(_cli("--config", "/nope/hover.yaml"), "--config", "/nope/hover.yaml", "not exist")
    bad = tmp_path / "bad.yaml"
    bad.write_text("episode_s: [1\n  wind: {")
    _refused(_cli("--config", bad), "--config", "bad.yaml")
    _refused(_cli("--lqr-config", bad), "--lqr-config", "bad.yaml")
    latin1 = tmp_path / "latin1.yaml"
    latin1.write_bytes("episode_s: 2 # caf\xe9\n".encode("latin-1"))
    _refused(_cli("--config", latin1), "--config", "not UTF-8 text")
    _refused(_cli("--lqr-config", "/nope/lqr.yaml"), "--lqr-config", "not exist")


def test_cli_infinite_values_and_bad_numbers(tmp_path):
    _refused(_cli("--sweep", "control_hz=.inf"), "--sweep", "control_hz", "finite")
    _refused(_cli("--grid", "mass=1,.inf"), "--grid", "mass", "finite")
    _refused(_cli("--set", "episode_s=.inf"), "--set", "episode_s", "finite")
    _refused(_cli("--grid", "control_hz=50,1e400"), "--grid", "control_hz: expected a finite")
    proc = _cli("--seed", "-1")
    assert proc.returncode == 2 and "--seed" in proc.stderr and ">= 0" in proc.stderr


@pytest.mark.parametrize(
    ("argv", "needles"),
    [
        (["--set", "control_hz=1e-9"], ("--set", "episode_s", "between 1 and")),
        (["--set", "episode_s=1e308"], ("--set", "episode_s")),
        (["--task", "hover", "--set", "task=waypoint"], ("--set", "contradicts --task hover")),
    ],
)
def test_cli_episode_length_and_task_conflicts_are_refused(argv, needles, tmp_path):
    _refused(_cli(*argv, "--out", tmp_path / "o"), *needles)
    assert not (tmp_path / "o").exists()


def test_cli_huge_episodes_refused_by_memory_estimate(tmp_path):
    last = _refused(_cli("--episodes", "2e8", "--out", tmp_path / "o"), "--episodes", "GB")
    assert "--max-memory-gb" in last
    assert not (tmp_path / "o").exists()


def test_cli_unwritable_out_checked_before_any_rollout(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    _refused(_cli("--out", blocker / "out", "--episodes", "2"), "--out", "is a file")


def test_cli_plot_failure_keeps_metrics_and_table(tmp_path):
    out = tmp_path / "out"
    argv = ["--controller", "lqr-lag", "--episodes", "4", "--set", "episode_s=1", "--out", out]
    env = {**os.environ, "MPLBACKEND": "no-such-backend"}  # every plot fails
    proc = subprocess.run([CLI, *map(str, argv)], capture_output=True, text=True, env=env)
    assert proc.returncode == 1, proc.stderr
    assert "lqr-lag" in proc.stdout and "success" in proc.stdout  # the table was printed
    doc = json.loads((out / "metrics.json").read_text())
    assert doc["complete"] and [r["agent"] for r in doc["rows"]] == ["lqr-lag"]
    assert "plot" in proc.stderr and "metrics" in proc.stderr.splitlines()[-1]


# --------------------------------------------------------------------------- output folders
QUICK = ["--controller", "lqr-lag", "--episodes", "2", "--set", "episode_s=0.5", "--no-plots"]


def test_two_evaluations_started_together_get_their_own_folders(tmp_path):
    """Real processes started in the same second (same stamp) write to different folders."""
    procs = [
        subprocess.Popen([CLI, *QUICK], cwd=tmp_path, stderr=subprocess.PIPE, text=True)
        for _ in range(3)
    ]
    for proc in procs:
        assert proc.wait(timeout=120) == 0, proc.stderr.read()
    folders = sorted((tmp_path / "evals").iterdir())
    assert len(folders) == 3
    for folder in folders:
        doc = json.loads((folder / "metrics.json").read_text())
        assert doc["complete"] and len(doc["rows"]) == 1


def test_reused_out_is_refused_and_overwrite_clears_the_earlier_run(tmp_path):
    out = tmp_path / "o"
    grid = ["--sweep", "mass=0.9,1.1", "--save-trajectories", "--out", out]
    assert _cli(*QUICK, *grid).returncode == 0
    assert (out / "mass=0.9").is_dir()
    before = {p: p.stat().st_mtime_ns for p in out.rglob("*")}
    last = _refused(_cli(*QUICK, "--out", out), "--out", "not empty", "--overwrite")
    assert "is not empty" in last
    assert {p: p.stat().st_mtime_ns for p in out.rglob("*")} == before  # untouched
    assert _cli(*QUICK, "--out", out, "--overwrite").returncode == 0
    assert sorted(p.name for p in out.iterdir()) == ["metrics.csv", "metrics.json"]
    assert json.loads((out / "metrics.json").read_text())["grid"] is None


def test_overwrite_never_clears_a_folder_that_is_no_evaluation(tmp_path):
    (tmp_path / "thesis.tex").write_text("years of work")
    _refused(_cli(*QUICK, "--out", tmp_path, "--overwrite"), "--overwrite", "no metrics.json")
    assert (tmp_path / "thesis.tex").read_text() == "years of work"


def test_cli_output_piped_into_a_reader_that_leaves_loses_nothing(tmp_path):
    # `quadgym-evaluate ... | head -1`: the reader closes the pipe before the table is printed;
    # the evaluation still writes everything and ends normally, quietly.
    read, write = os.pipe()
    os.close(read)
    proc = subprocess.run(
        [
            CLI,
            "--controller",
            "lqr",
            "lqi",
            "--episodes",
            "2",
            "--set",
            "episode_s=0.2",
            "--out",
            str(tmp_path / "o"),
        ],
        stdout=write,
        stderr=subprocess.PIPE,
        text=True,
        timeout=120,
    )
    os.close(write)
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr and "BrokenPipe" not in proc.stderr, proc.stderr
    assert json.loads((tmp_path / "o" / "metrics.json").read_text())["complete"]
    assert (tmp_path / "o" / "summary.png").is_file()  # the plots come after the table


def test_cli_ctrl_c_during_start_up_is_one_line_exit_130(run_dir, tmp_path):
    # A real SIGINT while the command imports torch (deep in start-up), made deterministic:
    # an import hook sends it to the process itself at that moment.
    code = (
        "import os, signal, sys\n"
        "class CtrlC:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name == 'torch':\n"
        "            sys.meta_path.remove(self)\n"
        "            os.kill(os.getpid(), signal.SIGINT)\n"
        "sys.meta_path.insert(0, CtrlC())\n"
        "sys.argv[0] = 'quadgym-evaluate'\n"
        "from quadgym.cli.evaluate import main\n"
        "sys.exit(main())\n"
    )
    args = ["--policy", str(run_dir), "--out", str(tmp_path / "o")]
    run = subprocess.run(
        [sys.executable, "-c", code, *args], capture_output=True, text=True, timeout=120
    )
    assert run.returncode == 130, run.stderr
    assert run.stderr.strip() == "quadgym-evaluate: interrupted (SIGINT)"
    assert not (tmp_path / "o" / "metrics.json").exists()


# --------------------------------------------------------------------------- control period
def test_lqi_ff_integrates_at_the_control_period_it_flies_at():
    """lqi-ff took dt = 0.02 s whatever the rate; now its LQI gets the env's period, and the
    period check sees through the feedforward wrapper."""
    env = QuadVectorEnv(2, task="track", control_hz=100.0)
    (agent,) = make_controller_agents(["lqi-ff"], env.params, dt=env.dt)
    assert agent.controller.controller.dt == 0.01
    agent.check(env)
    (wrong,) = make_controller_agents(["lqi-ff"], env.params)  # the 50 Hz default
    with pytest.raises(ValueError, match=r"built for dt = 0\.02 s but the env steps 0\.01 s"):
        wrong.check(env)


@pytest.mark.parametrize("hz", [50, 100])
def test_cli_lqi_ff_tracks_at_50_and_100_hz(hz, tmp_path):
    out = tmp_path / "o"
    argv = ["--task", "track", "--controller", "lqi-ff", "--episodes", "4", "--no-plots"]
    proc = _cli(*argv, "--set", f"control_hz={hz}", "episode_s=8", "--out", out, timeout=300)
    assert proc.returncode == 0, proc.stderr
    (row,) = json.loads((out / "metrics.json").read_text())["rows"]
    assert row["crash_rate"] == 0 and row["tracking_rms_mean_m"] < 0.10
