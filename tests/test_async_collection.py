"""train.async_collection: rollouts from a collector process, one update behind (real
processes; tiny configs)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import CallbackList

from quadgym.cli.train import main
from quadgym.config import ConfigError
from quadgym.training import build_train_config
from quadgym.training.loop import make_vec_env
from quadgym.training.rollouts import BUFFER_FIELDS, AsyncPPO, Collector

SETS = {
    "train.num_envs": 8,
    "ppo.n_steps": 16,
    "ppo.batch_size": 64,
    "ppo.n_epochs": 2,
    "env.episode_s": 0.5,  # episodes end inside a rollout: resets are collected too
    "ppo.policy_kwargs.net_arch": [16],
    "train.tensorboard": False,
}


def config(**extra):
    data: dict = {"env": {}, "ppo": {}, "train": {}}
    for key, value in {**SETS, **extra}.items():
        section, _, name = key.partition(".")
        node = data[section]
        *path, last = name.split(".")
        for part in path:
            node = node.setdefault(part, {})
        node[last] = value
    return build_train_config(data)


def fresh(cls, cfg):
    env = make_vec_env(cfg, cfg.train.num_envs, cfg.train.seed)
    model = cls(env=env, seed=cfg.train.seed, device="cpu", verbose=0, **cfg.ppo.to_sb3())
    callback = CallbackList([])
    model._setup_learn(10_000, callback)
    callback.init_callback(model)
    return model, callback


def collect(model, callback):
    model.collect_rollouts(model.env, callback, model.rollout_buffer, model.n_steps)
    return {k: getattr(model.rollout_buffer, k).copy() for k in BUFFER_FIELDS}


@pytest.mark.parametrize("threads", [1, 2])  # forked; spawned (as from a Ray worker)
def test_rollouts_come_from_the_collector_one_update_behind(threads, monkeypatch):
    monkeypatch.setattr("quadgym.training.rollouts.threading.active_count", lambda: threads)
    cfg = config(**{"train.async_collection": True})
    collector = Collector(cfg)
    assert collector._process._popen.method == ("fork" if threads == 1 else "spawn")
    try:
        mine, cb = fresh(AsyncPPO, cfg)
        mine.collector = collector
        theirs, cb_theirs = fresh(PPO, cfg)
        first = collect(mine, cb)
        want = collect(theirs, cb_theirs)
        for key in BUFFER_FIELDS:  # the initial policy's rollout, bit for bit SB3's own
            np.testing.assert_array_equal(first[key], want[key], err_msg=key)
        assert mine.num_timesteps == theirs.num_timesteps == 128
        np.testing.assert_array_equal(
            mine.get_vec_normalize_env().obs_rms.mean, theirs.get_vec_normalize_env().obs_rms.mean
        )
        before = {k: v.clone() for k, v in mine.policy.state_dict().items()}
        mine.train()  # the collector gathers the next rollout with `before` meanwhile
        second = collect(mine, cb)
        obs = torch.as_tensor(second["observations"].reshape(128, -1))
        act = torch.as_tensor(second["actions"].reshape(128, -1))

        def log_prob(weights):
            theirs.policy.load_state_dict(weights)
            with torch.no_grad():
                return theirs.policy.evaluate_actions(obs, act)[1].numpy()

        stored = second["log_probs"].reshape(128)
        np.testing.assert_allclose(log_prob(before), stored, rtol=1e-5, atol=1e-5)
        assert np.abs(log_prob(mine.policy.state_dict()) - stored).max() > 1e-4
    finally:
        collector.close()
    assert collector._process is None


def test_an_async_run_trains_saves_and_resumes(tmp_path):
    sets = [f"{k}={json.dumps(v)}" for k, v in SETS.items()]
    args = [f"--set={s}" for s in sets] + [
        "--set=train.async_collection=true",
        "--set=train.eval_freq=128",
        "--set=train.eval_episodes=4",
        "--set=train.checkpoint_freq=256",
        "--no-progress",
    ]
    run = tmp_path / "run"
    assert main([*args, "--run-dir", str(run), "--total-timesteps", "512"]) == 0
    s = json.loads((run / "summary.json").read_text())
    assert s["timesteps"] == 512 and [e["timesteps"] for e in s["evaluations"]] == [
        128,
        256,
        384,
        512,
    ]
    assert (run / "checkpoints" / "rl_model_512_steps.zip").is_file()
    PPO.load(run / "model.zip")  # a plain PPO reads it
    assert main(["--resume", str(run), "--total-timesteps", "768", "--no-progress"]) == 0
    s = json.loads((run / "summary.json").read_text())
    assert s["resumed_from_timesteps"] == 512 and s["timesteps"] == 768


def test_async_collection_with_a_curriculum_is_refused():
    curriculum = [{"until_timesteps": 100, "env": {"init": {"position_m": 0.1}}}]
    with pytest.raises(ConfigError, match=r"train\.async_collection.*curriculum"):
        build_train_config(
            {"env": {}, "train": {"async_collection": True}, "curriculum": curriculum}
        )


def children(pid: int) -> list[int]:
    """The live child processes of ``pid`` (Linux /proc)."""
    out = []
    for task in Path(f"/proc/{pid}/task").iterdir():
        out += [int(c) for c in (task / "children").read_text().split()]
    return out


def alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().split(") ")[1][0] not in "ZX"
    except FileNotFoundError:
        return False


def test_the_collector_ends_with_a_killed_run_and_writes_nothing_to_tmp(tmp_path):
    """SIGKILL of the main process (no chance to stop it) ends the collector too, and neither
    process leaves SB3's logger folder in $TMPDIR."""
    temp, run = tmp_path / "tmp", tmp_path / "run"
    temp.mkdir()
    sets = [f"{k}={json.dumps(v)}" for k, v in SETS.items()]
    cmd = [sys.executable, "-m", "quadgym", "train", "--set", *sets, "train.eval_freq=256"]
    env = {k: v for k, v in os.environ.items() if k != "SB3_LOGDIR"} | {"TMPDIR": str(temp)}
    proc = subprocess.Popen(
        [*cmd, "train.async_collection=true", "--total-timesteps=1e7", f"--run-dir={run}"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    deadline = time.monotonic() + 120
    while not (run / "evaluations.json").exists():  # training, the collector running
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
        time.sleep(0.05)
    (collector,) = children(proc.pid)
    proc.kill()
    proc.communicate(timeout=30)  # the collector held no copy of the output pipes open
    deadline = time.monotonic() + 30
    while alive(collector):
        assert time.monotonic() < deadline, "the collector outlived its run"
        time.sleep(0.05)
    assert list(temp.iterdir()) == []
