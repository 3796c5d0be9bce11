"""quadgym-export: the ONNX graph equals SB3's deterministic policy; it flies without torch/SB3."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import onnx
import pytest
from export_runs import edit_model, push_actions_out, rollout_observations

from quadgym.cli.export import main
from quadgym.envs import QuadVectorEnv, load_task_config
from quadgym.evaluation import PPOAgent, rollout
from quadgym.evaluation.agents import ObsNormalizer
from quadgym.export import OnnxPolicy, export_policy, sidecar_path
from quadgym.training import load_train_config, train

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "fly_onnx.py"
# Short episodes and a wide success radius: the tiny policy then ends episodes in every way
# (success, time limit outside the radius, crashes), so equal outcomes mean something.
FLIGHT = ["episode_s=1.5", "termination.success_radius_m=1.2"]
BLOCK_AND_RUN = """
import runpy, sys
class Blocker:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in ("torch", "stable_baselines3"):
            raise ImportError(f"{name} is blocked: the ONNX runner must not need it")
sys.meta_path.insert(0, Blocker())
sys.argv = sys.argv[1:]
runpy.run_path(sys.argv[0], run_name="__main__")
assert not any(m.split(".")[0] in ("torch", "stable_baselines3") for m in sys.modules)
"""


@pytest.fixture(scope="module")
def exported(hover_run, tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("onnx") / "policy.onnx"
    export_policy(hover_run, path)
    return path


def test_onnx_equals_sb3_predict_on_1000_rollout_observations(hover_run, exported):
    agent = PPOAgent.from_run(hover_run)
    obs = rollout_observations(agent)
    assert obs.shape == (1000, 26)
    expected, _ = agent.model.predict(agent.normalizer(obs), deterministic=True)
    got = OnnxPolicy(exported).act(obs)
    assert got.dtype == np.float32 and got.shape == (1000, 4)
    assert np.max(np.abs(got - expected)) <= 1e-5
    # The normalization really is inside the graph: without it SB3 acts differently.
    unnormalized, _ = agent.model.predict(obs, deterministic=True)
    assert np.max(np.abs(got - unnormalized)) > 1e-2
    single = OnnxPolicy(exported).act(obs[0])
    np.testing.assert_array_equal(single, got[0])


def test_action_clipping_is_in_the_graph(hover_run, tmp_path):
    """A policy whose mean actions leave [-1, 1]: the graph clips like SB3's predict."""
    import torch

    run = edit_model(hover_run, push_actions_out, copy_to=tmp_path / "run")
    export_policy(run, tmp_path / "p.onnx", verify_samples=64)
    agent = PPOAgent.from_run(run)
    obs = rollout_observations(agent, n_envs=20, steps=5)
    expected, _ = agent.model.predict(agent.normalizer(obs), deterministic=True)
    got = OnnxPolicy(tmp_path / "p.onnx").act(obs)
    with torch.no_grad():
        dist = agent.model.policy.get_distribution(torch.as_tensor(agent.normalizer(obs)))
        raw = dist.distribution.mean.numpy()
    assert raw[:, 0].min() > 1.0 and raw[:, 1].max() < -1.0
    assert np.all(got[:, 0] == 1.0) and np.all(got[:, 1] == -1.0)
    assert np.max(np.abs(got - expected)) <= 1e-5


def test_graph_and_sidecar_describe_the_policy(hover_run, exported):
    model = onnx.load(str(exported))
    onnx.checker.check_model(model, full_check=True)
    (inp,), (out,) = model.graph.input, model.graph.output
    assert (inp.name, out.name) == ("obs", "actions")
    assert inp.type.tensor_type.shape.dim[0].dim_param == "batch"
    assert inp.type.tensor_type.shape.dim[1].dim_value == 26

    side = json.loads(sidecar_path(exported).read_text())
    agent = PPOAgent.from_run(hover_run)
    env = QuadVectorEnv(1, config=agent.task_config)
    assert side["observation"]["names"] == env.observation_names
    assert side["input"] == {"name": "obs", "shape": ["batch", 26], "dtype": "float32"}
    assert side["control_hz"] == env.cfg.control_hz == 50.0
    assert side["quadgym_version"] == __import__("quadgym").__version__
    norm = ObsNormalizer.from_pickle(hover_run / "vecnormalize.pkl")
    np.testing.assert_array_equal(side["normalization"]["mean"], norm.mean)
    np.testing.assert_array_equal(side["normalization"]["var"], norm.var)
    assert side["normalization"]["epsilon"] == norm.epsilon
    assert side["normalization"]["clip_obs"] == norm.clip_obs == 10.0
    # The documented action mapping reproduces the env's own rotor commands.
    act = side["action"]
    assert act["mode"] == "rotor"
    a = np.array([[-1.0, -0.3, 0.2, 1.0]])
    expected = env.action_to_rotor_command(a.T).T
    mapped = act["hover_command_rad_s"] + act["command_scale_rad_s"] * a
    np.testing.assert_allclose(mapped, expected, rtol=1e-12)
    assert side["vehicle"]["mass_kg"] == env.params.mass_kg
    assert side["vehicle"]["omega_hover_cmd_rad_s"] == env.params.omega_hover_cmd_rad_s
    assert load_task_config(config=side["env_config"]) == env.cfg


def test_onnx_flies_like_sb3_without_torch_or_sb3(hover_run, exported, tmp_path):
    """examples/fly_onnx.py in a subprocess where importing torch or SB3 raises ImportError."""
    out = tmp_path / "fly.npz"
    cmd = [
        sys.executable,
        "-c",
        BLOCK_AND_RUN,
        str(EXAMPLE),
        str(exported),
        "--episodes",
        "64",
        "--seed",
        "5",
        "--set",
        *FLIGHT,
        "--save",
        str(out),
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "success" in proc.stdout
    onnx_run = np.load(out)

    agent = PPOAgent.from_run(hover_run)
    cfg = load_task_config(
        config=agent.run_config["env"], episode_s=1.5, termination={"success_radius_m": 1.2}
    )
    ref = rollout(agent, cfg, episodes=64, seed=5)
    assert 0 < ref.success.sum() < 64 and (ref.reason != "time_limit").any()
    np.testing.assert_array_equal(onnx_run["success"], ref.success)
    np.testing.assert_array_equal(onnx_run["reason"], ref.reason)
    np.testing.assert_array_equal(onnx_run["length"], ref.length)
    mask = ref.action_mask()
    T = onnx_run["actions"].shape[0]
    assert T == ref.actions.shape[0]
    assert np.max(np.abs(onnx_run["actions"] - ref.actions)[mask]) <= 1e-5


def test_onnx_policy_is_an_agent_for_rollout(exported, hover_run):
    agent = PPOAgent.from_run(hover_run)
    cfg = load_task_config(config=agent.run_config["env"], episode_s=0.5)
    a, b = rollout(agent, cfg, 8, seed=1), rollout(OnnxPolicy(exported), cfg, 8, seed=1)
    np.testing.assert_allclose(a.position, b.position, atol=1e-6)
    with pytest.raises(ValueError, match="observation layout"):
        OnnxPolicy(exported).check(QuadVectorEnv(1, observation={"attitude": "quaternion"}))
    with pytest.raises(ValueError, match="action_mode='rotor'"):
        OnnxPolicy(exported).check(QuadVectorEnv(1, action_mode="wrench"))


def test_onnx_policy_rejects_bad_input(exported, tmp_path):
    policy = OnnxPolicy(exported)
    with pytest.raises(ValueError, match=r"shape \(26,\) or \(N, 26\)"):
        policy.act(np.zeros((3, 25), np.float32))
    bad = np.zeros((2, 26), np.float32)
    bad[1, 3] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        policy.act(bad)
    with pytest.raises(FileNotFoundError, match="does not exist"):
        OnnxPolicy(tmp_path / "missing.onnx")
    lone = tmp_path / "lone.onnx"
    lone.write_bytes(exported.read_bytes())
    with pytest.raises(FileNotFoundError, match=r"sidecar .*lone\.json"):
        OnnxPolicy(lone)
    side = json.loads(sidecar_path(exported).read_text())
    side["onnx_sha256"] = "0" * 64
    sidecar_path(lone).write_text(json.dumps(side))
    with pytest.raises(ValueError, match="another graph"):
        OnnxPolicy(lone)


def test_cli_best_and_module_dispatch(hover_run, tmp_path, capsys):
    from quadgym.__main__ import main as module_main

    out = tmp_path / "deploy" / "best.onnx"
    assert main([str(hover_run), "--best", "--out", str(out), "--verify-samples", "64"]) == 0
    assert "onnxruntime matches SB3" in capsys.readouterr().out
    side = json.loads((tmp_path / "deploy" / "best.json").read_text())
    assert side["source"]["best"] is True
    assert side["source"]["model"].endswith("best_model.zip")
    out2 = tmp_path / "m.onnx"
    assert module_main(["export", str(hover_run), "--out", str(out2), "--quiet"]) == 0
    assert OnnxPolicy(out2).act(np.zeros(26)).shape == (4,)


@pytest.mark.parametrize(
    "case, message",
    [
        ("no_model", "RUN: no model.zip in run directory"),
        ("no_best", "RUN: no best/ directory"),
        ("missing_run", "RUN: run directory .* does not exist"),
        ("no_config", "RUN: .*no config.yaml"),
        ("out_parent_is_file", "--out: .*is not a directory"),
        ("out_suffix", "--out: .*must end in .onnx"),
        ("out_unwritable", "--out: '/proc/quadgym-policy.onnx': cannot write"),
    ],
)
def test_cli_errors_exit_2_and_write_nothing(case, message, hover_run, tmp_path, capsys):
    import shutil

    run, out, extra = str(hover_run), tmp_path / "out" / "policy.onnx", []
    if case == "no_model":
        (tmp_path / "empty").mkdir()
        run = str(tmp_path / "empty")
    elif case == "no_best":
        shutil.copytree(hover_run, tmp_path / "nobest", ignore=shutil.ignore_patterns("best"))
        run, extra = str(tmp_path / "nobest"), ["--best"]
    elif case == "missing_run":
        run = str(tmp_path / "nowhere")
    elif case == "no_config":
        shutil.copytree(hover_run, tmp_path / "nocfg", ignore=shutil.ignore_patterns("config*"))
        run = str(tmp_path / "nocfg")
    elif case == "out_parent_is_file":
        (tmp_path / "out").write_text("a file, not a directory")
    elif case == "out_suffix":
        out = out.with_suffix(".bin")
    elif case == "out_unwritable":  # found only when writing, after the export work
        out = Path("/proc/quadgym-policy.onnx")
    before = sorted(p for p in tmp_path.rglob("*"))
    assert main([run, "--out", str(out), *extra]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("quadgym-export: error: ")
    assert re.search(message, err), err
    assert sorted(p for p in tmp_path.rglob("*")) == before


def test_cli_usage_errors(capsys):
    assert main([]) == 2  # RUN and --out are required
    assert "required" in capsys.readouterr().err
    assert main(["run", "--out", "p.onnx", "--opset", "0"]) == 2
    assert "--opset" in capsys.readouterr().err


def test_wrench_mode_sidecar_mapping_reproduces_the_env(tmp_path):
    """The sidecar's wrench formula gives the wrench the env's rotor commands produce."""
    from quadgym.dynamics import mix

    cfg = load_train_config(
        "hover_ppo",
        [
            "env.action_mode=wrench",
            "train.num_envs=4",
            "ppo.n_steps=16",
            "ppo.batch_size=64",
            "ppo.n_epochs=1",
            "train.total_timesteps=64",
            "train.eval_freq=0",
            "train.checkpoint_freq=0",
            "train.tensorboard=false",
            "train.eval_episodes=2",
        ],
    )
    train(cfg, run_dir=tmp_path / "run", progress_bar=False, log=None)
    result = export_policy(tmp_path / "run", tmp_path / "w.onnx", verify_samples=32)
    act = result.sidecar["action"]
    assert act["mode"] == "wrench" and OnnxPolicy(tmp_path / "w.onnx").action_mode == "wrench"
    env = QuadVectorEnv(1, config=cfg.env)
    a = np.array([[0.05, -0.1, 0.08, 0.2]])  # inside the rotor limits: no saturation
    omega = env.action_to_rotor_command(a.T).T * env.params.motor_gain  # steady rotor speeds
    wrench = mix(omega, env.params)
    expected = np.array([act["hover_thrust_N"], 0, 0, 0]) + np.array(act["wrench_scale"]) * a
    np.testing.assert_allclose(wrench, expected, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        ([], "policy: required"),
        (["nope.onnx"], "does not exist"),
        (["EXPORTED", "--episodes", "0"], "--episodes"),
        (["EXPORTED", "--set", "wind.bogus=1"], "wind.bogus"),
        (["EXPORTED", "--set", "episode_s"], "key=value"),
    ],
)
def test_example_user_mistakes_are_one_line_exit_2(exported, args, needle, tmp_path):
    argv = [str(exported) if a == "EXPORTED" else a for a in args]
    proc = subprocess.run(
        [sys.executable, str(EXAMPLE), *argv], capture_output=True, text=True, cwd=tmp_path
    )
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("fly_onnx.py: "), proc.stderr
    assert needle in lines[0]
