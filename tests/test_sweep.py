"""quadgym-sweep on real Ray (no mocks): sweep-file checks, trials as run directories, the
aggregation, a killed worker, a loopback cluster, interrupt and --resume (tiny budgets)."""

from __future__ import annotations

import json
import math
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from setups import RUN_FILES

from quadgym.cli.sweep import main
from quadgym.config import ConfigError
from quadgym.sweeps.results import bootstrap_ci, describe, iqm
from quadgym.sweeps.space import Target
from quadgym.sweeps.spec import load_sweep
from quadgym.sweeps.trial import UNREACHED_S
from quadgym.training import load_train_config

PY = sys.executable
TINY = {
    "train.num_envs": 8,
    "ppo.n_steps": 32,
    "ppo.batch_size": 64,
    "ppo.n_epochs": 1,
    "train.eval_freq": 256,
    "train.checkpoint_freq": 256,
    "train.eval_episodes": 4,
    "env.episode_s": 1.0,
    "ppo.policy_kwargs.net_arch": [16],
}


def write_sweep(path: Path, total: int, **keys) -> Path:
    data = {"name": "t", "base": "hover_ppo", "set": {**TINY, "train.total_timesteps": total}}
    path.write_text(yaml.safe_dump({**data, **keys}))
    return path


def cli(*args, prefix=()) -> subprocess.Popen:
    env = {**os.environ, "MPLBACKEND": "Agg", "PYTHONUNBUFFERED": "1"}
    cmd = [*prefix, PY, "-m", "quadgym", "sweep", *args]
    return subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def finish(proc: subprocess.Popen, timeout: float = 240) -> tuple[int, str, str]:
    out, err = proc.communicate(timeout=timeout)
    return proc.returncode, out, err


def rows(trial_tune_dir: Path) -> list[dict]:
    path = trial_tune_dir / "result.json"
    if not path.is_file():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def wait_for(pred, timeout: float, what: str):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        value = pred()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


# ------------------------------------------------------------------------- no Ray needed
BAD = [
    ({"gird": {"env.randomization.mass": [0]}}, "unknown sweep key 'gird'"),
    ({"grid": {"env.randomization.mas": [0.0, 0.3]}}, "env.randomization.mas"),
    ({"grid": {}}, "grid"),
    ({"grid": {"env.randomization.mass": []}}, "grid.env.randomization.mass"),
    ({"grid": {"ppo.gamma": [0.99, 1.5]}}, "ppo.gamma"),
    ({"seeds": 0}, "seeds"),
    (
        {"search": {"space": {"ppo.learning_rate": {"logunifrm": [1e-4, 1e-3]}}}},
        "search.space.ppo.learning_rate",
    ),
    (
        {"search": {"space": {"ppo.learning_rate": {"loguniform": [1e-3, 1e-4]}}}},
        "search.space.ppo.learning_rate.loguniform",
    ),
    ({"search": {"space": {"ppo.gae_lambda": {"uniform": [0.9, 1.2]}}}}, "ppo.gae_lambda"),
    (
        {"search": {"space": {"ppo.policy_kwargs.activation_fn": {"choice": ["tanh", "bogus"]}}}},
        "ppo.policy_kwargs.activation_fn",
    ),
    (
        {"search": {"space": {"ppo.gamma": {"uniform": [0.9, 0.99]}}, "metric": "speed"}},
        "search.metric",
    ),
    ({"search": {"space": {}}}, "search.space"),
]


@pytest.mark.parametrize(("keys", "named"), BAD)
def test_bad_sweep_file_is_rejected_before_ray_starts(tmp_path, capsys, keys, named):
    sweep = write_sweep(tmp_path / "bad.yaml", 512, **keys)
    storage = tmp_path / "sweeps"
    assert main([str(sweep), "--storage", str(storage)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and named in err, err
    assert not storage.exists(), "a sweep directory was created for a bad sweep file"
    assert "ray" not in sys.modules or not sys.modules["ray"].is_initialized()


def test_more_cpus_per_trial_than_the_embedded_ray_has_is_refused_up_front(tmp_path):
    """Ray would print 'up to 0 trials at once' and wait forever: refused, nothing started."""
    sweep = write_sweep(tmp_path / "s.yaml", 512)
    storage = tmp_path / "sweeps"
    cpus = os.cpu_count()
    cli = Path(sys.executable).with_name("quadgym-sweep")
    proc = subprocess.run(
        [cli, sweep, "--storage", storage, "--set", f"resources.cpus_per_trial={cpus + 1}"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2, proc.stderr
    err = proc.stderr.strip()
    assert len(err.splitlines()) == 1 and "resources.cpus_per_trial" in err, err
    assert f"Ray has {cpus}" in err
    assert not storage.exists()


def test_every_grid_trial_config_is_built_up_front(tmp_path):
    sweep = write_sweep(
        tmp_path / "s.yaml",
        512,
        grid={"env.randomization.mass": [0.0, 0.3], "ppo.gamma": [0.98, 0.99]},
        seeds=[3, 5],
    )
    spec = load_sweep(sweep, ["seeds=[3, 5]", "train.total_timesteps=768"])
    assert len(spec.trials) == 8
    assert len({t.name for t in spec.trials}) == 8
    first = spec.trials[0].config
    assert first["env"]["randomization"]["mass"] == 0.0 and first["ppo"]["gamma"] == 0.98
    assert first["train"]["seed"] == 3 and first["train"]["total_timesteps"] == 768
    assert {t.config["train"]["torch_threads"] for t in spec.trials} == {1}


def test_quadgym_imports_without_ray_and_the_cli_says_how_to_install(tmp_path):
    sweep = write_sweep(tmp_path / "s.yaml", 512, seeds=1)
    code = (
        "import sys\n"
        "class Block:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name.split('.')[0] in ('ray', 'optuna'):\n"
        "            raise ImportError('blocked ' + name)\n"
        "sys.meta_path.insert(0, Block())\n"
        "import quadgym, quadgym.sweeps, quadgym.cli.sweep, quadgym.training\n"
        f"sys.exit(quadgym.cli.sweep.main([{str(sweep)!r}, '--storage', {str(tmp_path)!r}]))\n"
    )
    res = subprocess.run([PY, "-c", code], capture_output=True, text=True, timeout=120)
    assert res.returncode == 2, res.stderr
    assert "pip install 'quadgym[sweep]'" in res.stderr


def test_iqm_and_bootstrap_ci():
    x = [1.0, 2.0, 3.0, 10.0]
    assert iqm(x) == pytest.approx(2.5)  # mean of the middle two
    lo, hi = bootstrap_ci(x)
    assert min(x) <= lo <= iqm(x) <= hi <= max(x)
    d = describe([4.0, None, 4.0])
    assert d["n"] == 2 and d["ci_low"] == d["ci_high"] == 4.0
    assert describe([1.0])["ci_low"] is None
    assert bootstrap_ci(np.arange(20.0)) == bootstrap_ci(np.arange(20.0))  # seeded


# ------------------------------------------------------------------------- embedded Ray
@pytest.fixture(scope="module")
def grid_sweep(tmp_path_factory):
    """2 grid points x 2 seeds on the embedded Ray; one trial's worker is SIGKILLed mid-run."""
    tmp = tmp_path_factory.mktemp("grid")
    sweep = write_sweep(
        tmp / "grid.yaml",
        2048,
        grid={"env.randomization.mass": [0.0, 0.2]},
        seeds=2,
        max_failures=2,
    )
    storage = tmp / "sweeps"
    proc = cli(str(sweep), "--storage", str(storage))
    try:
        sweep_dir = wait_for(lambda: next(storage.glob("t__*"), None), 120, "the sweep dir")
        victim = "p0__mass=0.0__seed0"

        def running_with_checkpoint():
            r = [x for x in rows(sweep_dir / "tune" / victim) if x.get("kind") == "eval"]
            return r[-1] if r and r[-1]["timesteps"] >= 512 else None

        row = wait_for(running_with_checkpoint, 180, "the victim's second evaluation")
        os.kill(row["pid"], signal.SIGKILL)
        code, out, err = finish(proc)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert code == 0, err[-3000:]
    return sweep_dir, out, victim, row["timesteps"]


@pytest.mark.slow
def test_grid_trials_are_evaluable_run_dirs(grid_sweep):
    sweep_dir, _, _, _ = grid_sweep
    trials = sorted(p.name for p in (sweep_dir / "trials").iterdir())
    assert trials == [
        "p0__mass=0.0__seed0",
        "p0__mass=0.0__seed1",
        "p1__mass=0.2__seed0",
        "p1__mass=0.2__seed1",
    ]
    from stable_baselines3 import PPO

    for name in trials:
        run = sweep_dir / "trials" / name
        for f in RUN_FILES:
            assert (run / f).exists(), f"{name}/{f}"
        cfg = load_train_config(run / "config.yaml")
        assert cfg.env.randomization.mass == (0.0 if name.startswith("p0") else 0.2)
        assert cfg.train.seed == int(name[-1]) and cfg.train.torch_threads == 1
        assert PPO.load(run / "model.zip", device="cpu").num_timesteps == 2048
    res = subprocess.run(
        [
            PY,
            "-m",
            "quadgym",
            "evaluate",
            "--policy",
            str(sweep_dir / "trials" / trials[3]),
            "--episodes",
            "2",
            "--no-plots",
            "--out",
            str(sweep_dir / "eval"),
        ],
        capture_output=True,
        text=True,
        timeout=180,
        env={**os.environ, "MPLBACKEND": "Agg"},
    )
    assert res.returncode == 0, res.stderr[-2000:]


@pytest.mark.slow
def test_killed_worker_trial_resumed_from_its_checkpoint(grid_sweep):
    sweep_dir, _, victim, killed_at = grid_sweep
    summary = json.loads((sweep_dir / "trials" / victim / "summary.json").read_text())
    assert summary["resumed_from_timesteps"] is not None
    assert 256 <= summary["resumed_from_timesteps"] <= killed_at + 256
    assert summary["timesteps"] == 2048
    others = [p for p in (sweep_dir / "trials").iterdir() if p.name != victim]
    assert all(
        json.loads((p / "summary.json").read_text())["resumed_from_timesteps"] is None
        for p in others
    )


@pytest.mark.slow
def test_results_table_has_the_trials_and_ci_columns(grid_sweep):
    sweep_dir, out, _, _ = grid_sweep
    assert "95% CI of IQM" in out and "mass=0.0" in out and "mass=0.2" in out
    results = json.loads((sweep_dir / "results.json").read_text())
    assert [t["status"] for t in results["trials"]] == ["done"] * 4
    header = (sweep_dir / "results.csv").read_text().splitlines()[0].split(",")
    assert header == ["point", "metric", "seeds", "n", "mean", "median", "iqm", "ci_low", "ci_high"]
    for p in results["points"]:
        if p["metric"] == "wall_time_s":
            assert p["n"] == 2 and p["ci_low"] <= p["iqm"] <= p["ci_high"]
    trials_csv = (sweep_dir / "trials.csv").read_text().splitlines()
    assert len(trials_csv) == 5
    assert (sweep_dir / "learning_curves.png").stat().st_size > 10_000


# ------------------------------------------------------------------------- loopback cluster
def _netns_pids(holder: int) -> list[int]:
    """PIDs in the network namespace of ``holder`` (the test's own namespace)."""
    ns = os.readlink(f"/proc/{holder}/ns/net")
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit() and int(d.name) != holder:
            try:
                if os.readlink(d / "ns" / "net") == ns:
                    out.append(int(d.name))
            except OSError:
                pass
    return out


ALIVE = (
    "import sys, ray; ray.init(address=sys.argv[1], logging_level='ERROR', log_to_driver=False); "
    "print(sum(n['Alive'] for n in ray.nodes()))"
)


def alive_nodes(inside: list[str], address: str) -> int:
    """The number of alive Ray nodes at ``address``, asked from inside the namespace."""
    env = {**os.environ, "RAY_USAGE_STATS_ENABLED": "0"}
    res = subprocess.run(
        [*inside, PY, "-c", ALIVE, address], env=env, capture_output=True, text=True, timeout=120
    )
    return int(res.stdout.split()[-1]) if res.returncode == 0 and res.stdout.split() else 0


@pytest.fixture
def loopback_cluster():
    """A head and one worker node (1 CPU each) on 127.0.0.1 in a private network namespace;
    yields (command prefix to run inside it, address). Teardown ends every process in the
    namespace by PID (``ray stop`` would end every Ray process of the machine)."""
    holder = subprocess.Popen(["unshare", "-n", "sh", "-c", "ip link set lo up && exec sleep 900"])
    tmp = Path(tempfile.mkdtemp(prefix="qgr", dir="/tmp"))
    inside = ["nsenter", "-t", str(holder.pid), "-n", "--"]
    ray = str(Path(PY).parent / "ray")
    env = {**os.environ, "RAY_USAGE_STATS_ENABLED": "0"}
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    try:
        time.sleep(0.2)
        for cmd in (
            [
                ray,
                "start",
                "--head",
                "--port",
                str(port),
                "--node-ip-address",
                "127.0.0.1",
                "--num-cpus",
                "1",
                "--include-dashboard",
                "false",
                "--temp-dir",
                str(tmp / "h"),
            ],
            [
                ray,
                "start",
                "--address",
                f"127.0.0.1:{port}",
                "--num-cpus",
                "1",
                "--temp-dir",
                str(tmp / "w"),
            ],
        ):
            res = subprocess.run(
                [*inside, *cmd], env=env, capture_output=True, text=True, timeout=120
            )
            assert res.returncode == 0, res.stderr[-2000:]
        address = f"127.0.0.1:{port}"
        # `ray start` returns before the worker's raylet has registered with the head; a sweep
        # started earlier sees one node and runs every trial there
        wait_for(lambda: alive_nodes(inside, address) == 2, 90, "the worker node to join")
        yield inside, address
    finally:
        pids = _netns_pids(holder.pid)
        for sig in (signal.SIGTERM, signal.SIGKILL):
            for pid in pids:
                try:
                    os.kill(pid, sig)
                except ProcessLookupError:
                    pass
            time.sleep(1.0)
        holder.kill()
        holder.wait()


@pytest.mark.slow
def test_cluster_sweep_interrupted_and_resumed(tmp_path, loopback_cluster):
    inside, address = loopback_cluster
    sweep = write_sweep(tmp_path / "c.yaml", 2048, seeds=3)
    storage = tmp_path / "sweeps"
    proc = cli(str(sweep), "--address", address, "--storage", str(storage), prefix=inside)
    try:
        sweep_dir = wait_for(lambda: next(storage.glob("t__*"), None), 120, "the sweep dir")
        tune_dir = sweep_dir / "tune"

        def one_done_one_running():
            kinds = {
                n: [r["kind"] for r in rows(tune_dir / n)] for n in ("seed0", "seed1", "seed2")
            }
            done = [n for n, k in kinds.items() if "final" in k]
            running = [n for n, k in kinds.items() if k and "final" not in k]
            return (done, running) if done and running else None

        done, _running = wait_for(one_done_one_running, 180, "one trial done, one running")
        proc.send_signal(signal.SIGTERM)
        code, out, err = finish(proc, 120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert code == 130, err[-3000:]
    assert f"--resume {sweep_dir}" in err
    assert "Ray has 2 CPUs" in out, out[-3000:]
    assert alive_nodes(inside, address) == 2, "the worker node left the cluster during the sweep"
    before = {n: (sweep_dir / "trials" / n / "summary.json").stat().st_mtime_ns for n in done}
    nrows = {n: len(rows(tune_dir / n)) for n in done}

    code, out, err = finish(cli("--resume", str(sweep_dir), "--address", address, prefix=inside))
    assert code == 0, err[-3000:]
    for n in done:  # finished trials are not re-run
        assert (sweep_dir / "trials" / n / "summary.json").stat().st_mtime_ns == before[n]
        assert len(rows(tune_dir / n)) == nrows[n]
    results = json.loads((sweep_dir / "results.json").read_text())
    assert [t["status"] for t in results["trials"]] == ["done"] * 3
    finals = [
        next(r for r in rows(tune_dir / n) if r["kind"] == "final")
        for n in ("seed0", "seed1", "seed2")
    ]
    assert len({f["node_id"] for f in finals}) == 2, "trials did not use both nodes"
    assert "95% CI of IQM" in out


REFIT = """
import sys
from pathlib import Path
import ray
from quadgym.sweeps import runner
sweep_dir = Path(sys.argv[1])
spec = runner.load_sweep_dir(sweep_dir)
runner.start_ray(None)
runner.make_tuner(spec, sweep_dir).fit()
ray.shutdown()
"""


@pytest.mark.slow
def test_a_trial_whose_run_ended_is_reported_not_trained_again(tmp_path):
    """Tune restarts a trial whose end its saved state missed (interrupted between the final
    report and the state's save): the ended run directory is not retrained or rewritten, and
    its final evaluation is reported from summary.json."""
    sweep = write_sweep(tmp_path / "s.yaml", 512)
    storage = tmp_path / "sweeps"
    code, _, err = finish(cli(str(sweep), "--storage", str(storage)))
    assert code == 0, err[-3000:]
    (sweep_dir,) = storage.iterdir()
    run = sweep_dir / "trials" / "seed0"
    stamps = {f: (run / f).stat().st_mtime_ns for f in ("summary.json", "model.zip")}
    (sweep_dir / "tune").rename(sweep_dir / "tune.old")  # a Tune state that never saw the end
    (sweep_dir / "tune").mkdir()
    res = subprocess.run(
        [PY, "-c", REFIT, str(sweep_dir)], capture_output=True, text=True, timeout=240
    )
    assert res.returncode == 0, res.stderr[-3000:]
    assert {f: (run / f).stat().st_mtime_ns for f in stamps} == stamps, "the ended run was rerun"
    (final,) = rows(sweep_dir / "tune" / "seed0")
    summary = json.loads((run / "summary.json").read_text())
    assert final["kind"] == "final" and final["timesteps"] == 512
    assert final["success_rate"] == summary["final_eval"]["success_rate"]
    assert final["wall_time_s"] == summary["wall_time_s"]


@pytest.mark.slow
def test_search_with_optuna_and_asha_writes_the_best_config(tmp_path):
    space = {
        "ppo.learning_rate": {"loguniform": [1.0e-4, 1.0e-3]},
        "ppo.n_epochs": {"randint": [1, 3]},
        "ppo.policy_kwargs.activation_fn": {"choice": ["tanh", "relu"]},
    }
    asha = {"type": "asha", "grace_period": 512, "reduction_factor": 2}
    search = {
        "space": space,
        "metric": "final_error_median_m",
        "num_samples": 4,
        "scheduler": asha,
    }
    sweep = write_sweep(tmp_path / "s.yaml", 1536, search=search)
    storage = tmp_path / "sweeps"
    code, out, err = finish(cli(str(sweep), "--storage", str(storage)))
    assert code == 0, err[-3000:]
    (sweep_dir,) = storage.iterdir()
    results = json.loads((sweep_dir / "results.json").read_text())
    assert len(results["trials"]) == 4
    for t in results["trials"]:
        p = t["params"]
        assert 1e-4 <= p["ppo.learning_rate"] <= 1e-3 and p["ppo.n_epochs"] in (1, 2)
        cfg = load_train_config(Path(t["run_dir"]) / "config.yaml")
        assert cfg.ppo.learning_rate == pytest.approx(p["ppo.learning_rate"])
        assert cfg.ppo.policy_kwargs.activation_fn == p["ppo.policy_kwargs.activation_fn"]
        # a trial ASHA stopped still ends as a complete run directory (model, summary)
        summary = json.loads((Path(t["run_dir"]) / "summary.json").read_text())
        assert (Path(t["run_dir"]) / "model.zip").is_file()
        if t["status"] == "stopped":
            assert summary["stopped_early_at"] == summary["timesteps"] < 1536, summary
    scored = [t for t in results["trials"] if "final_error_median_m" in t["last"]]
    best = min(scored, key=lambda t: t["last"]["final_error_median_m"])
    assert results["best"]["trial"] == best["trial"]
    best_cfg = load_train_config(sweep_dir / "best_config.yaml")
    assert best_cfg == load_train_config(Path(best["run_dir"]) / "config.yaml")
    assert f"best trial: {best['trial']}" in out


@pytest.mark.slow
def test_time_to_target_search_stops_trials_at_the_target(tmp_path):
    # 1e3 m is reached by the first evaluation, 1e-9 m never: the first trial stops there and
    # reports that evaluation's wall time, the second runs to the end and reports the penalty.
    for name, error_m, stops in (("reach", 1.0e3, True), ("never", 1.0e-9, False)):
        search = {
            "space": {"ppo.n_epochs": {"choice": [1]}},
            "metric": "time_to_target_s",
            "num_samples": 1,
            "algorithm": "random",
        }
        storage = tmp_path / name
        target = {"success_rate": 0.0, "final_error_median_m": error_m}
        sweep = write_sweep(tmp_path / f"{name}.yaml", 1024, search=search, target=target)
        code, _out, err = finish(cli(str(sweep), "--storage", str(storage)), timeout=400)
        assert code == 0, err[-3000:]
        (sweep_dir,) = storage.iterdir()
        (trial,) = json.loads((sweep_dir / "results.json").read_text())["trials"]
        summary = json.loads((Path(trial["run_dir"]) / "summary.json").read_text())
        evals = [r for r in rows(sweep_dir / "tune" / trial["trial"]) if r["kind"] == "eval"]
        final = next(r for r in rows(sweep_dir / "tune" / trial["trial"]) if r["kind"] == "final")
        if stops:
            assert summary["stopped_early_at"] == evals[0]["timesteps"] == 256, summary
            assert final["time_to_target_s"] == evals[0]["train_time_s"]
            assert 0 < evals[0]["train_time_s"] < evals[0]["wall_time_s"]
            assert final["steps_to_target"] == 256
            assert trial["time_to_target_s"] == evals[0]["train_time_s"]  # results.json
        else:
            assert summary["stopped_early_at"] is None and summary["timesteps"] == 1024
            # unreached: worse than any time, by how many decades the error misses the bound
            gap = 1 + math.log10(evals[-1]["final_error_median_m"] / 1.0e-9)
            assert gap > 9 and final["time_to_target_s"] == pytest.approx(UNREACHED_S * gap)
            assert final["steps_to_target"] == pytest.approx(2 * 1024 * gap)
            assert trial["time_to_target_s"] is None and trial["steps_to_target"] is None


def test_start_points_reach_optuna_under_tunes_flattened_names(tmp_path):
    from quadgym.sweeps.runner import _search_config, require_ray

    require_ray()
    start = {"ppo.learning_rate": 5.0e-4, "ppo.n_epochs": 2}
    search = {
        "space": {
            "ppo.learning_rate": {"loguniform": [1.0e-4, 1.0e-3]},
            "ppo.n_epochs": {"randint": [1, 3]},
        },
        "metric": "final_error_median_m",
        "start_points": [start],
    }
    spec = load_sweep(write_sweep(tmp_path / "s.yaml", 512, search=search))
    optuna = _search_config(spec)["search_alg"]
    # Tune hands the sampler the param space {"search": {...}} flattened with "/"
    assert optuna._points_to_evaluate == [{f"search/{k}": v for k, v in start.items()}]
    bad = {**search, "start_points": [{"ppo.learning_rate": 5.0e-4}]}
    with pytest.raises(ConfigError, match=r"start_points\[0\].*ppo\.n_epochs"):
        load_sweep(write_sweep(tmp_path / "b.yaml", 512, search=bad))


def test_target_shortfall_ranks_closer_evaluations_first():
    t = Target(success_rate=0.95, final_error_median_m=0.02)
    rows = [
        {"success_rate": 0.0, "final_error_median_m": 2.0},
        {"success_rate": 0.5, "final_error_median_m": 0.2},
        {"success_rate": 1.0, "final_error_median_m": 0.05},
        {"success_rate": 1.0, "final_error_median_m": 0.02},
    ]
    gaps = [t.shortfall(r) for r in rows]
    assert gaps == sorted(gaps, reverse=True) and gaps[-1] == 0.0 and t.reached(rows[-1])
    assert gaps[0] == pytest.approx(0.95 + 2.0) and gaps[2] == pytest.approx(math.log10(2.5))
    assert t.shortfall({"success_rate": 1.0, "final_error_median_m": float("nan")}) > 10


def test_a_bad_search_target_is_one_line_naming_the_field(tmp_path, capsys):
    search = {
        "space": {"ppo.n_epochs": {"choice": [1]}},
        "metric": "time_to_target_s",
    }
    sweep = write_sweep(tmp_path / "s.yaml", 512, search=search, target={"success_rate": 1.5})
    assert main([str(sweep), "--storage", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert "target.success_rate" in err and "<= 1" in err and len(err.splitlines()) == 1
    assert not (tmp_path / "out").exists()


def test_shipped_sweep_files_are_valid():
    seeds = load_sweep("hover_seeds")
    assert [t.name for t in seeds.trials] == [f"seed{k}" for k in range(5)]
    assert seeds.base_config == load_train_config("hover_ppo", ["train.progress_bar=false"])
    search = load_sweep("hover_search")
    assert search.search is not None and search.search.scheduler.type == "asha"
    assert search.search.metric == "steps_to_95_success" and search.search.mode == "min"
    fast = load_sweep("hover_fast")
    assert fast.search.metric == "time_to_target_s" and fast.search.mode == "min"
    assert fast.target.reached({"success_rate": 0.95, "final_error_median_m": 0.02})
    assert not fast.target.reached({"success_rate": 1.0, "final_error_median_m": 0.021})
    assert load_sweep("hover_seeds").target == fast.target
    assert fast.resources.max_concurrent_trials == 1  # each trial timed alone


def test_an_unwritable_storage_is_refused_before_ray_starts(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    sweep = write_sweep(tmp_path / "s.yaml", 512)
    assert main([str(sweep), "--storage", str(blocker / "sweeps")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--storage" in err and "is a file" in err, err
    assert "ray" not in sys.modules or not sys.modules["ray"].is_initialized()
