"""quadgym-train: config checks, the run-directory contract, resume, interrupt (tiny runs)."""

from __future__ import annotations

import dataclasses
import itertools
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml
from setups import RUN_FILES

import quadgym  # registers the env ids
from quadgym.__main__ import main as module_main
from quadgym.cli.train import main
from quadgym.config import ConfigError
from quadgym.dynamics import QuadrotorParams
from quadgym.envs.sb3 import SB3VecEnv
from quadgym.tasks.config import TaskConfig
from quadgym.training import (
    build_train_config,
    latest_model,
    load_train_config,
    resume_config,
    saved_num_timesteps,
    train,
)

TINY = [
    "--set",
    "train.num_envs=8",
    "--set",
    "ppo.n_steps=16",
    "--set",
    "ppo.batch_size=64",
    "--set",
    "ppo.n_epochs=1",
    "--set",
    "train.eval_freq=128",
    "--set",
    "train.eval_episodes=4",
    "--set",
    "train.checkpoint_freq=128",
    "--set",
    "env.episode_s=1.0",
    "--set",
    "ppo.policy_kwargs.net_arch=[16]",
    "--total-timesteps",
    "256",
    "--no-progress",
]
NO_TB = ["--set", "train.tensorboard=false"]
TINY_SETS = [v for k, v in itertools.pairwise(TINY) if k == "--set"]


@pytest.fixture(scope="module")
def first_run(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("runs")
    assert main([*TINY, "--set", f"train.run_root={root}", "--seed", "3"]) == 0
    (run,) = list(root.iterdir())
    return run


def test_run_dir_holds_the_contract_files(first_run):
    assert re.fullmatch(r"hover__ppo__3__\d{8}-\d{6}", first_run.name)
    for name in RUN_FILES:
        assert (first_run / name).exists(), name
    ckpts = sorted(p.name for p in (first_run / "checkpoints").iterdir())
    assert "rl_model_128_steps.zip" in ckpts and "rl_model_vecnormalize_128_steps.pkl" in ckpts
    assert list((first_run / "tb").iterdir()), "no TensorBoard logs"
    assert not list(first_run.rglob("*.tmp")), "temp files left behind"


def test_saved_model_and_stats_load(first_run):
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    model = PPO.load(first_run / "model.zip", device="cpu")
    assert model.num_timesteps == 256
    for vn_path in (first_run / "vecnormalize.pkl", first_run / "best" / "vecnormalize.pkl"):
        vn = VecNormalize.load(str(vn_path), SB3VecEnv(num_envs=2, task="hover"))
        assert vn.obs_rms.mean.shape == model.observation_space.shape
        obs = vn.reset()
        action, _ = model.predict(obs, deterministic=True)
        assert action.shape == (2, 4)
    PPO.load(first_run / "best" / "best_model.zip", device="cpu")


def test_summary_and_config_are_complete(first_run):
    s = json.loads((first_run / "summary.json").read_text())
    assert s["timesteps"] == 256 and s["interrupted"] is False
    assert s["wall_time_s"] > 0 and s["steps_per_s"] > 0
    fe = s["final_eval"]
    assert fe["episodes"] == 4
    for key in ("success_rate", "final_error_mean_m", "mean_reward"):
        assert isinstance(fe[key], float)
    assert [e["timesteps"] for e in s["evaluations"]] == [128, 256]
    assert s["best"] in s["evaluations"]
    assert saved_num_timesteps(first_run / "best" / "best_model.zip") == s["best"]["timesteps"]
    assert json.loads((first_run / "evaluations.json").read_text()) == {
        "evaluations": s["evaluations"]
    }

    data = yaml.safe_load((first_run / "config.yaml").read_text())
    assert set(data) == {"env", "ppo", "train", "vehicle"}
    assert set(data["env"]) == {f.name for f in dataclasses.fields(TaskConfig)}  # fully expanded
    assert set(data["vehicle"]) == {f.name for f in dataclasses.fields(QuadrotorParams)}
    assert data["ppo"]["n_steps"] == 16 and data["train"]["seed"] == 3
    assert data["env"]["episode_s"] == 1.0
    assert build_train_config(data) == load_train_config(first_run / "config.yaml")


def test_resume_continues_the_step_count(first_run, tmp_path):
    run = tmp_path / "run"
    shutil.copytree(first_run, run)
    assert main(["--resume", str(run), "--total-timesteps", "512", "--no-progress"]) == 0
    s = json.loads((run / "summary.json").read_text())
    assert s["resumed_from_timesteps"] == 256
    assert s["timesteps"] == 512 == saved_num_timesteps(run / "model.zip")
    assert [e["timesteps"] for e in s["evaluations"]] == [128, 256, 384, 512]
    assert s["best"] in s["evaluations"]
    assert saved_num_timesteps(run / "best" / "best_model.zip") == s["best"]["timesteps"]
    assert (
        s["wall_time_s"] >= s["evaluations"][-1]["wall_time_s"] > s["evaluations"][1]["wall_time_s"]
    )
    assert (run / "checkpoints" / "rl_model_512_steps.zip").is_file()
    assert len(list((run / "tb").iterdir())) == 1  # same TensorBoard run continued


def test_latest_model_prefers_the_newest(first_run, tmp_path):
    run = tmp_path / "run"
    shutil.copytree(first_run, run)
    zp, vn, steps = latest_model(run)
    assert (zp.name, vn.name, steps) == ("model.zip", "vecnormalize.pkl", 256)
    (run / "model.zip").unlink()  # e.g. killed before the final save
    zp, vn, steps = latest_model(run)
    assert (zp.name, vn.name, steps) == (
        "rl_model_256_steps.zip",
        "rl_model_vecnormalize_256_steps.pkl",
        256,
    )


def test_resume_refuses_env_and_ppo_changes(first_run):
    with pytest.raises(ConfigError, match=r"ppo\.n_steps"):
        resume_config(first_run, {"ppo": {"n_steps": 32}})
    cfg = resume_config(first_run, {"train": {"total_timesteps": 1000}})
    assert cfg.train.total_timesteps == 1000 and cfg.ppo.n_steps == 16


@pytest.mark.parametrize(
    ("args", "key"),
    [
        (["--set", "ppo.n_stepz=3"], "ppo.n_stepz"),
        (["--set", "bogus.x=1"], "bogus"),
        (["--set", "ppo.batch_size=7"], "ppo.batch_size"),
        (["--set", "ppo.learning_rate=-1"], "ppo.learning_rate"),
        (
            ["--set", "ppo.policy_kwargs.activation_fn=sigmoidish"],
            "ppo.policy_kwargs.activation_fn",
        ),
        (["--set", "env.reward.alive=-1"], "env.reward.alive"),
        (["--set", "env.rewardz.alive=1"], "env.rewardz"),
        (["--set", "train.num_envs=0"], "train.num_envs"),
        (["--set", "train.eval_episodes=many"], "train.eval_episodes"),
        (["--set", "ppo.n_steps=1e12"], "ppo.n_steps"),  # more memory than the machine has
        (["--set", "train.num_envs=1e10"], "ppo.n_steps x train.num_envs"),
        (["--set", "env.episode_s=1e308"], "env.episode_s"),
        (["--set", "env.control_hz=1e-9"], "env.episode_s"),  # less than one control step
        (["--set", "vehicle.mass_kg=0"], "mass_kg"),
    ],
)
def test_bad_config_fails_before_any_run_dir(args, key, tmp_path, capsys):
    root = tmp_path / "runs"
    assert main([*args, "--set", f"train.run_root={root}", "--no-progress"]) == 2
    assert key in capsys.readouterr().err
    assert not root.exists()


def test_init_from_starts_with_the_source_policy_and_statistics(first_run, tmp_path):
    """train.init_from: the new run's policy begins as the source's (a learning rate of 1e-12
    leaves it there) and its normalization continues the source's counts."""
    import pickle

    from stable_baselines3 import PPO

    out = tmp_path / "warm"
    args = [*TINY, "--set", f"train.init_from={first_run}", "--set", "ppo.learning_rate=1e-12"]
    assert main([*args, "--run-dir", str(out), "--seed", "9"]) == 0
    source, warm = (PPO.load(str(d / "model.zip")).policy.state_dict() for d in (first_run, out))
    assert source.keys() == warm.keys()
    for name in source:
        assert np.allclose(source[name], warm[name], atol=1e-9), name
    fresh = tmp_path / "fresh"
    assert main([*args[:-4], "--set", "ppo.learning_rate=1e-12", "--run-dir", str(fresh)]) == 0
    far = PPO.load(str(fresh / "model.zip")).policy.state_dict()
    assert not all(np.allclose(source[k], far[k], atol=1e-3) for k in source)
    counts = [
        pickle.loads((d / "vecnormalize.pkl").read_bytes()).obs_rms.count for d in (first_run, out)
    ]
    assert counts[1] >= counts[0] + 256  # the source's samples, then this run's 256 steps
    config = yaml.safe_load((out / "config.yaml").read_text())
    assert config["train"]["init_from"] == str(first_run)
    # A run killed before its first save resumes from scratch: from the source again.
    for saved in ("model.zip", "vecnormalize.pkl", "checkpoints", "best", "summary.json"):
        path = out / saved
        shutil.rmtree(path) if path.is_dir() else path.unlink()
    assert main(["--resume", str(out), "--total-timesteps", "256", "--no-progress"]) == 0
    again = PPO.load(str(out / "model.zip")).policy.state_dict()
    for name in source:
        assert np.allclose(source[name], again[name], atol=1e-9), name


@pytest.mark.parametrize(
    "change, message",
    [
        (
            ["--set", "ppo.policy_kwargs.net_arch=[32]"],
            "train.init_from must be a policy of this run's network",
        ),
        (["--set", "env.observation.previous_action=false"], "observation shape"),
    ],
)
def test_init_from_a_policy_that_does_not_fit_fails_before_any_run_dir(
    first_run, change, message, tmp_path, capsys
):
    root = tmp_path / "runs"
    args = [*TINY, *change, "--set", f"train.init_from={first_run}"]
    assert main([*args, "--set", f"train.run_root={root}"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]
    assert not root.exists()
    assert (
        main(
            [
                *TINY,
                "--set",
                f"train.init_from={tmp_path / 'nope'}",
                "--set",
                f"train.run_root={root}",
            ]
        )
        == 2
    )
    assert "train.init_from: run directory" in capsys.readouterr().err
    assert not root.exists()


def test_a_cuda_device_that_is_not_there_is_refused(tmp_path, capsys):
    """SB3 would fall back to the CPU without a word."""
    import torch

    if torch.cuda.is_available():
        pytest.skip("this machine has CUDA: nothing to refuse")
    root = tmp_path / "runs"
    assert main(["--set", "train.device=cuda", f"train.run_root={root}", "--no-progress"]) == 2
    assert "train.device: cuda is not available here" in capsys.readouterr().err
    assert not root.exists()


def test_unknown_top_level_key_in_a_config_file(tmp_path):
    path = tmp_path / "cfg.yaml"
    path.write_text("env: {task: hover}\nppo: {n_steps: 64}\nalgo: ppo\n")
    with pytest.raises(ConfigError, match="'algo'"):
        load_train_config(path)
    assert main(["--config", str(path), "--set", f"train.run_root={tmp_path}/r"]) == 2


@pytest.mark.parametrize("name", ["hover_ppo", "waypoint_ppo"])
def test_packaged_configs_are_valid(name):
    cfg = load_train_config(name)
    assert cfg.env.task == name.split("_")[0]
    assert cfg.env.termination.success_radius_m == 0.1
    cfg = load_train_config(name, ["ppo.n_steps=64"])
    assert cfg.ppo.n_steps == 64


PACKAGED = sorted(p.stem for p in (Path(quadgym.__file__).parent / "configs").glob("*_ppo.yaml"))


@pytest.mark.parametrize("name", PACKAGED)
def test_every_packaged_config_trains_and_saves(name, tmp_path):
    # one small update of each shipped config (a fleet's 8 envs are 2 groups of 4 drones)
    cfg = load_train_config(
        name,
        [
            "train.num_envs=8",
            "ppo.n_steps=16",
            "ppo.batch_size=64",
            "ppo.n_epochs=1",
            "train.total_timesteps=128",
            "train.eval_freq=0",
            "train.checkpoint_freq=0",
            "train.eval_episodes=2",
            "env.episode_s=0.5",
            "train.progress_bar=false",
            "train.tensorboard=false",
        ],
    )
    res = train(cfg, run_dir=tmp_path / "run", log=None)
    assert res.summary["timesteps"] == 128 and res.summary["task"] == cfg.env.task
    assert (tmp_path / "run" / "model.zip").is_file()
    assert res.summary["final_eval"]["episodes"] >= 2


def test_update_threads_apply_to_the_gradient_updates_only(tmp_path):
    import torch
    from stable_baselines3.common.callbacks import BaseCallback

    seen: dict[str, set] = {"rollout": set(), "update": set()}

    class Threads(BaseCallback):  # runs after train()'s own callbacks
        def _on_step(self) -> bool:
            seen["rollout"].add(torch.get_num_threads())
            return True

        def _on_rollout_end(self) -> None:  # what PPO.train() then runs with
            seen["update"].add(torch.get_num_threads())

    sets = ["train.update_threads=2", "train.torch_threads=1", "train.total_timesteps=256"]
    cfg = load_train_config("hover_ppo", [*TINY_SETS, *sets])
    train(cfg, run_dir=tmp_path / "run", log=None, extra_callbacks=[Threads()])
    assert seen == {"rollout": {1}, "update": {2}}
    assert torch.get_num_threads() == 1  # restored when training ends
    with pytest.raises(ConfigError, match=r"train\.update_threads"):
        load_train_config("hover_ppo", ["train.update_threads=0"])


def test_fused_adam_is_the_same_update_and_survives_a_reload(tmp_path):
    import torch
    from stable_baselines3 import PPO

    models = {}
    for fused in (False, True):
        sets = [*TINY_SETS, f"ppo.policy_kwargs.optimizer_kwargs.fused={fused}"]
        cfg = load_train_config("hover_ppo", [*sets, "train.total_timesteps=256"])
        res = train(cfg, run_dir=tmp_path / f"fused_{fused}", log=None)
        models[fused] = res.model
        groups = res.model.policy.optimizer.param_groups
        assert groups[0]["eps"] == 1e-5 and bool(groups[0]["fused"]) is fused
    plain, fused = (dict(m.policy.named_parameters()) for m in (models[False], models[True]))
    for name, p in plain.items():  # the same seed, rollouts and update rule: float rounding only
        torch.testing.assert_close(fused[name], p, rtol=1e-4, atol=1e-6, msg=name)
    reloaded = PPO.load(tmp_path / "fused_True" / "model.zip", device="cpu")
    assert reloaded.policy.optimizer.param_groups[0]["fused"] is True


@pytest.mark.parametrize("fused", [False, True])
def test_eager_adam_is_torchs_adam_bit_for_bit_through_a_state_dict_round_trip(fused):
    import torch

    from quadgym.training.optim import EagerAdam

    def run(cls, switch_at=None):
        torch.manual_seed(0)
        net = torch.nn.Sequential(torch.nn.Linear(5, 16), torch.nn.Tanh(), torch.nn.Linear(16, 2))
        opt = cls(net.parameters(), lr=3e-3, eps=1e-5, fused=fused)
        data = torch.randn(64, 5, generator=torch.Generator().manual_seed(1))
        for i in range(6):
            if i == switch_at:  # continue in a fresh optimizer from the saved state
                state = opt.state_dict()
                opt = cls(net.parameters(), lr=3e-3, eps=1e-5, fused=fused)
                opt.load_state_dict(state)
            opt.zero_grad()
            (net(data) ** 2).mean().backward()
            opt.step()
            assert torch.is_grad_enabled()  # the grad mode is restored after each step
        return torch.nn.utils.parameters_to_vector(net.parameters()).detach()

    want = run(torch.optim.Adam)
    assert torch.equal(run(EagerAdam), want)
    resumed = run(EagerAdam, switch_at=3)
    assert torch.equal(resumed, run(torch.optim.Adam, switch_at=3))
    assert torch.equal(resumed, want)


def test_a_training_run_imports_no_controllers_scipy_or_plotting(tmp_path):
    """Start-up counts in the time to a policy: train() loads what it runs, nothing more;
    and it writes nothing outside its run directory (no SB3 log folder in the temp dir)."""
    code = (
        "import json, sys\n"
        "from quadgym.cli.train import main\n"
        f"assert main({[*TINY, *NO_TB, '--run-dir', str(tmp_path / 'run')]!r}) == 0\n"
        "heavy = ('scipy', 'matplotlib', 'quadgym.controllers', 'ray', 'onnx', 'moviepy',\n"
        "         'torch._dynamo')\n"
        "print(json.dumps([m for m in heavy if m in sys.modules]))\n"
    )
    temp = tmp_path / "tmp"  # without TensorBoard SB3 would log to $TMPDIR/SB3-<date>
    temp.mkdir()
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        check=True,
        env={k: v for k, v in os.environ.items() if k != "SB3_LOGDIR"} | {"TMPDIR": str(temp)},
    ).stdout
    assert json.loads(out.strip().splitlines()[-1]) == []
    assert (tmp_path / "run" / "summary.json").is_file()
    assert list(temp.iterdir()) == []


def test_keyboard_interrupt_saves_a_resumable_run(tmp_path):
    from stable_baselines3.common.callbacks import BaseCallback

    class CtrlC(BaseCallback):
        def _on_step(self) -> bool:
            if self.num_timesteps >= 160:
                raise KeyboardInterrupt
            return True

    sets = [a for a in TINY if "=" in a and not a.startswith("--")]
    cfg = load_train_config("hover_ppo", [*sets, "train.total_timesteps=256"])
    run = tmp_path / "run"
    res = train(cfg, run_dir=run, progress_bar=False, log=None, extra_callbacks=[CtrlC()])
    s = json.loads((run / "summary.json").read_text())
    assert s["interrupted"] is True and res.summary == s
    assert s["timesteps"] == 160 == saved_num_timesteps(run / "model.zip")
    assert (run / "vecnormalize.pkl").is_file()
    assert main(["--resume", str(run), "--no-progress"]) == 0
    s = json.loads((run / "summary.json").read_text())
    assert s["interrupted"] is False and s["timesteps"] >= 256


@pytest.mark.parametrize("stop", ["return False", "SystemExit"])
def test_on_eval_stops_training_early_and_the_run_is_saved(stop, tmp_path):
    # on_eval returning False, or raising SystemExit as Ray Tune's report does when ASHA stops
    # a trial: training ends at that evaluation with a complete run directory.
    def on_eval(row):
        if row["timesteps"] >= 128:
            if stop == "SystemExit":
                raise SystemExit(0)
            return False
        return True

    sets = [a for a in TINY if "=" in a and not a.startswith("--")]
    cfg = load_train_config("hover_ppo", [*sets, "train.total_timesteps=512"])
    run = tmp_path / "run"
    if stop == "SystemExit":
        with pytest.raises(SystemExit):
            train(cfg, run_dir=run, progress_bar=False, log=None, on_eval=on_eval)
    else:
        train(cfg, run_dir=run, progress_bar=False, log=None, on_eval=on_eval)
    s = json.loads((run / "summary.json").read_text())
    assert s["stopped_early_at"] == s["timesteps"] == saved_num_timesteps(run / "model.zip")
    assert 128 <= s["timesteps"] < 512 and s["interrupted"] is False
    assert (run / "vecnormalize.pkl").is_file() and s["final_eval"]["episodes"] == 4


def test_python_m_quadgym_dispatches(capsys):
    assert module_main(["train", "--set", "ppo.n_stepz=3"]) == 2
    assert "ppo.n_stepz" in capsys.readouterr().err
    assert module_main(["fly"]) == 2
    pytest.importorskip("quadgym.cli.evaluate")
    try:
        code = module_main(["evaluate", "--help"])
    except SystemExit as exc:  # argparse's --help, if quadgym-evaluate lets it through
        code = exc.code
    assert code == 0
    assert "quadgym-evaluate" in capsys.readouterr().out


def test_registered_env_trains_with_plain_ppo():
    from stable_baselines3 import PPO

    env = gym.make("quadgym/Hover-v0")
    model = PPO("MlpPolicy", env, n_steps=64, batch_size=32, n_epochs=1, device="cpu")
    model.learn(64)
    assert model.num_timesteps == 64
    env.close()


def test_run_dir_of_an_existing_run_is_refused(first_run, capsys):
    assert main([*TINY, "--run-dir", str(first_run)]) == 2
    assert "--resume" in capsys.readouterr().err


def test_evaluate_reads_a_train_cli_run_end_to_end(first_run, tmp_path):
    """The two CLIs meet: quadgym-evaluate on quadgym-train's run dir plus the LQR writes
    metrics.json/CSV/PNGs, on the run's own task config, and the LQR rows hold hover."""
    import csv

    from quadgym.cli.evaluate import main as evaluate_main

    out = tmp_path / "eval"
    argv = [
        "--policy",
        str(first_run),
        "--controller",
        "lqr",
        "--episodes",
        "100",
        "--out",
        str(out),
        "--set",
        "episode_s=10.0",
    ]
    assert evaluate_main(argv) == 0
    doc = json.loads((out / "metrics.json").read_text())
    rows = {r["agent"]: r for r in doc["rows"]}
    assert len(rows) == 3 and {"lqr-rigid", "lqr-lag"} <= set(rows)
    for name in ("lqr-rigid", "lqr-lag"):
        assert rows[name]["success_rate"] >= 0.99
    with open(out / "metrics.csv", newline="") as fh:
        assert {r["agent"] for r in csv.DictReader(fh)} == set(rows)
    pngs = {"error_vs_time.png", "summary.png", "trajectories_3d.png", "trajectories_axes.png"}
    assert pngs <= {p.name for p in out.glob("*.png")}


def test_final_and_periodic_eval_are_quadgym_evaluations_rollout(first_run):
    """One rollout, one normalizer: summary.json's final_eval is exactly what
    quadgym.evaluation measures on the saved run (PPOAgent + ObsNormalizer + rollout)."""
    from quadgym.evaluation.agents import PPOAgent
    from quadgym.evaluation.metrics import training_summary
    from quadgym.evaluation.rollout import rollout

    s = json.loads((first_run / "summary.json").read_text())
    cfg = load_train_config(first_run / "config.yaml")
    agent = PPOAgent.from_run(first_run)
    assert agent.normalizer.epsilon == 1e-8 and agent.normalizer.clip_obs == cfg.train.clip_obs
    seed = cfg.train.resolved_eval_seed
    assert training_summary(rollout(agent, cfg.env, 4, seed)) == s["final_eval"]
    best = PPOAgent.from_run(first_run, best=True)
    got = training_summary(rollout(best, cfg.env, 4, seed))
    assert {k: got[k] for k in s["best"] if k in got} == {
        k: v for k, v in s["best"].items() if k in got
    }


def _cli(tmp: Path, *args: str) -> subprocess.Popen:
    exe = Path(sys.executable).with_name("quadgym-train")
    argv = [str(exe), *args, "--set", f"train.run_root={tmp / 'runs'}"]
    pipe = subprocess.PIPE
    return subprocess.Popen(argv, cwd=tmp, stdout=pipe, stderr=pipe, text=True)


def test_user_mistakes_are_one_line_exit_2_and_create_nothing(tmp_path):
    """Through the real console script (all started at once): each mistake is one line naming
    it, exit code 2, and nothing is created."""
    files = {
        "dup.yaml": b"env:\n  task: hover\n  task: waypoint\n",
        "syntax.yaml": b"env: [1\n",
        "latin1.yaml": "env: {task: h\u00f6ver}\n".encode("latin-1"),
        "inf.yaml": b"env: {episode_s: .inf}\n",
        "empty.yaml": b"",
        "neg.yaml": b"mass_kg: -1.0\n",
    }
    for name, data in files.items():
        (tmp_path / name).write_bytes(data)
    cases = [  # (argv, text the one line must contain)
        (["--config", "/nope/waypoint_ppo.yaml"], "'/nope/waypoint_ppo.yaml' does not exist"),
        (["--config", "waypoint_ppo.yaml"], "'waypoint_ppo.yaml' does not exist"),
        (["--config", "dup.yaml"], "duplicate key 'task' at line 3"),
        (["--config", "syntax.yaml"], "syntax.yaml: invalid YAML (line 2"),
        (["--config", "latin1.yaml"], "latin1.yaml: not UTF-8"),
        (["--config", "inf.yaml"], "env.episode_s: expected a finite number"),
        (["--set", "env.reward.position=[1"], "override 'env.reward.position=[1': invalid YAML"),
        (["--set", "env.control_hz=.inf"], "env.control_hz: expected a finite number"),
        (["--set", "env.termination.ground_z_m=.nan"], "env.termination.ground_z_m: expected"),
        (["--set", "env.vehicle=nosuch", "--run-dir", "D"], "env.vehicle: no packaged config"),
        (["--set", "env.vehicle=neg.yaml", "--run-dir", "D"], "env.vehicle: mass_kg must be"),
        (["--run-dir", "/proc/quadgym/run"], "run directory /proc/quadgym/run is not writable"),
        (["--resume", "R", "--config", "hover_ppo"], "--config: a resumed run keeps its own"),
        (["--total-timesteps", "2e6", "--set", "train.num_envs=0"], "train.num_envs must be"),
        (["--total-timesteps", "2_000_000", "--resume", "nope"], "--resume nope: no such run"),
        (["--total-timesteps", "2.5"], "--total-timesteps: expected an integer, got '2.5'"),
    ]
    before = sorted(os.listdir(tmp_path))
    procs = [_cli(tmp_path, *argv) for argv, _ in cases]
    procs.append(_cli(tmp_path, "--config", "empty.yaml", "--set", "train.num_envs=0"))
    for proc, (argv, text) in zip(procs, cases):
        _, err = proc.communicate(timeout=120)
        assert proc.returncode == 2, (argv, err)
        lines = err.strip().splitlines()
        assert len(lines) == 1 and text in lines[0], (argv, err)
    _, err = procs[-1].communicate(timeout=120)
    assert "warning: empty.yaml is empty: only the defaults are used" in err
    assert procs[-1].returncode == 2
    assert sorted(os.listdir(tmp_path)) == before


def test_help_shows_the_run_dir_default_once():
    from quadgym.cli.train import build_parser

    text = build_parser().format_help()
    run_dir = text[text.index("  --run-dir RUN_DIR  ") : text.index("  --resume RUN_DIR  ")]
    assert run_dir.count("default") == 1 and "None" not in run_dir
