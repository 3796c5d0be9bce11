"""Writing evaluation results: ``metrics.json``, ``metrics.csv``, the text tables, winners.

Every file is written atomically (:func:`quadgym.files.atomic_write_text`), so an
interrupted or failed run leaves either the previous or the new complete file. Non-finite
numbers become ``null`` in JSON and ``nan`` in CSV.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from quadgym.files import atomic_write_bytes, atomic_write_text
from quadgym.tasks import get_task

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
TRAJECTORY_ARRAYS = (
    "position",
    "target",
    "attitude",
    "velocity",
    "actions",
    "rotor_commands",
    "length",
    "success",
    "final_error_m",
    "initial_state",
)


def jsonable(obj: Any) -> Any:
    """``obj`` with NumPy values as Python ones and non-finite floats as None."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def flat_row(row: dict[str, Any]) -> dict[str, Any]:
    """One CSV row: ``reasons`` -> ``reason_<r>``, other dicts -> ``<key>_<sub>``."""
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


def write_csv(path: str | os.PathLike, rows: Sequence[dict[str, Any]]) -> None:
    """Rows (flattened) as CSV; NaN stays ``nan``; written atomically."""
    flat = [flat_row(r) for r in rows]
    columns = list(dict.fromkeys(k for r in flat for k in r))
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=columns, lineterminator="\n")
    writer.writeheader()
    for r in flat:
        writer.writerow({k: r.get(k, "") for k in columns})
    atomic_write_text(path, buf.getvalue())


def write_metrics(out: str | os.PathLike, doc: dict[str, Any]) -> tuple[Path, Path]:
    """``metrics.json`` (the whole ``doc``) and ``metrics.csv`` (``doc["rows"]``) in ``out``."""
    out = Path(out)
    atomic_write_text(out / "metrics.json", json.dumps(jsonable(doc), indent=2) + "\n")
    write_csv(out / "metrics.csv", doc["rows"])
    return out / "metrics.json", out / "metrics.csv"


def save_trajectories(path: str | os.PathLike, trajs) -> None:
    """Recorded arrays of every agent as ``<agent>/<array>`` in one ``.npz`` (atomic): the
    :data:`TRAJECTORY_ARRAYS`, ``reason``, ``progress``, ``meta`` (JSON text), the task's
    episode world as ``<agent>/world.<key>`` and end info as ``<agent>/end.<key>`` (what the
    flight report draws and writes)."""
    arrays = {f"{tr.agent}/{name}": getattr(tr, name) for tr in trajs for name in TRAJECTORY_ARRAYS}
    for tr in trajs:
        arrays[f"{tr.agent}/reason"] = np.asarray(tr.reason, dtype=str)
        arrays[f"{tr.agent}/meta"] = np.array(json.dumps(jsonable(tr.meta)))
        if tr.progress is not None:
            arrays[f"{tr.agent}/progress"] = tr.progress
        for key, value in tr.world.items():
            arrays[f"{tr.agent}/world.{key}"] = value
        for key, value in tr.end_info.items():
            value = np.asarray(value)
            arrays[f"{tr.agent}/end.{key}"] = value.astype(str) if value.dtype == object else value
    arrays["dt"] = np.array(trajs[0].dt)
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    atomic_write_bytes(path, buf.getvalue())


def _cell_text(value) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def _render(head: list[str], lines: list[list[str]]) -> str:
    widths = [max(len(h), *(len(c[i]) for c in lines)) for i, h in enumerate(head)]

    def fmt_line(cells):
        return "  ".join(
            c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(cells, widths))
        )

    return "\n".join([fmt_line(head), "  ".join("-" * w for w in widths), *map(fmt_line, lines)])


def format_table(rows: Sequence[dict[str, Any]], params: Sequence[str] = ()) -> str:
    """A plain-text table: one line per agent (per grid cell; ``params`` are the columns)."""
    cols = list(TABLE)
    for task in dict.fromkeys(r["task"] for r in rows if "task" in r):
        cols += [c for c in get_task(task).summary_columns if c not in cols]
    head = ["agent", *params, *(c[0] for c in cols)]
    lines = []
    for r in rows:
        cells = [str(r["agent"]), *(_cell_text(r["cell"][p]) for p in params)]
        for _, key, fmt in cols:
            v = r.get(key, math.nan)
            bad = v is None or (isinstance(v, float) and not math.isfinite(v))
            cells.append("n/a" if bad else fmt.format(v))
        lines.append(cells)
    return _render(head, lines)


def rank_key(row: dict[str, Any]) -> tuple[float, float]:
    """Winner order: higher success rate first, then lower median final error."""
    err = row.get("final_error_median_m")
    err = math.inf if err is None or not math.isfinite(err) else err
    return (-row["success_rate"], err)


def winners(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per grid cell the best agents (all agents tied on :func:`rank_key`, rounded to the
    table's precision: 0.1% success, 3 significant digits of error)."""
    by_cell: dict[int, list[dict[str, Any]]] = {}
    for r in rows:
        by_cell.setdefault(r["cell_index"], []).append(r)
    out = []
    for index, cell_rows in by_cell.items():
        keys = {id(r): _rounded(rank_key(r)) for r in cell_rows}
        best = min(keys.values())
        names = [r["agent"] for r in cell_rows if keys[id(r)] == best]
        out.append({"cell_index": index, "cell": cell_rows[0]["cell"], "winners": names})
    return out


def _rounded(key: tuple[float, float]) -> tuple[float, float]:
    s, e = key
    return (round(s, 3), e if not math.isfinite(e) or e == 0 else float(f"{e:.3g}"))


def format_winners(cells: Sequence[dict[str, Any]], params: Sequence[str]) -> str:
    """The winner list as a table: one line per cell, ties joined by ``=``."""
    lines = [[" = ".join(c["winners"]), *(_cell_text(c["cell"][p]) for p in params)] for c in cells]
    return _render(["winner", *params], lines)
