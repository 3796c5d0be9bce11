"""A run means what it says: the vehicle by value, a resume applies every change it accepts,
and a config.yaml that no longer describes its model is refused (real ``quadgym-*``
processes on real run directories)."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from setups import tiny_train_args

from quadgym.config import to_dict
from quadgym.dynamics import QuadrotorParams
from quadgym.runs.provenance import saved_config

BIN = Path(sys.executable).parent
TINY = [
    *tiny_train_args(
        {"train.eval_freq": 0, "train.checkpoint_freq": 0, "env.vehicle": "heavy.yaml"}
    ),
    "--no-progress",
    "--quiet",
]
HEAVY_KG = 1.25 * QuadrotorParams.default().mass_kg


def cli(command: str, *args, cwd: Path) -> subprocess.CompletedProcess:
    """A real console script; never a traceback."""
    proc = subprocess.run(
        [str(BIN / f"quadgym-{command}"), *map(str, args)],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert "Traceback" not in proc.stderr, proc.stderr
    return proc


def refused(proc: subprocess.CompletedProcess, *needles: str) -> str:
    """Exit 2 with one line naming ``needles``."""
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    for needle in needles:
        assert needle in lines[0], lines[0]
    return lines[0]


@pytest.fixture(scope="module")
def heavy_run(tmp_path_factory) -> Path:
    """A run trained in its own directory on ``heavy.yaml`` (a relative path)."""
    work = tmp_path_factory.mktemp("work")
    heavy = to_dict(QuadrotorParams.default()) | {"mass_kg": HEAVY_KG}
    (work / "heavy.yaml").write_text(yaml.safe_dump(heavy))
    args = [*TINY, "--total-timesteps", "256", "--run-dir", "run"]
    proc = cli("train", *args, cwd=work)
    proc.check_returncode()
    assert proc.stdout == ""  # --quiet
    (work / "heavy.yaml").write_text(yaml.safe_dump(heavy | {"mass_kg": 0.5}))  # changed later
    return work / "run"


@pytest.fixture
def run(heavy_run, tmp_path) -> Path:
    """A private copy of the trained run, in a directory of its own."""
    shutil.copytree(heavy_run.parent, tmp_path / "work")
    return tmp_path / "work" / "run"


def test_config_yaml_and_the_model_carry_the_vehicle_by_value(heavy_run):
    cfg = yaml.safe_load((heavy_run / "config.yaml").read_text())
    assert cfg["vehicle"]["mass_kg"] == HEAVY_KG
    assert cfg["env"]["vehicle"] == "heavy.yaml"  # provenance
    assert saved_config(heavy_run / "model.zip")["vehicle"]["mass_kg"] == HEAVY_KG


def test_evaluate_export_and_resume_from_elsewhere_fly_the_trained_vehicle(run, tmp_path):
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (run.parent / "heavy.yaml").unlink()  # the source file is gone too
    out = elsewhere / "eval"
    args = ["--policy", run, "--episodes", "2", "--no-plots", "--out", out]
    assert cli("evaluate", *args, cwd=elsewhere).returncode == 0
    doc = json.loads((out / "metrics.json").read_text())
    assert doc["cells"][0]["plant"]["mass_kg"] == HEAVY_KG
    onnx = elsewhere / "policy.onnx"
    assert cli("export", run, "--out", onnx, "--quiet", cwd=elsewhere).returncode == 0
    side = json.loads(onnx.with_suffix(".json").read_text())
    assert side["vehicle"]["mass_kg"] == HEAVY_KG
    assert side["env_config"]["vehicle"] == "heavy.yaml"
    from quadgym.export import OnnxPolicy

    assert OnnxPolicy(onnx).vehicle.mass_kg == HEAVY_KG
    resumed = cli("train", "--resume", run, "--total-timesteps", "512", "--quiet", cwd=elsewhere)
    assert resumed.returncode == 0, resumed.stderr
    assert yaml.safe_load((run / "config.yaml").read_text())["vehicle"]["mass_kg"] == HEAVY_KG
    saved = saved_config(run / "model.zip")
    assert saved["vehicle"]["mass_kg"] == HEAVY_KG
    assert saved["train"]["total_timesteps"] == 512


@pytest.mark.parametrize(
    ("args", "key"),
    [
        (["--set", "train.normalize_obs=false"], "train.normalize_obs"),
        (["--set", "train.num_envs=8"], "train.num_envs"),
        (["--set", "env.reward.alive=0.5"], "env.reward.alive"),
        (["--set", "vehicle.mass_kg=1.0"], "vehicle.mass_kg"),
        (["--seed", "7"], "train.seed"),
    ],
)
def test_resume_refuses_a_change_it_would_not_apply(run, args, key):
    before = {p: p.read_bytes() for p in run.rglob("*") if p.is_file()}
    line = refused(cli("train", "--resume", run, *args, cwd=run.parent), key, "resume")
    assert "train.total_timesteps" in line  # says what a resume can change
    assert {p: p.read_bytes() for p in run.rglob("*") if p.is_file()} == before


def test_a_hand_edited_config_yaml_is_refused_by_resume_evaluate_and_export(run, tmp_path):
    path = run / "config.yaml"
    path.write_text(path.read_text().replace("normalize_obs: true", "normalize_obs: false"))
    (run / "vecnormalize.pkl").unlink()  # what would let export go ahead on raw inputs
    for command, args in [
        ("train", ["--resume", run, "--total-timesteps", "512"]),
        ("evaluate", ["--policy", run, "--episodes", "2", "--out", tmp_path / "e"]),
        ("export", [run, "--out", tmp_path / "p.onnx"]),
    ]:
        refused(cli(command, *args, cwd=tmp_path), "train.normalize_obs", "edited")
    assert not (tmp_path / "e").exists() and not (tmp_path / "p.onnx").exists()


def test_an_option_added_after_a_model_was_saved_is_not_a_change():
    from quadgym.runs.provenance import unresumable
    from quadgym.training import load_train_config

    new = to_dict(load_train_config("hover_ppo", []))
    old = json.loads(json.dumps(new))
    del old["ppo"]["policy_kwargs"]["optimizer_kwargs"]  # recorded before the option existed
    assert unresumable(old, new) == []
    old["ppo"]["policy_kwargs"]["log_std_init"] = -2.0  # a real change is still one
    assert unresumable(old, new) == [("ppo.policy_kwargs.log_std_init", -2.0, -1.0)]
    del new["ppo"]["gamma"]  # an option the model had and the config lost
    assert ("ppo.gamma", 0.99, None) in unresumable(old, new)
