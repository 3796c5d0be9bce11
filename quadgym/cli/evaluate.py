"""``quadgym-evaluate``: compare trained policies and LQR baselines on the same episodes.

Every agent flies the same ``--episodes`` episodes (one vectorized env, ``reset(seed)``), so
initial states, waypoints and wind draws are shared. Output in ``--out``:

``metrics.json``  settings, the resolved task config and one row per agent (per sweep value)
``metrics.csv``   the same rows, flat (``reason_<r>`` columns for the end reasons)
``*.png``         trajectories_3d, trajectories_axes (per-axis error vs time),
                  error_vs_time, summary (bars); with ``--sweep`` one subdirectory
                  ``PARAM=VALUE/`` per value plus ``sweep.png``
``trajectories.npz`` (``--save-trajectories``) the recorded arrays

Metric definitions: :mod:`quadgym.evaluation.metrics`. Sweep syntax:
:mod:`quadgym.evaluation.sweep`. Fairness: a vehicle change (``--sweep mass=...`` or
``--set vehicle.mass_kg=...``) changes the simulated plant only; the env interface stays
nominal and the LQR keeps its nominal design unless ``--lqr-retune``.

Exit codes: 0 success, 2 bad arguments (the message names the argument).
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import sys
import time
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from quadgym.config import (
    ConfigError,
    atomic_write_bytes,
    atomic_write_text,
    deep_merge,
    load_yaml,
    parse_overrides,
    resolve_config_path,
    to_dict,
)

PROG = "quadgym-evaluate"
CONTROLLERS = ("lqr", "lqr-rigid", "lqr-lag")
TABLE = (  # (column title, row key, format)
    ("success", "success_rate", "{:.1%}"),
    ("crash", "crash_rate", "{:.1%}"),
    ("final med [m]", "final_error_median_m", "{:.3g}"),
    ("final p95 [m]", "final_error_p95_m", "{:.3g}"),
    ("rms [m]", "rms_error_mean_m", "{:.3f}"),
    ("settle med [s]", "settling_time_median_s", "{:.2f}"),
    ("overshoot [m]", "overshoot_mean_m", "{:.3f}"),
    ("max tilt [deg]", "max_tilt_mean_deg", "{:.1f}"),
    ("effort", "effort_mean", "{:.4f}"),
    ("smooth", "smoothness_mean", "{:.2e}"),
)
WAYPOINT_TABLE = (
    ("wp time [s]", "waypoint_time_median_s", "{:.2f}"),
    ("wp reached", "waypoints_reached_mean", "{:.2f}"),
)


class UsageError(Exception):
    """A bad command-line input; ``arg`` names the argument."""

    def __init__(self, arg: str, message: str) -> None:
        super().__init__(f"{arg}: {message}")
        self.arg = arg


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}")
    return value


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}")
    return value


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (also documents every option)."""
    p = argparse.ArgumentParser(
        prog=PROG,
        description="Evaluate PPO runs and LQR baselines on the same seeded episodes; write "
        "metrics.json, metrics.csv and PNG plots.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="examples:\n"
        f"  {PROG} --controller lqr --episodes 100\n"
        f"  {PROG} --policy runs/hover_ppo/20250101-120000 --controller lqr --out eval/hover\n"
        f"  {PROG} --policy RUN --controller lqr --sweep mass=0.7,1.0,1.3\n"
        f"  {PROG} --controller lqr --sweep wind.mean_speed_m_s=0,2,4 --episodes 50\n"
        "\noutputs (in --out): metrics.json, metrics.csv, trajectories_3d.png,\n"
        "  trajectories_axes.png, error_vs_time.png, summary.png; with --sweep one\n"
        "  PARAM=VALUE/ directory of plots per value and sweep.png.\n"
        "fairness: every agent flies the same seeded episodes (starts, waypoints, wind).\n"
        "  A vehicle change (--sweep mass=..., --set vehicle.mass_kg=...) changes only the\n"
        "  simulated plant: the action/observation interface stays nominal and the LQR\n"
        "  keeps its nominal design unless --lqr-retune.\n"
        "exit codes: 0 ok, 2 bad arguments.\n",
    )
    p.add_argument(
        "--policy",
        action="extend",
        nargs="+",
        default=[],
        metavar="RUN_DIR",
        help="training run directory (model.zip, vecnormalize.pkl, config.yaml), "
        "its best/ subdirectory, or a model .zip; repeatable",
    )
    p.add_argument(
        "--best", action="store_true", help="use best/best_model.zip of every --policy run"
    )
    p.add_argument(
        "--controller",
        action="extend",
        nargs="+",
        default=[],
        choices=CONTROLLERS,
        help="baseline: lqr (= both designs), lqr-rigid, lqr-lag; default lqr when "
        "no --policy is given",
    )
    p.add_argument(
        "--task",
        choices=("hover", "waypoint"),
        default=None,
        help="task (default: the run's, else hover); with --policy or --config it "
        "only sets the 'task' key",
    )
    p.add_argument(
        "--config",
        metavar="YAML",
        help="task config file (replaces the run's config.yaml 'env' section)",
    )
    p.add_argument(
        "--set",
        action="extend",
        nargs="+",
        default=[],
        dest="overrides",
        metavar="KEY=VALUE",
        help="config override, e.g. wind.enabled=true, episode_s=5; vehicle.FIELD=V "
        "changes the simulated plant only (like a one-value sweep)",
    )
    p.add_argument(
        "--episodes",
        type=_positive_int,
        default=100,
        metavar="N",
        help="episodes per agent (all run at once; default 100)",
    )
    p.add_argument("--seed", type=int, default=0, metavar="S", help="reset seed (default 0)")
    p.add_argument(
        "--out", metavar="DIR", default=None, help="output directory (default evals/<task>-<time>)"
    )
    p.add_argument(
        "--sweep",
        metavar="PARAM=V1,V2,...",
        help="repeat the comparison for each value: mass=0.7,1,1.3 (x nominal; also "
        "inertia, k_f, k_m, tau_motor, motor_gain), vehicle.mass_kg=2,2.677 "
        "(absolute), or a task key such as wind.mean_speed_m_s=0,2,4",
    )
    p.add_argument(
        "--lqr-retune",
        action="store_true",
        help="design the LQR on the changed plant (an oracle); default: the LQR "
        "keeps its design on the nominal model",
    )
    p.add_argument(
        "--lqr-config",
        metavar="YAML",
        default=None,
        help="LQR weights file (default the packaged controller/lqr.yaml)",
    )
    p.add_argument(
        "--settle-tol",
        type=_positive_float,
        default=None,
        metavar="M",
        help="settling tolerance in m (default termination.success_radius_m)",
    )
    p.add_argument(
        "--samples",
        type=int,
        default=5,
        metavar="K",
        help="sample episodes drawn in the trajectory plots (default 5)",
    )
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    p.add_argument(
        "--save-trajectories",
        action="store_true",
        help="also write trajectories.npz (recorded arrays per agent)",
    )
    return p


# --------------------------------------------------------------------------- resolution
def _load_policies(paths: Sequence[str], best: bool) -> list:
    from quadgym.evaluation.agents import PPOAgent

    agents = []
    for path in paths:
        try:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                agent = PPOAgent.from_run(path, best=best)
            for w in caught:
                print(f"{PROG}: warning: --policy {path}: {w.message}", file=sys.stderr)
        except FileNotFoundError as exc:
            raise UsageError("--policy", str(exc)) from exc
        except (ValueError, ConfigError) as exc:
            raise UsageError("--policy", f"{path}: {exc}") from exc
        except Exception as exc:
            raise UsageError("--policy", f"{path}: cannot load the model: {exc}") from exc
        agents.append(agent)
    names = [a.name for a in agents]
    for i, agent in enumerate(agents):
        if names.count(agent.name) > 1:
            agent.name = f"{agent.name}-{i + 1}"
    return agents


def _base_config(args, policies) -> tuple[dict[str, Any], str]:
    """The task config mapping before --set/--sweep, and where it came from."""
    if args.config is not None:
        try:
            base, source = load_yaml(resolve_config_path(args.config, "task")), args.config
        except (ConfigError, OSError) as exc:
            raise UsageError("--config", str(exc)) from exc
    else:
        with_env = [a for a in policies if "env" in a.run_config]
        if with_env:
            base, source = dict(with_env[0].run_config["env"]), f"{with_env[0].files.config}"
            others = [a.name for a in with_env[1:] if a.run_config["env"] != base]
            if others:
                print(
                    f"{PROG}: warning: --policy runs {others} were trained on other task "
                    f"configs; evaluating all on {source}",
                    file=sys.stderr,
                )
        else:
            task = args.task or "hover"
            base, source = load_yaml(resolve_config_path(task, "task")), f"packaged {task}"
    if args.task is not None:
        base = {**base, "task": args.task}
    return base, source


def _point_setup(args, base, set_task, set_vehicle, sweep, value, notes: list[str]):
    """Task config, nominal vehicle and plant for one sweep value (or no sweep); messages
    about automatic config changes are appended to ``notes``."""
    from quadgym.dynamics import QuadrotorParams
    from quadgym.envs.vector import load_task_config
    from quadgym.evaluation.sweep import apply_vehicle_changes

    try:
        cfg_set = load_task_config(config=deep_merge(base, set_task))
        nominal = QuadrotorParams.from_yaml(cfg_set.vehicle)
    except (ConfigError, ValueError, TypeError) as exc:
        arg = "--set" if set_task else ("--config" if args.config else "--policy")
        raise UsageError(arg, str(exc)) from exc
    cfg, vehicle = cfg_set, dict(set_vehicle)
    if sweep is not None:
        task_ch, veh_ch = sweep.changes(value)
        if sweep.kind == "task" and sweep.key.startswith("wind.") and sweep.key != "wind.enabled":
            if not cfg.wind.enabled and "enabled" not in set_task.get("wind", {}):
                task_ch = deep_merge(task_ch, {"wind": {"enabled": True}})
                _note(notes, f"--sweep {sweep.param}: wind.enabled set to true")
        try:
            cfg = load_task_config(config=deep_merge(deep_merge(base, set_task), task_ch))
            if cfg.vehicle != cfg_set.vehicle:
                nominal = QuadrotorParams.from_yaml(cfg.vehicle)
        except (ConfigError, ValueError, TypeError) as exc:
            raise UsageError("--sweep", f"{sweep.label(value)}: {exc}") from exc
        vehicle |= veh_ch
    plant = None
    if vehicle:
        arg = "--sweep" if sweep is not None and sweep.kind != "task" else "--set"
        try:
            plant = apply_vehicle_changes(nominal, vehicle)
        except (ConfigError, ValueError, TypeError) as exc:
            raise UsageError(arg, str(exc)) from exc
    return cfg, nominal, plant


def _note(notes: list[str], text: str) -> None:
    if text not in notes:
        notes.append(text)
        print(f"{PROG}: note: {text}", file=sys.stderr)


# --------------------------------------------------------------------------- output
def _jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def _flat_row(row: dict[str, Any]) -> dict[str, Any]:
    flat: dict[str, Any] = {}
    for key, value in row.items():
        if key == "reasons":
            for r, count in value.items():
                flat[f"reason_{r}"] = count
        elif isinstance(value, dict):
            for k, v in value.items():
                flat[f"{key}_{k}"] = v
        else:
            flat[key] = value
    return flat


def write_csv(path: Path, rows: Sequence[dict[str, Any]]) -> None:
    """Rows (flattened) as CSV; NaN stays ``nan``; written atomically."""
    flat = [_flat_row(r) for r in rows]
    columns = list(dict.fromkeys(k for r in flat for k in r))
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=columns, lineterminator="\n")
    writer.writeheader()
    for r in flat:
        writer.writerow({k: r.get(k, "") for k in columns})
    atomic_write_text(path, buf.getvalue())


def format_table(rows: Sequence[dict[str, Any]], sweep_param: str | None = None) -> str:
    """A plain-text table: one line per agent (per sweep value)."""
    cols = list(TABLE)
    if any(r.get("task") == "waypoint" for r in rows):
        cols += list(WAYPOINT_TABLE)
    head = ["agent"] + ([sweep_param] if sweep_param else []) + [c[0] for c in cols]
    lines = []
    for r in rows:
        cells = [str(r["agent"])]
        if sweep_param:
            cells.append(str(r.get("sweep_value")))
        for _, key, fmt in cols:
            v = r.get(key, math.nan)
            cells.append(
                "n/a"
                if v is None or (isinstance(v, float) and not math.isfinite(v))
                else fmt.format(v)
            )
        lines.append(cells)
    widths = [max(len(h), *(len(c[i]) for c in lines)) for i, h in enumerate(head)]
    fmt_line = lambda cells: "  ".join(  # noqa: E731
        c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(cells, widths))
    )
    sep = "  ".join("-" * w for w in widths)
    return "\n".join([fmt_line(head), sep, *(fmt_line(c) for c in lines)])


def _save_npz(path: Path, trajs) -> None:
    arrays = {}
    for tr in trajs:
        for name in (
            "position",
            "target",
            "attitude",
            "velocity",
            "actions",
            "rotor_commands",
            "length",
            "success",
            "final_distance",
            "initial_state",
        ):
            arrays[f"{tr.agent}/{name}"] = getattr(tr, name)
        arrays[f"{tr.agent}/reason"] = np.asarray(tr.reason, dtype=str)
    arrays["dt"] = np.array(trajs[0].dt)
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    atomic_write_bytes(path, buf.getvalue())


def _dir_name(label: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "._=-" else "_" for ch in label)


# --------------------------------------------------------------------------- main
def run(args, argv: Sequence[str]) -> int:
    """Resolve everything (UsageError on bad input), then evaluate and write the outputs."""
    from quadgym.evaluation.agents import make_lqr_agents
    from quadgym.evaluation.metrics import evaluate_trajectories
    from quadgym.evaluation.rollout import compare, make_env
    from quadgym.evaluation.sweep import parse_sweep, split_vehicle_overrides

    if args.samples < 0:
        raise UsageError("--samples", f"expected an integer >= 0, got {args.samples}")
    policies = _load_policies(args.policy, args.best)
    controllers = list(dict.fromkeys(args.controller or ([] if policies else ["lqr"])))
    if "lqr" in controllers:
        controllers = [c for c in controllers if c not in ("lqr-rigid", "lqr-lag")]
    base, source = _base_config(args, policies)
    try:
        set_task, set_vehicle = split_vehicle_overrides(parse_overrides(args.overrides))
    except ConfigError as exc:
        raise UsageError("--set", str(exc)) from exc
    sweep = None
    if args.sweep is not None:
        try:
            sweep = parse_sweep(args.sweep)
        except ConfigError as exc:
            raise UsageError("--sweep", str(exc)) from exc
    if args.lqr_config is not None:
        try:
            resolve_config_path(args.lqr_config, "controller")
        except ConfigError as exc:
            raise UsageError("--lqr-config", str(exc)) from exc

    values = sweep.values if sweep is not None else (None,)
    notes: list[str] = []
    points = [
        (v, *_point_setup(args, base, set_task, set_vehicle, sweep, v, notes)) for v in values
    ]
    # Compatibility and baseline construction before any rollout: bad input fails fast.
    for _, cfg, nominal, _ in points:
        env = make_env(cfg, 1, vehicle=nominal)
        for agent in policies:
            try:
                agent.check(env)
            except ValueError as exc:
                raise UsageError("--policy", str(exc)) from exc
    for _, _, nominal, _ in points[:1]:
        for spec in controllers:
            try:
                make_lqr_agents(spec, params=nominal, config_path=args.lqr_config)
            except (ConfigError, ValueError) as exc:
                raise UsageError(
                    "--lqr-config" if args.lqr_config else "--controller", str(exc)
                ) from exc

    cfg0 = points[0][1]
    out = (
        Path(args.out)
        if args.out
        else Path("evals") / (f"{cfg0.task}-{time.strftime('%Y%m%d-%H%M%S')}")
    )
    out.mkdir(parents=True, exist_ok=True)
    rows: list[dict[str, Any]] = []
    written: list[Path] = []
    for value, cfg, nominal, plant in points:
        design_params = plant if (args.lqr_retune and plant is not None) else nominal
        lqrs = [
            a
            for spec in controllers
            for a in make_lqr_agents(spec, params=design_params, config_path=args.lqr_config)
        ]
        agents = [*policies, *lqrs]
        t0 = time.perf_counter()
        trajs = compare(agents, cfg, args.episodes, args.seed, plant=plant, vehicle=nominal)
        elapsed = time.perf_counter() - t0
        label = sweep.label(value) if sweep is not None else ""
        point_rows = []
        for agent, tr in zip(agents, trajs):
            row, _ = evaluate_trajectories(tr, args.settle_tol)
            kind = "ppo" if agent in policies else "lqr"
            extra: dict[str, Any] = {"kind": kind}
            if sweep is not None:
                extra |= {"sweep_param": sweep.param, "sweep_value": value}
            if kind == "lqr":
                extra["lqr_design_model"] = "plant" if design_params is plant else "nominal"
            row = {"agent": row.pop("agent"), **extra, **row, "seed": args.seed}
            point_rows.append(row)
        rows += point_rows
        print(
            f"{PROG}: {label + ': ' if label else ''}{len(agents)} agents x "
            f"{args.episodes} episodes in {elapsed:.1f} s",
            file=sys.stderr,
        )
        sub = out / _dir_name(label) if sweep is not None else out
        if not args.no_plots:
            from quadgym.evaluation.plots import plot_all

            written += plot_all(trajs, point_rows, sub, args.samples, label, args.settle_tol)
        if args.save_trajectories:
            _save_npz(sub / "trajectories.npz", trajs)
            written.append(sub / "trajectories.npz")
    if sweep is not None and not args.no_plots:
        from quadgym.evaluation.plots import plot_sweep

        written.append(plot_sweep(rows, sweep.param, out / "sweep.png"))

    from quadgym.evaluation import metrics as metrics_mod

    doc = {
        "command": [PROG, *argv],
        "settings": {
            "episodes": args.episodes,
            "seed": args.seed,
            "settle_tol_m": args.settle_tol
            if args.settle_tol is not None
            else cfg0.termination.success_radius_m,
            "config_source": source,
            "overrides": list(args.overrides),
            "sweep": None
            if sweep is None
            else {"param": sweep.param, "kind": sweep.kind, "values": list(sweep.values)},
            "lqr_design_model": "plant" if args.lqr_retune else "nominal",
            "notes": notes,
            "agents": [
                {
                    "name": a.name,
                    "kind": "ppo",
                    "model": str(a.files.model),
                    "vecnormalize": None
                    if a.files.vecnormalize is None
                    else str(a.files.vecnormalize),
                }
                for a in policies
            ]
            + [
                {"name": n, "kind": "lqr"}
                for n in dict.fromkeys(r["agent"] for r in rows if r["kind"] == "lqr")
            ],
        },
        "config": to_dict(cfg0),
        "sweep_configs": None
        if sweep is None
        else [{"sweep_value": v, "config": to_dict(c)} for v, c, _, _ in points],
        "metric_definitions": metrics_mod.__doc__,
        "rows": rows,
    }
    atomic_write_text(out / "metrics.json", json.dumps(_jsonable(doc), indent=2) + "\n")
    write_csv(out / "metrics.csv", rows)
    print(format_table(rows, sweep.param if sweep is not None else None))
    crashes = [r for r in rows if r["crash_rate"] > 0]
    if crashes:
        print("\nepisode end reasons:")
        for r in crashes:
            where = f" ({sweep.param}={r['sweep_value']})" if sweep is not None else ""
            ends = ", ".join(f"{k} {v}" for k, v in r["reasons"].items() if v)
            print(f"  {r['agent']}{where}: {ends}")
    print(
        f"\nwrote {out / 'metrics.json'}, {out / 'metrics.csv'} and {len(written)} more files "
        f"in {out}"
    )
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``quadgym-evaluate``; returns the exit code (2 on bad arguments)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse: --help (0) or a usage error (2, already printed)
        return int(exc.code or 0) if not isinstance(exc.code, str) else 2
    try:
        return run(args, argv)
    except UsageError as exc:
        parser.print_usage(sys.stderr)
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
