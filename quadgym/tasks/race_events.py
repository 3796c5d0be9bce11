"""What a race step decides: gates passed, the first contact, lap ends, and the figures of
an episode (docs/racing.md "Events").

The ``race`` task field holds per env ``(4, N)`` the gate counter (all laps counted), the
contact kind of the step (a code into :data:`~quadgym.geometry.KINDS`), the minimum
clearance so far (m) and the maximum speed so far (m/s); ``lap_end_s`` ``(laps, N)`` the
time each lap ended (NaN before).
"""

from __future__ import annotations

import numpy as np

from quadgym.geometry import KINDS, ClearanceGrid, TrackBatch, contacts, gate_passes
from quadgym.tasks.race_config import RaceConfig

COUNTER, KIND, CLEARANCE, SPEED = range(4)  # rows of the "race" field


def initial_stats(n: int, max_clearance_m: float) -> np.ndarray:
    """The ``race`` field of ``n`` new episodes: nothing passed, the clearance at its cap."""
    stats = np.zeros((4, n))
    stats[CLEARANCE] = max_clearance_m
    return stats


def step_events(
    batch: TrackBatch,
    fields: dict,
    path: np.ndarray,
    rc: RaceConfig,
    total_gates: int,
    clock,
    grid: ClearanceGrid | None = None,
) -> dict:
    """The ``race`` and ``lap_end_s`` fields after a control step's substep ``path``
    ``(S + 1, N, 3)``; ``clock`` = (steps so far ``(N,)``, control step s, substep s);
    ``grid`` a :class:`~quadgym.geometry.ClearanceGrid` valid for every env's track.

    Contacts look only as far as each env's clearance so far (its running minimum can only
    fall below that), so the fields equal those of a fixed ``max_clearance_m``.
    """
    stats = fields["race"].copy()
    before = stats[COUNTER].astype(np.int64)
    passes = gate_passes(batch, before, path, radius_m=rc.vehicle_radius_m)
    hit = contacts(
        batch,
        path,
        radius_m=rc.vehicle_radius_m,
        max_clearance_m=stats[CLEARANCE],
        exact_clearance=rc.exact_clearance,
        grid=grid,
    )
    after = np.minimum(passes.next_gate, total_gates)
    stats[COUNTER] = after
    stats[KIND] = hit.kind
    stats[CLEARANCE] = np.minimum(stats[CLEARANCE], hit.clearance_m)
    lap_end = fields["lap_end_s"]
    g = batch.num_gates
    new_lap = (after // g > before // g) & (after > before)
    if new_lap.any():
        steps, dt, h = clock
        lap_end = lap_end.copy()
        t = steps * dt + (passes.substep + 1) * h
        rows = np.nonzero(new_lap)[0]
        lap_end[after[rows] // g - 1, rows] = t[rows]
    return {"race": stats, "lap_end_s": lap_end}


def episode_info(stats: np.ndarray, ends: np.ndarray, total_gates: int) -> dict:
    """Gates passed, laps, mean lap time over the completed laps, the race time (all
    gates passed), min clearance, max speed, from the fields ``race`` and ``lap_end_s``."""
    n = stats.shape[1]
    laps = np.isfinite(ends).sum(axis=0)
    last = np.where(laps > 0, ends[np.maximum(laps - 1, 0), np.arange(n)], np.nan)
    with np.errstate(invalid="ignore", divide="ignore"):
        lap_time = np.where(laps > 0, last / np.maximum(laps, 1), np.nan)
    race = np.where(stats[COUNTER] >= total_gates, last, np.nan)
    return {
        "gates_passed": stats[COUNTER],
        "laps_completed": laps.astype(np.float64),
        "lap_time_s": lap_time,
        "race_time_s": race,
        "min_clearance_m": stats[CLEARANCE],
        "max_speed_m_s": stats[SPEED],
    }


def episode_metrics(traj) -> dict[str, np.ndarray]:
    """Completion, lap time, gates, clearance, max speed, collisions by kind, per episode
    of a recorded trajectory (its ``end_info``, ``reason`` and ``length``)."""
    end = getattr(traj, "end_info", {}) or {}
    n = traj.length.shape[0]

    def get(key):
        return np.asarray(end.get(key, np.full(n, np.nan)), dtype=np.float64)

    kind = np.asarray(end.get("collision_kind", np.full(n, "")), dtype=object)
    out = {
        "completion": (traj.reason == "completed").astype(np.float64),
        "lap_time_s": np.where(traj.reason == "completed", get("lap_time_s"), np.nan),
        "race_time_s": get("race_time_s"),
        "gates_passed": get("gates_passed"),
        "min_clearance_m": get("min_clearance_m"),
        "max_speed_m_s": get("max_speed_m_s"),
    }
    for name in KINDS[1:]:
        out[f"collision_{name}"] = (kind == name).astype(np.float64)
    return out
