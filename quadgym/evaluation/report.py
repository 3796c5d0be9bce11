"""``report.html`` of an evaluation: its metrics and recorded flights in the browser viewer.

:func:`~quadgym.evaluation.scenes.cell_episodes` turns one cell's recorded flights and the
task's world into the viewer's episodes (:mod:`quadgym.report.scene`), decimated to the
display rate; :func:`write_report` writes them with the ``metrics.json``
document of the grid into one self-contained HTML file (:mod:`quadgym.report.page`).
:func:`build_from_folder` rebuilds a report from an evaluation folder written earlier
(``metrics.json`` and, where saved, each cell's ``trajectories.npz``).
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from quadgym.evaluation.labels import agent_color, agent_labels
from quadgym.evaluation.results import TRAJECTORY_ARRAYS, jsonable
from quadgym.evaluation.rollout import Trajectories
from quadgym.evaluation.scenes import DISPLAY_HZ, cell_episodes, sample_indices
from quadgym.report import PLUS_ARM_ANGLES_RAD, Vehicle, write_page

__all__ = [
    "DISPLAY_HZ",
    "REPORT_NAME",
    "build_from_folder",
    "cell_episodes",
    "load_trajectories",
    "report_data",
    "sample_indices",
    "write_report",
]

REPORT_NAME = "report.html"


def agent_names(doc: Mapping[str, Any]) -> list[str]:
    """The agents of a ``metrics.json`` document in the order of its rows."""
    return list(dict.fromkeys(r["agent"] for r in doc.get("rows", [])))


def report_data(
    doc: Mapping[str, Any],
    cells: Mapping[int, list[dict[str, Any]]],
    vehicle: Vehicle | None = None,
    notes: Sequence[str] = (),
) -> dict[str, Any]:
    """The viewer document: agents (short labels, colours), metrics rows, grid, cells."""
    names = agent_names(doc)
    config = doc.get("config") or {}
    if vehicle is None:
        plant = (doc.get("cells") or [{}])[0].get("plant") or {}
        angles = plant.get("arm_angles_rad", PLUS_ARM_ANGLES_RAD)  # "+" unless the vehicle says
        vehicle = Vehicle(float(plant.get("arm_length_m", 0.31)), tuple(angles))
    grid = doc.get("grid")
    title = f"quadgym {config.get('task', '')} evaluation".replace("  ", " ")
    if grid and grid.get("name"):
        title += f" - grid {grid['name']}"
    return {
        "schema": 1,
        "title": title,
        "subtitle": " ".join(doc.get("command") or []),
        "agents": [
            {"name": n, "label": lab, "color": agent_color(i)}
            for i, (n, lab) in enumerate(zip(names, agent_labels(names)))
        ],
        "vehicle": vehicle.to_json(),
        "world": {"ground_z_m": float((config.get("termination") or {}).get("ground_z_m", 0.0))},
        "grid": grid,
        "rows": jsonable(list(doc.get("rows", []))),
        "cells": [
            {
                "index": int(c["cell_index"]),
                "label": c.get("label", ""),
                "cell": jsonable(c.get("cell", {})),
                "episodes": cells.get(int(c["cell_index"]), []),
            }
            for c in doc.get("cells") or [{"cell_index": 0}]
        ],
        "notes": list(notes),
    }


def write_report(
    out_dir: str | os.PathLike,
    doc: Mapping[str, Any],
    cells: Mapping[int, list[dict[str, Any]]],
    vehicle: Vehicle | None = None,
    notes: Sequence[str] = (),
) -> Path:
    """Write ``out_dir/report.html`` (atomically) for ``doc`` (metrics.json) and ``cells``."""
    return write_page(Path(out_dir) / REPORT_NAME, report_data(doc, cells, vehicle, notes))


def load_trajectories(path: str | os.PathLike, task: str = "") -> list[Trajectories]:
    """The agents' recordings from a ``trajectories.npz`` of ``--save-trajectories``."""
    with np.load(path) as z:
        dt = float(z["dt"])
        agents = list(dict.fromkeys(k.rsplit("/", 1)[0] for k in z.files if "/" in k))
        out = []
        for a in agents:
            arrays = {name: z[f"{a}/{name}"] for name in TRAJECTORY_ARRAYS}
            n = arrays["length"].shape[0]
            world, end = _prefixed(z, f"{a}/world."), _prefixed(z, f"{a}/end.")
            meta = f"{a}/meta"
            out.append(
                Trajectories(
                    agent=a,
                    task=task,
                    dt=dt,
                    reason=z[f"{a}/reason"],
                    final_error_m=arrays.pop("final_error_m"),
                    returns=np.zeros(n),
                    hover_command=float("nan"),
                    success_radius_m=float("nan"),
                    meta=json.loads(str(z[meta])) if meta in z.files else {},
                    progress=z[f"{a}/progress"] if f"{a}/progress" in z.files else None,
                    world=world,
                    end_info=end,
                    **arrays,
                )
            )
    return out


def _prefixed(z, prefix: str) -> dict[str, np.ndarray]:
    """The arrays of an open ``.npz`` whose keys start with ``prefix``, by the rest of the key."""
    return {k[len(prefix) :]: z[k] for k in z.files if k.startswith(prefix)}


def build_from_folder(folder: str | os.PathLike, episodes: int = 5) -> Path:
    """Write ``report.html`` in an evaluation folder from its metrics.json and, per cell,
    its ``trajectories.npz`` (cells without one show their metrics only)."""
    from quadgym.evaluation.runner import dir_name

    folder = Path(folder)
    doc = json.loads((folder / "metrics.json").read_text(encoding="utf-8"))
    names = agent_names(doc)
    task = (doc.get("config") or {}).get("task", "")
    cells, missing = {}, []
    for c in doc.get("cells") or []:
        sub = folder / dir_name(c["label"]) if c.get("label") else folder
        npz = sub / "trajectories.npz"
        if npz.is_file():
            cells[int(c["cell_index"])] = cell_episodes(
                load_trajectories(npz, task), names, episodes
            )
        else:
            missing.append(c.get("label") or "nominal")
    notes = []
    if missing:
        notes.append(
            f"No flights recorded for {len(missing)} cell(s) ({', '.join(missing[:5])}"
            f"{', ...' if len(missing) > 5 else ''}): evaluate with --html or "
            "--save-trajectories to see them."
        )
    return write_report(folder, doc, cells, notes=notes)
