"""Nothing lost on a full disk or a closed stdout: real processes on a real small tmpfs.

A full disk is a tmpfs the test mounts (root with CAP_SYS_ADMIN); elsewhere these tests skip
with the reason.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from setups import tiny_train_args

BIN = Path(sys.executable).parent
TINY = [
    *tiny_train_args(
        {"train.eval_freq": 128, "train.checkpoint_freq": 256, "train.tensorboard": "false"}
    ),
    "--no-progress",
]


@contextlib.contextmanager
def small_disk(path: Path, size_kb: int):
    """A tmpfs of ``size_kb`` KB mounted at ``path`` (skip where mounting is not allowed)."""
    path.mkdir()
    if os.geteuid() != 0 or shutil.which("mount") is None:
        pytest.skip("mounting a small tmpfs needs root and mount(8)")
    proc = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", f"size={size_kb}k", "tmpfs", str(path)],
        capture_output=True,
        text=True,
    )
    if proc.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {proc.stderr.strip()}")
    try:
        yield path
    finally:
        subprocess.run(["umount", "-l", str(path)], check=False)


def fill(disk: Path, leave_kb: int) -> None:
    """Fill ``disk`` until about ``leave_kb`` KB are free."""
    free = shutil.disk_usage(disk).free
    (disk / "filler").write_bytes(b"\0" * max(0, free - leave_kb * 1024))


def one_line_error(proc: subprocess.CompletedProcess, prog: str) -> str:
    assert "Traceback" not in proc.stderr, proc.stderr
    last = proc.stderr.strip().splitlines()[-1]
    assert last.startswith(f"{prog}: error: "), proc.stderr
    return last


def test_video_on_a_full_disk_keeps_the_metrics_and_no_truncated_mp4(tmp_path):
    with small_disk(tmp_path / "disk", 1024) as disk:
        fill(disk, 40)  # metrics.json and .csv fit (~14 KB), the MP4 (~55 KB) does not
        out = disk / "eval"
        args = ["--controller", "lqr-lag", "--episodes", "2", "--set", "episode_s=4"]
        proc = subprocess.run(
            [BIN / "quadgym-evaluate", *args, "--no-plots", "--video", "1", "--out", out],
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert proc.returncode == 1, proc.stderr
        assert "Traceback" not in proc.stderr, proc.stderr
        assert "flights.mp4" in proc.stderr and "metrics" in proc.stderr.splitlines()[-1]
        doc = json.loads((out / "metrics.json").read_text())
        assert doc["complete"] and [r["agent"] for r in doc["rows"]] == ["lqr-lag"]
        assert sorted(p.name for p in out.iterdir()) == ["metrics.csv", "metrics.json"]


def test_training_on_a_full_disk_is_one_line_and_resumes(tmp_path):
    with small_disk(tmp_path / "disk", 2048) as disk:
        run = disk / "run"
        proc = subprocess.run(
            [BIN / "quadgym-train", *TINY, "--total-timesteps", "256", "--run-dir", run],
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert proc.returncode == 0, proc.stderr
        fill(disk, 8)  # the next checkpoint cannot be written
        proc = subprocess.run(
            [BIN / "quadgym-train", "--resume", run, "--total-timesteps", "2048", "--no-progress"],
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert proc.returncode == 1, proc.stderr
        last = one_line_error(proc, "quadgym-train")
        assert "No space left on device" in last and f"--resume {run}" in last
        assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr
        (disk / "filler").unlink()
        proc = subprocess.run(
            [BIN / "quadgym-train", "--resume", run, "--total-timesteps", "512", "--no-progress"],
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert proc.returncode == 0, proc.stderr
        assert json.loads((run / "summary.json").read_text())["timesteps"] == 512


def test_evaluation_on_a_full_disk_is_one_line(tmp_path):
    with small_disk(tmp_path / "disk", 64) as disk:
        fill(disk, 4)
        args = ["--controller", "lqr-lag", "--episodes", "2", "--set", "episode_s=0.5"]
        proc = subprocess.run(
            [BIN / "quadgym-evaluate", *args, "--no-plots", "--out", disk / "eval"],
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert proc.returncode == 1, proc.stderr
        last = one_line_error(proc, "quadgym-evaluate")
        assert "No space left on device" in last


def test_train_piped_into_head_finishes_and_saves(tmp_path):
    """``quadgym-train ... | head -1``: the reader leaves at once, the run goes on to the end."""
    run = tmp_path / "run"
    proc = subprocess.Popen(
        [BIN / "quadgym-train", *TINY, "--total-timesteps", "1024", "--run-dir", run],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    proc.stdout.readline()
    proc.stdout.close()  # what head does after its first line
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=300) == 0, err
    assert "Traceback" not in err and "BrokenPipe" not in err, err
    summary = json.loads((run / "summary.json").read_text())
    assert summary["timesteps"] == 1024 and not summary["interrupted"]
    assert len(summary["evaluations"]) == 8  # every periodic evaluation ran
