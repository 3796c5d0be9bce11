"""Run directories under interruptions: real signals on real ``quadgym-train`` processes,
locks, stuck directories, damaged files on resume (docs/runs.md)."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import pytest

import quadgym
from quadgym.cli.train import main
from quadgym.runs.rundir import check_model_zip, find_resume_point
from quadgym.training import (
    RunDirError,
    RunLock,
    load_train_config,
    saved_num_timesteps,
    train,
)
from quadgym.training.callbacks import score
from quadgym.training.segment import say_rounding

QT = str(Path(sys.executable).with_name("quadgym-train"))
SETS = [
    "train.num_envs=4",
    "ppo.n_steps=32",
    "ppo.batch_size=32",
    "ppo.n_epochs=1",
    "train.eval_episodes=4",
    "train.eval_freq=256",
    "train.checkpoint_freq=512",
    "env.episode_s=1.0",
    "ppo.policy_kwargs.net_arch=[16]",
]
TINY = ["--set", *SETS, "--no-progress"]
LONG = [*TINY, "--total-timesteps", "1e7"]

CONFIGS = Path(quadgym.__file__).parent / "configs"


def spawn(*args: str) -> subprocess.Popen:
    """The real console script, output captured."""
    return subprocess.Popen([QT, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def wait_for(path: Path, proc: subprocess.Popen, timeout_s: float = 90.0) -> None:
    """Poll until ``path`` exists (the process must still be alive)."""
    deadline = time.monotonic() + timeout_s
    while not path.exists():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, f"{path} never appeared"
        time.sleep(0.05)


def summary(run: Path) -> dict:
    return json.loads((run / "summary.json").read_text())


@pytest.mark.parametrize(("sig", "code"), [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_signal_saves_a_resumable_run_and_exits_128_plus_signal(sig, code, tmp_path):
    run = tmp_path / "run"
    proc = spawn(*LONG, "--run-dir", str(run))
    wait_for(run / "best" / "best.json", proc)  # training, past the first evaluation
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == code, err
    assert "Traceback" not in err
    s = summary(run)
    assert s["interrupted"] is True and s["interrupted_by"] == sig.name
    assert s["timesteps"] == saved_num_timesteps(run / "model.zip") >= 256
    assert (run / "vecnormalize.pkl").is_file()
    RunLock(run).acquire().release()  # the lock went with the process
    if sig != signal.SIGTERM:
        return
    # Resume: evaluations and checkpoints stay on multiples of their frequency.
    steps = s["timesteps"]
    assert main(["--resume", str(run), "--total-timesteps", str(steps + 600), "--no-progress"]) == 0
    s = summary(run)
    new = [e["timesteps"] for e in s["evaluations"] if e["timesteps"] > steps]
    assert new and all(t % 256 == 0 for t in new), new
    ckpts = [int(p.name.split("_")[2]) for p in (run / "checkpoints").glob("rl_model_*_steps.zip")]
    assert all(t % 512 == 0 for t in ckpts) and max(ckpts) > steps, ckpts
    assert len(list((run / "tb").iterdir())) == 1
    # A no-op resume does not rewrite config.yaml.
    before = (run / "config.yaml").stat().st_mtime_ns
    time.sleep(0.01)
    assert main(["--resume", str(run), "--no-progress"]) == 0
    assert (run / "config.yaml").stat().st_mtime_ns == before


def test_sigkill_loses_no_evaluation_row_and_resume_continues_the_curve(tmp_path):
    # evaluations.json is rewritten at every evaluation: after a SIGKILL the rows of the killed
    # segment up to the resume point reach summary.json on resume (no gap in the curve).
    run = tmp_path / "run"
    proc = spawn(*LONG, "--run-dir", str(run))
    deadline = time.monotonic() + 120
    rows = []
    while len(rows) < 3 or not list((run / "checkpoints").glob("rl_model_*_steps.zip")):
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
        time.sleep(0.05)
        text = (run / "evaluations.json").read_text() if (run / "evaluations.json").exists() else ""
        rows = json.loads(text)["evaluations"] if text else []
    proc.kill()
    proc.communicate(timeout=30)
    assert not (run / "summary.json").exists() and not (run / "model.zip").exists()
    before = json.loads((run / "evaluations.json").read_text())["evaluations"]
    ckpt = find_resume_point(run).timesteps  # the newest intact save (a checkpoint or best/)
    assert main(["--resume", str(run), "--total-timesteps", str(ckpt + 512), "--no-progress"]) == 0
    s = summary(run)
    steps = [e["timesteps"] for e in s["evaluations"]]
    kept = [r for r in before if r["timesteps"] <= ckpt]
    assert kept and s["evaluations"][: len(kept)] == kept  # the killed segment's rows
    assert steps == sorted(set(steps)) and steps[-1] == ckpt + 512  # no repeats, then resumed
    assert s["resumed_from_timesteps"] == ckpt


def test_lock_refuses_a_second_process_and_a_stale_lock_does_not_block(tmp_path, capsys):
    run = tmp_path / "run"
    proc = spawn(
        *LONG, "--set", "train.eval_freq=0", "train.checkpoint_freq=0", "--run-dir", str(run)
    )
    wait_for(run / "config.yaml", proc)  # set-up done, training
    second = subprocess.run([QT, "--resume", str(run)], capture_output=True, text=True)
    assert second.returncode == 2
    assert second.stderr.strip().endswith(f"run {run} is in use by pid {proc.pid}")
    cfg = load_train_config("hover_ppo", SETS)
    with pytest.raises(RunDirError, match=f"in use by pid {proc.pid}"):
        train(cfg, run_dir=run, log=None, progress_bar=False)
    proc.kill()  # SIGKILL before any save: no model, a stale run.lock
    proc.wait()
    assert not (run / "model.zip").exists() and (run / "run.lock").exists()
    again = tmp_path / "again"
    shutil.copytree(run, again)
    # Both ways out of such a directory work: resume from scratch, and a fresh start.
    assert main(["--resume", str(run), "--total-timesteps", "256", "--no-progress"]) == 0
    assert summary(run)["timesteps"] == 256
    assert main([*TINY, "--total-timesteps", "256", "--run-dir", str(again)]) == 0
    assert summary(again)["timesteps"] == 256
    assert "starting from scratch" in capsys.readouterr().out


def in_start_up(proc: subprocess.Popen, moment: str, run: Path) -> None:
    """Wait for a moment of start-up, whatever the machine's speed or load: ``torch`` (the
    command's own imports, after the CLI's handlers are in place) or ``lock`` (set-up of the
    run directory)."""
    maps = Path(f"/proc/{proc.pid}/maps")
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        assert proc.poll() is None, proc.communicate()
        if moment == "torch" and "libtorch" in maps.read_text():
            return
        if moment == "lock" and (run / "run.lock").exists():
            return
        time.sleep(0.005)
    raise AssertionError(f"start-up never reached {moment}")


@pytest.mark.parametrize(
    ("sig", "moment", "code"), [(signal.SIGINT, "torch", 130), (signal.SIGTERM, "lock", 143)]
)
def test_signal_during_start_up_is_one_line_and_leaves_a_usable_dir(sig, moment, code, tmp_path):
    run = tmp_path / "run"
    proc = spawn(*LONG, "--set", "train.checkpoint_freq=0", "--run-dir", str(run))
    in_start_up(proc, moment, run)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == code, err
    assert "Traceback" not in err and len(err.strip().splitlines()) <= 2, err
    # Whatever the moment, the directory is usable: a fresh start, or a resume if it saved.
    saved = (run / "model.zip").exists()
    argv = ["--resume", str(run)] if saved else [*TINY, "--run-dir", str(run)]
    assert main([*argv, "--total-timesteps", "2_56", "--no-progress"]) == 0


@pytest.fixture(scope="module")
def done_run(tmp_path_factory) -> Path:
    run = tmp_path_factory.mktemp("runs") / "done"
    cfg = load_train_config(
        "hover_ppo", [*SETS, "train.checkpoint_freq=256", "train.total_timesteps=512"]
    )
    train(cfg, run_dir=run, log=None, progress_bar=False)
    return run


def copy_of(run: Path, tmp_path: Path) -> Path:
    dst = tmp_path / "copy"
    shutil.copytree(run, dst)
    return dst


def test_resume_refuses_a_missing_vecnormalize(done_run, tmp_path):
    run = copy_of(done_run, tmp_path)
    (run / "vecnormalize.pkl").unlink()
    model = (run / "model.zip").read_bytes()
    res = subprocess.run([QT, "--resume", str(run)], capture_output=True, text=True)
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert f"{run / 'vecnormalize.pkl'} is missing" in res.stderr
    assert "--allow-missing-vecnormalize" in res.stderr
    assert (run / "model.zip").read_bytes() == model
    argv = ["--resume", str(run), "--allow-missing-vecnormalize", "--total-timesteps", "640"]
    assert main([*argv, "--no-progress"]) == 0
    assert summary(run)["timesteps"] == 640


def test_resume_reports_a_corrupt_vecnormalize(done_run, tmp_path, capsys):
    run = copy_of(done_run, tmp_path)
    (run / "vecnormalize.pkl").write_bytes(b"\x80\x04not a pickle")
    assert main(["--resume", str(run), "--total-timesteps", "640"]) == 2
    err = capsys.readouterr().err
    assert f"{run / 'vecnormalize.pkl'} is corrupt" in err and "load the model" not in err


def test_truncated_model_falls_back_to_the_newest_intact_checkpoint(done_run, tmp_path, capsys):
    run = copy_of(done_run, tmp_path)
    data = (run / "model.zip").read_bytes()
    (run / "model.zip").write_bytes(data[: len(data) // 2])
    assert main(["--resume", str(run), "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert f"{run / 'model.zip'} is corrupt" in out
    assert "falling back to" in out and "rl_model_512_steps.zip" in out
    assert check_model_zip(run / "model.zip") is None  # repaired from the checkpoint
    assert saved_num_timesteps(run / "model.zip") == 512


def test_truncated_model_without_a_checkpoint_is_one_clear_line(done_run, tmp_path):
    run = copy_of(done_run, tmp_path)
    shutil.rmtree(run / "checkpoints")
    shutil.rmtree(run / "best")
    data = (run / "model.zip").read_bytes()
    (run / "model.zip").write_bytes(data[: len(data) // 2])
    res = subprocess.run([QT, "--resume", str(run)], capture_output=True, text=True)
    assert res.returncode == 2 and len(res.stderr.strip().splitlines()) == 1, res.stderr
    assert f"{run / 'model.zip'} is corrupt" in res.stderr
    assert "no intact checkpoint" in res.stderr and "KeyError" not in res.stderr


def test_resume_keeps_the_best_model_when_summary_is_lost(done_run, tmp_path):
    """Killed before summary.json: best/ still ranks the next evaluations (best.json), and
    without best.json the saved best model is evaluated again."""
    run = copy_of(done_run, tmp_path)
    best = summary(done_run)["best"]
    assert json.loads((run / "best" / "best.json").read_text()) == best
    (run / "summary.json").unlink()
    assert main(["--resume", str(run), "--no-progress"]) == 0  # no-op: nothing trained
    assert summary(run)["best"] == best
    (run / "summary.json").unlink()
    (run / "best" / "best.json").unlink()
    assert main(["--resume", str(run), "--no-progress"]) == 0
    again = summary(run)["best"]
    assert again["timesteps"] == best["timesteps"] and score(again) == score(best)


def test_a_damaged_summary_does_not_reset_the_wall_time(done_run, tmp_path, capsys):
    run = copy_of(done_run, tmp_path)
    last_eval_s = summary(done_run)["evaluations"][-1]["wall_time_s"]
    (run / "summary.json").write_text('{"timesteps": 5')  # truncated by a crash
    assert main(["--resume", str(run), "--total-timesteps", "640", "--no-progress"]) == 0
    err = capsys.readouterr().err
    assert "summary.json is missing or damaged" in err and "lower bound" in err
    s = summary(run)
    assert s["timesteps"] == 640 and s["wall_time_is_lower_bound"] is True
    assert s["wall_time_s"] > last_eval_s


def test_total_timesteps_inside_a_rollout_is_said(tmp_path, capsys):
    """PPO learns whole rollouts (4 envs x 32 steps = 128): 200 steps become 256, and it says so."""
    run = tmp_path / "run"
    argv = [*TINY, "--total-timesteps", "200", "--run-dir", str(run), "--quiet"]
    assert main(argv) == 0
    err = capsys.readouterr().err.strip()
    assert err == (
        "quadgym-train: warning: train.total_timesteps 200 ends inside a rollout (ppo.n_steps x "
        "train.num_envs = 128 steps); PPO learns whole rollouts, so training ends at 256 steps"
    )
    assert summary(run)["timesteps"] == 256 and summary(run)["total_timesteps"] == 200


@pytest.mark.parametrize(
    "name", [None, *sorted(p.stem for p in CONFIGS.glob("*_ppo.yaml"))], ids=str
)
def test_every_packaged_config_ends_on_a_whole_rollout(name):
    """A plain quadgym-train (the default, or any packaged config) says nothing about rounding."""
    cfg = load_train_config(name)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        say_rounding(cfg.train.total_timesteps, 0, cfg.ppo.n_steps * cfg.train.num_envs)


def test_config_is_written_only_after_set_up(tmp_path, monkeypatch):
    """A set-up error leaves no directory behind; config.yaml appears only once set-up is done."""
    import quadgym.training.loop as loop

    def broken(*_a, **_k):
        raise RuntimeError("set-up failed")

    monkeypatch.setattr(loop, "make_vec_env", broken)
    run = tmp_path / "run"
    with pytest.raises(RuntimeError, match="set-up failed"):
        train(load_train_config("hover_ppo", SETS), run_dir=run, log=None)
    assert not run.exists()
    assert os.listdir(tmp_path) == []


def test_lock_is_exclusive_between_threads_of_one_process(tmp_path):
    """Two trials in one Ray worker process must not share a directory either."""
    first = RunLock(tmp_path).acquire()
    with pytest.raises(RunDirError, match=f"run {tmp_path} is in use by pid {os.getpid()}"):
        RunLock(tmp_path).acquire()
    first.release()
    RunLock(tmp_path).acquire().release()
