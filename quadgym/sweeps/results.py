"""Aggregate a sweep over seeds: mean, median, IQM and a 95% bootstrap CI per grid point.

Per trial (from the rows it reported to Ray Tune, ``tune/<trial>/result.json``):
``success_rate`` and ``final_error_median_m`` (of the final evaluation in ``summary.json``),
``wall_time_s`` (all training segments kept), ``steps_to_95`` and ``time_to_95_s`` (the first
periodic evaluation with success >= 95%; missing if never reached), ``steps_to_target`` and
``time_to_target_s`` (the first evaluation meeting the sweep's ``target``, its training time
without the evaluations). Per grid point and metric,
over the seeds that have a value: ``n``, ``mean``, ``median``, ``iqm`` (interquartile mean,
``scipy.stats.trim_mean(x, 0.25)``, as in rliable) and ``ci_low``/``ci_high``, a 95% percentile
bootstrap confidence interval of the IQM (``scipy.stats.bootstrap``, 2000 resamples, fixed
seed; null for fewer than 2 values).
"""

from __future__ import annotations

import csv
import io
import json
import math
import warnings
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

from quadgym.files import atomic_write_bytes, atomic_write_text
from quadgym.sweeps.spec import SweepSpec
from quadgym.sweeps.trial import SUCCESS_LEVEL, read_rows

#: (key, table title, scale for printing, format)
METRIC_ROWS = (
    ("success_rate", "success [%]", 100.0, "{:.1f}"),
    ("final_error_median_m", "median final error [cm]", 100.0, "{:.2f}"),
    ("wall_time_s", "wall time [s]", 1.0, "{:.1f}"),
    ("steps_to_95", "steps to 95% success [k]", 1e-3, "{:.0f}"),
    ("time_to_95_s", "time to 95% success [s]", 1.0, "{:.1f}"),
    ("steps_to_target", "steps to target [k]", 1e-3, "{:.0f}"),
    ("time_to_target_s", "time to target [s]", 1.0, "{:.1f}"),
)
CI_LEVEL = 0.95
N_RESAMPLES = 2000


def iqm(x: Sequence[float]) -> float:
    """Interquartile mean (mean of the middle 50%)."""
    return float(stats.trim_mean(np.asarray(x, dtype=float), 0.25))


def bootstrap_ci(x: Sequence[float], statistic=iqm, seed: int = 0) -> tuple[float, float] | None:
    """95% percentile bootstrap CI of ``statistic`` (None for fewer than 2 values)."""
    x = np.asarray(x, dtype=float)
    if x.size < 2:
        return None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # degenerate data (all equal) gives [v, v]
        res = stats.bootstrap(
            (x,),
            lambda s, axis=-1: np.apply_along_axis(statistic, axis, s),
            confidence_level=CI_LEVEL,
            n_resamples=N_RESAMPLES,
            method="percentile",
            rng=np.random.default_rng(seed),
        )
    return float(res.confidence_interval.low), float(res.confidence_interval.high)


def describe(values: Iterable[float | None]) -> dict[str, Any]:
    """``n``, ``mean``, ``median``, ``iqm``, ``ci_low``, ``ci_high`` of the non-missing values."""
    x = [float(v) for v in values if v is not None and math.isfinite(float(v))]
    if not x:
        return {"n": 0, "mean": None, "median": None, "iqm": None, "ci_low": None, "ci_high": None}
    ci = bootstrap_ci(x)
    return {
        "n": len(x),
        "mean": float(np.mean(x)),
        "median": float(np.median(x)),
        "iqm": iqm(x),
        "ci_low": None if ci is None else ci[0],
        "ci_high": None if ci is None else ci[1],
    }


def trial_record(name: str, point: str, seed: int | None, sweep_dir: Path, error=None, target=None):
    """One trial's row: status, final metrics, steps/time to 95% success and to ``target``
    (a :class:`~quadgym.sweeps.space.Target`; its time is the row's ``train_time_s``, the
    evaluations left out), its curve."""
    rows, final = read_rows(sweep_dir / "tune" / name)
    params_json = sweep_dir / "tune" / name / "params.json"
    params = json.loads(params_json.read_text()).get("search") if params_json.is_file() else None
    first = next((r for r in rows if (r.get("success_rate") or 0) >= SUCCESS_LEVEL), None)
    hit = None if target is None else next((r for r in rows if target.reached(r)), None)
    last = final or (rows[-1] if rows else {})
    status = "done" if final else ("error" if error else "stopped")
    return {
        "trial": name,
        "point": point,
        "seed": seed,
        "status": status,
        "error": None if error is None else str(error).strip().splitlines()[-1][:300],
        "run_dir": str(sweep_dir / "trials" / name),
        "timesteps": last.get("timesteps"),
        "success_rate": None if final is None else final["success_rate"],
        "final_error_median_m": None if final is None else final["final_error_median_m"],
        "wall_time_s": last.get("wall_time_s"),
        "steps_to_95": None if first is None else first["timesteps"],
        "time_to_95_s": None if first is None else first["wall_time_s"],
        "steps_to_target": None if hit is None else hit["timesteps"],
        "time_to_target_s": None if hit is None else hit.get("train_time_s"),
        "resumed_from_timesteps": None if final is None else final.get("resumed_from_timesteps"),
        "params": params,
        "last": {k: v for k, v in last.items() if isinstance(v, (int, float, str, bool))},
        "curve": [
            {
                k: r.get(k)
                for k in ("timesteps", "wall_time_s", "success_rate", "final_error_median_m")
            }
            for r in rows
        ],
    }


def collect(spec: SweepSpec, sweep_dir: Path, errors: Mapping[str, Any] | None = None):
    """Trial records of a sweep directory (grid trials in order; search trials by name)."""
    errors = errors or {}
    if spec.search is None:
        return [
            trial_record(t.name, t.point, t.seed, sweep_dir, errors.get(t.name), spec.target)
            for t in spec.trials
        ]
    names = sorted(p.name for p in (sweep_dir / "tune").glob("search__*") if p.is_dir())
    return [trial_record(n, n, spec.seeds[0], sweep_dir, errors.get(n), spec.target) for n in names]


def aggregate(records: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """One row per (grid point, metric) over the point's seeds."""
    points: dict[str, list[Mapping[str, Any]]] = {}
    for r in records:
        points.setdefault(r["point"], []).append(r)
    out = []
    for point, recs in points.items():
        for key, _title, _scale, _fmt in METRIC_ROWS:
            out.append(
                {
                    "point": point,
                    "metric": key,
                    "seeds": len(recs),
                    **describe(r[key] for r in recs),
                }
            )
    return out


def best_trial(records: Sequence[Mapping[str, Any]], metric: str, mode: str):
    """The trial with the best last reported ``metric`` (Ray Tune's ``scope="last"``)."""
    scored = [r for r in records if r["last"].get(metric) is not None]
    if not scored:
        return None
    key = (lambda r: r["last"][metric]) if mode == "max" else (lambda r: -r["last"][metric])
    return max(scored, key=key)


def format_table(rows: Sequence[Mapping[str, Any]]) -> str:
    """The printed per-point table (values scaled for reading)."""
    titles = {k: (t, s, f) for k, t, s, f in METRIC_ROWS}
    head = ("grid point", "metric", "n", "mean", "median", "IQM", "95% CI of IQM")
    lines = []
    for r in rows:
        title, scale, fmt = titles[r["metric"]]

        def f(v, scale=scale, fmt=fmt):
            return "-" if v is None else fmt.format(v * scale)

        ci = "-" if r["ci_low"] is None else f"[{f(r['ci_low'])}, {f(r['ci_high'])}]"
        lines.append(
            (
                r["point"],
                title,
                f"{r['n']}/{r['seeds']}",
                f(r["mean"]),
                f(r["median"]),
                f(r["iqm"]),
                ci,
            )
        )
    widths = [max(len(str(x[i])) for x in [head, *lines]) for i in range(len(head))]
    fmt_line = "  ".join(f"{{:<{w}}}" if i < 2 else f"{{:>{w}}}" for i, w in enumerate(widths))
    text = [fmt_line.format(*head), fmt_line.format(*("-" * w for w in widths))]
    prev = None
    for line in lines:
        text.append(fmt_line.format("" if line[0] == prev else line[0], *line[1:]))
        prev = line[0]
    return "\n".join(text)


def format_search_table(records: Sequence[Mapping[str, Any]], metric: str, mode: str) -> str:
    """One line per search trial, best first: its sampled values and last ``metric``."""
    scored = sorted(
        records,
        key=lambda r: (
            r["last"].get(metric) is None,
            (-1 if mode == "max" else 1) * (r["last"].get(metric) or 0.0),
        ),
    )
    lines = [f"{'trial':<22} {'status':<8} {'steps':>8} {metric:>24}  sampled values"]
    for r in scored:
        value = r["last"].get(metric)
        params = ", ".join(
            f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}"
            for k, v in (r["params"] or {}).items()
        )
        lines.append(
            f"{r['trial']:<22} {r['status']:<8} {r['timesteps'] or 0:>8} "
            f"{'-' if value is None else f'{value:.4g}':>24}  {params}"
        )
    return "\n".join(lines)


def _csv(rows: Sequence[Mapping[str, Any]], fields: Sequence[str]) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(fields), extrasaction="ignore")
    w.writeheader()
    for r in rows:
        w.writerow({k: "" if r.get(k) is None else r.get(k) for k in fields})
    return buf.getvalue()


TRIAL_FIELDS = (
    "trial",
    "point",
    "seed",
    "status",
    "timesteps",
    "success_rate",
    "final_error_median_m",
    "wall_time_s",
    "steps_to_95",
    "time_to_95_s",
    "steps_to_target",
    "time_to_target_s",
    "resumed_from_timesteps",
    "error",
    "run_dir",
)
POINT_FIELDS = ("point", "metric", "seeds", "n", "mean", "median", "iqm", "ci_low", "ci_high")


def write_results(spec: SweepSpec, sweep_dir: Path, records, rows) -> dict[str, Any]:
    """results.json, results.csv (per point), trials.csv, the plot and, for a search,
    best_config.yaml; returns the results.json content."""
    best = None
    if spec.search is not None:
        best = best_trial(records, spec.search.metric, spec.search.mode)
        if best is not None:
            cfg = Path(best["run_dir"]) / "config.yaml"
            if cfg.is_file():
                header = (
                    f"# best trial {best['trial']} of sweep {sweep_dir.name} "
                    f"({spec.search.metric}={best['last'][spec.search.metric]}); "
                    f"train it with: quadgym-train --config best_config.yaml\n"
                )
                atomic_write_text(sweep_dir / "best_config.yaml", header + cfg.read_text())
    out = {
        "sweep": spec.name,
        "sweep_dir": str(sweep_dir),
        "success_level": SUCCESS_LEVEL,
        "ci": f"{int(CI_LEVEL * 100)}% percentile bootstrap of the IQM ({N_RESAMPLES} resamples)",
        "points": list(rows),
        "trials": list(records),
        "best": None
        if best is None
        else {
            "trial": best["trial"],
            "run_dir": best["run_dir"],
            "metric": spec.search.metric,
            "value": best["last"][spec.search.metric],
        },
    }
    atomic_write_text(sweep_dir / "results.json", json.dumps(out, indent=2) + "\n")
    atomic_write_text(sweep_dir / "results.csv", _csv(rows, POINT_FIELDS))
    atomic_write_text(sweep_dir / "trials.csv", _csv(records, TRIAL_FIELDS))
    from quadgym.sweeps.plots import learning_curves

    png = learning_curves(records, band=spec.search is None)
    if png is not None:
        atomic_write_bytes(sweep_dir / "learning_curves.png", png)
    return out


__all__ = [
    "aggregate",
    "best_trial",
    "bootstrap_ci",
    "collect",
    "describe",
    "format_search_table",
    "format_table",
    "iqm",
    "write_results",
]
