"""Evaluation grids (issue 9): Cartesian cells, fixed conditions, per-cell rows, presets."""

from __future__ import annotations

import csv
import dataclasses
import json

import pytest

from quadgym.cli.evaluate import main
from quadgym.config import ConfigError, dump_yaml, to_dict
from quadgym.dynamics import QuadrotorParams
from quadgym.envs import load_task_config
from quadgym.evaluation import EvalRequest, RequestError, parse_grid, resolve
from quadgym.evaluation.grid import PRESETS, preset_grids
from quadgym.evaluation.results import winners
from quadgym.tasks.config import TaskConfig

SHORT = ["--set", "episode_s=1", "--episodes", "4", "--seed", "3"]


def _rows(out):
    return json.loads((out / "metrics.json").read_text())


def test_grid_is_the_cartesian_product_last_axis_fastest():
    grid = parse_grid(["mass=0.7,1,1.3", "wind.mean_speed_m_s=0,2"])
    assert grid.shape == (3, 2) and grid.params == ("mass", "wind.mean_speed_m_s")
    cells = grid.cells()
    assert cells[:3] == [
        {"mass": 0.7, "wind.mean_speed_m_s": 0},
        {"mass": 0.7, "wind.mean_speed_m_s": 2},
        {"mass": 1, "wind.mean_speed_m_s": 0},
    ]
    assert len({tuple(c.values()) for c in cells}) == 6
    assert grid.label(cells[1]) == "mass=0.7,wind.mean_speed_m_s=2"


@pytest.mark.parametrize(
    ("specs", "match"),
    [
        ([], "at least one"),
        (["mass"], "PARAM=v1"),
        (["mass=1,2", "mass=3"], "same parameter"),
        (["mass=1,2", "vehicle.mass_kg=2"], "same parameter"),
        (["inertia=1", "ixx_kg_m2=0.01"], "same parameter"),
        (["vehicle.wings=1"], "unknown vehicle field 'wings'"),
        (["mass=-1,1"], "scale factors must be > 0"),
        (
            ["tau_motor=1,2,3,4,5,6,7,8,9,10,11", "mass=" + ",".join(map(str, range(1, 1000)))],
            "cells; at most",
        ),
    ],
)
def test_bad_grid_syntax_is_a_clear_error(specs, match):
    with pytest.raises(ConfigError, match=match):
        parse_grid(specs)


def test_grid_writes_one_row_per_cell_and_agent_with_the_cells_settings(tmp_path):
    out = tmp_path / "grid"
    argv = [
        "--controller",
        "lqr-rigid",
        "lqr-lag",
        "--grid",
        "mass=0.8,1.2",
        "wind.mean_speed_m_s=0,3",
        "--out",
        str(out),
        *SHORT,
    ]
    assert main(argv) == 0
    doc = _rows(out)
    nominal = QuadrotorParams.default()
    rows = doc["rows"]
    assert len(rows) == 2 * 2 * 2
    assert sorted(
        (r["agent"], r["cell"]["mass"], r["cell"]["wind.mean_speed_m_s"]) for r in rows
    ) == sorted((a, m, w) for a in ("lqr-rigid", "lqr-lag") for m in (0.8, 1.2) for w in (0, 3))
    assert {r["episodes"] for r in rows} == {4} and {r["seed"] for r in rows} == {3}
    cells = {c["cell_index"]: c for c in doc["cells"]}
    for r in rows:
        cell = cells[r["cell_index"]]
        assert cell["cell"] == r["cell"]
        assert cell["plant"]["mass_kg"] == pytest.approx(nominal.mass_kg * r["cell"]["mass"])
        assert cell["plant"]["ixx_kg_m2"] == nominal.ixx_kg_m2
        assert cell["task"]["wind"]["mean_speed_m_s"] == r["cell"]["wind.mean_speed_m_s"]
        assert cell["task"]["wind"]["enabled"] is True  # a wind axis turns the wind on
    with open(out / "metrics.csv", newline="") as fh:
        flat = list(csv.DictReader(fh))
    assert len(flat) == 8 and {"cell_mass", "cell_wind.mean_speed_m_s"} <= set(flat[0])
    assert doc["grid"]["shape"] == [2, 2] and doc["complete"] is True
    assert len(doc["winners"]) == 4
    for png in ("heatmap_lqr-rigid.png", "heatmap_lqr-lag.png", "winner.png"):
        assert (out / png).read_bytes()[:4] == b"\x89PNG"
    assert not (out / "mass=0.8,wind.mean_speed_m_s=0").exists()  # no per-cell plots by default


def test_winner_is_best_success_then_error_with_ties():
    def row(agent, cell, s, e):
        return {
            "agent": agent,
            "cell_index": cell,
            "cell": {"x": cell},
            "success_rate": s,
            "final_error_median_m": e,
        }

    rows = [
        row("a", 0, 0.9, 0.05),
        row("b", 0, 1.0, 0.5),
        row("a", 1, 1.0, 0.01),
        row("b", 1, 1.0, 0.0100001),
        row("a", 2, 0.0, None),
        row("b", 2, 0.0, 3.0),
    ]
    assert [w["winners"] for w in winners(rows)] == [["b"], ["a", "b"], ["b"]]


def _randomized_config(tmp_path):
    data = to_dict(load_task_config("hover", episode_s=1.0))
    data["randomization"] = {"mass": 0.3, "tau_motor": 0.3}
    path = tmp_path / "randomized.yaml"
    path.write_text(dump_yaml(data))
    return path


def test_training_randomization_is_off_in_evaluation_unless_asked(tmp_path):
    path = _randomized_config(tmp_path)
    req = EvalRequest(config=str(path), controller=("lqr-lag",), episodes=2, sweep="mass=1.0")
    off = resolve(req, warn=lambda _: None)
    cfg = off.conditions[0][0].config
    assert not cfg.randomization.enabled and cfg.randomization.mass == 0.0
    assert any("randomization switched off" in n and "mass=0.3" in n for n in off.notes)
    kept = resolve(dataclasses.replace(req, keep_randomization=True), warn=lambda _: None)
    assert kept.conditions[0][0].config.randomization.mass == 0.3 and not kept.notes
    explicit = resolve(
        dataclasses.replace(req, overrides=("randomization.k_f=0.2",)), warn=lambda _: None
    )
    r = explicit.conditions[0][0].config.randomization
    assert (r.k_f, r.mass) == (0.2, 0.0)  # asked for on the command line: kept
    again = resolve(
        dataclasses.replace(req, overrides=("randomization.mass=0.3",)), warn=lambda _: None
    )
    assert again.conditions[0][0].config.randomization.mass == 0.3
    # the note names what it switched off (tau_motor), not the value set again (mass)
    assert [n for n in again.notes if "switched off" in n and "tau_motor=0.3" in n]
    assert not [n for n in again.notes if "mass=0.3" in n]
    # and it matters: the same seeded episodes end differently with randomization kept
    outs = {}
    for flag in ([], ["--keep-randomization"]):
        outs[bool(flag)] = tmp_path / f"out{len(flag)}"
        argv = [
            "--config",
            str(path),
            "--controller",
            "lqr-lag",
            "--episodes",
            "16",
            "--no-plots",
            "--out",
            str(outs[bool(flag)]),
            *flag,
        ]
        assert main(argv) == 0
    a, b = (_rows(outs[k])["rows"][0] for k in (False, True))
    assert a["final_error_mean_m"] != b["final_error_mean_m"]
    assert _rows(outs[False])["cells"][0]["task"]["randomization"]["mass"] == 0.0


def test_unknown_grid_key_and_syntax_errors_exit_2(tmp_path, capsys):
    assert main(["--grid", "wind.nope=1,2", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert "--grid" in err and "wind.nope" in err and "unknown" in err
    assert main(["--grid", "mass=1,,2", "--out", str(tmp_path / "x")]) == 2
    assert "--grid" in capsys.readouterr().err
    assert main(["--grid", "mass=1,2", "--set", "vehicle.mass_kg=3"]) == 2
    assert "--set vehicle.mass_kg change the same field" in capsys.readouterr().err
    assert main(["--preset", "robustnes"]) == 2
    assert "unknown preset 'robustnes'" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_robustness_preset_table_and_mass_x_wind(tmp_path):
    assert set(PRESETS["robustness"]) == {
        "mass_x_wind",
        "tau_motor_x_latency",
        "motor_asymmetry_x_mass",
    }
    grids = preset_grids("robustness")
    assert [g.shape for g in grids] == [(5, 3), (3, 3), (3, 3)]
    keys = {f.name for f in dataclasses.fields(TaskConfig)}
    missing = [k for k in ("latency", "asymmetry") if k not in keys]
    req = EvalRequest(preset="robustness", controller=("lqr-lag",), episodes=1)
    if missing:  # the keys land with the robustness work: until then a clear error
        with pytest.raises(RequestError, match=f"unknown config key '{missing[0]}'"):
            resolve(req, warn=lambda _: None)
    else:
        assert [len(c) for c in resolve(req, warn=lambda _: None).conditions] == [15, 9, 9]
    out = tmp_path / "preset"
    argv = [
        "--preset",
        "robustness/mass_x_wind",
        "--controller",
        "lqr-lag",
        "--episodes",
        "2",
        "--set",
        "episode_s=0.4",
        "--no-plots",
        "--out",
        str(out),
    ]
    assert main(argv) == 0
    rows = _rows(out / "mass_x_wind")["rows"]
    assert len(rows) == 15 and {r["grid"] for r in rows} == {"mass_x_wind"}
