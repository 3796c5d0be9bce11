"""Evaluation metrics on recorded rollouts (all vectorized over episodes with NumPy).

Per-episode metrics (:func:`episode_metrics`, arrays ``(N,)``) use only the samples inside the
episode (sample ``k <= length``; action ``k < length``). Definitions:

success
    The env's ``is_success`` at the episode end: hover - not crashed and within
    ``termination.success_radius_m`` of the target at the time limit; waypoint - all
    waypoints reached (episode ended ``completed``).
crash
    The episode ended by termination other than ``completed``: ``ground``, ``flipped``,
    ``out_of_bounds`` or ``nonfinite`` (:data:`CRASH_REASONS`).
final error
    ``final_error_m``: distance to the current target at the episode end (m), the env's
    ``final_error_m`` info.
RMS error
    ``sqrt(mean_k |p_k - target_k|^2)`` over the episode's samples, transient included (m).
settling time
    The first time ``t_s`` after which the distance stays below ``settle_tol`` until the
    episode end; 0 if it always was, NaN if the episode does not end inside the tolerance
    (which includes every crash). Meaningful for hover; in the waypoint task it refers to the
    current target.
overshoot
    Along the initial error direction ``u = e_0/|e_0|`` (``e = p - target``): the signed
    progress ``s_k = e_k . u`` starts at ``|e_0|`` and should decay to 0; overshoot is
    ``max(0, -min_k s_k)`` in metres, i.e. how far the vehicle passes through the target
    along the way it came; ``overshoot_pct = 100 * overshoot / |e_0|``. Per axis ``i``:
    ``max(0, max_k(-sign(e_0i) e_ki))``, NaN for axes that start within 1 cm. Only the samples
    while the target is still the initial one count (all of them for hover).
max tilt
    ``max_k arccos(cos(phi_k) cos(theta_k))`` in degrees (angle of the body z axis from
    vertical).
control effort
    ``mean_k |a_k|^2`` (sum over the 4 action channels, actions in [-1, 1]); also the RMS
    deviation of the rotor-speed commands from the nominal hover command (rad/s).
smoothness
    ``mean_k |a_k - a_{k-1}|^2`` over consecutive actions of the episode (lower is smoother).
waypoint time
    Waypoint task: time to reach all waypoints (the episode length of ``completed``
    episodes, s), NaN otherwise; ``waypoints_reached`` counts target switches (+1 at
    completion).
tracking (track task)
    Over the samples after ``transient_s`` (``Trajectories.meta["transient_s"]``): RMS and
    max of ``|p_k - r(t_k)|`` (m; the target is the reference point r(t)), and the lag: the
    time shift ``tau`` (a multiple of dt in ``[-max_lag_s, max_lag_s]``) that minimizes the RMS
    of ``p(t) - r(t - tau)``; positive = the vehicle flies behind the reference. NaN for
    episodes that end before the transient (plus ``max_lag_s`` for the lag) is over.

:func:`summarize` turns those into one row of scalars per agent (rates, mean/median/p95).

One vocabulary everywhere (evaluation, training summaries, sweeps, plots, docs): a quantity's
name, then the statistic, then the unit: ``final_error_m`` per episode,
``final_error_mean_m``, ``final_error_median_m``, ``final_error_p95_m`` over episodes;
``success_rate`` and ``crash_rate`` as fractions. :func:`training_summary` is the short form
used while training (``summary.json`` ``final_eval`` and every evaluation row).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from quadgym.evaluation.rollout import Trajectories
from quadgym.tasks import get_task
from quadgym.tasks.termination import COMMON_REASONS

CRASH_REASONS = ("ground", "flipped", "out_of_bounds", "nonfinite")
END_REASONS = ("time_limit", "completed", *CRASH_REASONS)


def crash_reasons(task: str) -> tuple[str, ...]:
    """The terminal reasons of ``task`` that are crashes (all but its success reasons)."""
    cls = get_task(task)
    reasons = (*COMMON_REASONS, *cls.reasons)
    return tuple(r for r in reasons if r not in cls.success_reasons)


AXES = ("x", "y", "z")


def sample_mask(length: np.ndarray, samples: int) -> np.ndarray:
    """``(samples, N)`` True for sample indices ``k <= length``."""
    return np.arange(samples)[:, None] <= np.asarray(length)[None, :]


def rms_error(distance: np.ndarray, length: np.ndarray) -> np.ndarray:
    """Per-episode RMS of ``distance`` ``(T+1, N)`` over samples ``0..length``."""
    valid = sample_mask(length, distance.shape[0])
    sq = np.where(valid, distance, 0.0) ** 2
    return np.sqrt(sq.sum(0) / valid.sum(0))


def settling_time(distance: np.ndarray, length: np.ndarray, dt: float, tol: float) -> np.ndarray:
    """First time after which ``distance`` stays ``< tol`` up to the episode end (else NaN)."""
    samples = distance.shape[0]
    valid = sample_mask(length, samples)
    bad = valid & ~(distance < tol)  # NaN counts as outside
    last_bad = samples - 1 - np.argmax(bad[::-1], axis=0)
    settle_k = np.where(bad.any(0), last_bad + 1, 0)
    return np.where(settle_k <= length, settle_k * dt, np.nan)


def overshoot(
    position: np.ndarray, target: np.ndarray, length: np.ndarray, axis_min_m: float = 0.01
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(overshoot_m (N,), overshoot_pct (N,), per_axis_m (N, 3))`` (module docstring)."""
    err = position - target
    e0 = err[0]
    d0 = np.linalg.norm(e0, axis=-1)
    u = e0 / np.where(d0 > 0, d0, 1.0)[:, None]
    valid = sample_mask(length, err.shape[0]) & np.all(target == target[0], axis=-1)
    s = np.einsum("kni,ni->kn", err, u)
    os_m = np.maximum(0.0, -np.where(valid, s, np.inf).min(0))
    os_m = np.where(d0 > 0, os_m, np.nan)
    pct = 100.0 * os_m / np.where(d0 > 0, d0, np.nan)
    sign = np.sign(e0)
    past = np.where(valid[..., None], -sign[None] * err, -np.inf).max(0)
    per_axis = np.where(np.abs(e0) >= axis_min_m, np.maximum(0.0, past), np.nan)
    return os_m, pct, per_axis


def tilt(attitude: np.ndarray) -> np.ndarray:
    """Tilt of the body z axis from vertical, rad: ``arccos(cos(phi) cos(theta))``."""
    c = np.cos(attitude[..., 0]) * np.cos(attitude[..., 1])
    return np.arccos(np.clip(c, -1.0, 1.0))


def _action_mask(length: np.ndarray, steps: int) -> np.ndarray:
    return np.arange(steps)[:, None] < np.asarray(length)[None, :]


def _masked_mean(values: np.ndarray, mask: np.ndarray) -> np.ndarray:
    count = mask.sum(0)
    total = np.where(mask, values, 0.0).sum(0)
    return np.where(count > 0, total / np.maximum(count, 1), np.nan)


def control_effort(actions: np.ndarray, length: np.ndarray) -> np.ndarray:
    """Per-episode ``mean_k |a_k|^2`` over applied actions ``(T, N, 4)``."""
    return _masked_mean((actions**2).sum(-1), _action_mask(length, actions.shape[0]))


def smoothness(actions: np.ndarray, length: np.ndarray) -> np.ndarray:
    """Per-episode ``mean_k |a_k - a_{k-1}|^2`` over consecutive applied actions."""
    if actions.shape[0] < 2:
        return np.full(actions.shape[1], np.nan)
    da2 = (np.diff(actions, axis=0) ** 2).sum(-1)  # pair (k-1, k) at index k-1
    mask = np.arange(1, actions.shape[0])[:, None] < np.asarray(length)[None, :]
    return _masked_mean(da2, mask)


def episode_metrics(traj: Trajectories, settle_tol_m: float | None = None) -> dict[str, Any]:
    """Per-episode metric arrays ``(N,)`` (module docstring); ``settle_tol_m`` default =
    the task's success radius."""
    tol = traj.success_radius_m if settle_tol_m is None else float(settle_tol_m)
    dist = traj.distance
    length = traj.length
    crashed = np.isin(traj.reason, crash_reasons(traj.task))
    os_m, os_pct, os_axis = overshoot(traj.position, traj.target, length)
    amask = _action_mask(length, traj.actions.shape[0])
    dev2 = ((traj.rotor_commands - traj.hover_command) ** 2).mean(-1)
    settle = settling_time(dist, length, traj.dt, tol)
    out = {
        "success": traj.success.copy(),
        "crashed": crashed,
        "reason": traj.reason.copy(),
        "final_error_m": traj.final_error_m.copy(),
        "initial_error_m": dist[0].copy(),
        "rms_error_m": rms_error(dist, length),
        "settling_time_s": np.where(crashed, np.nan, settle),
        "overshoot_m": os_m,
        "overshoot_pct": os_pct,
        "max_tilt_deg": np.degrees(
            np.where(sample_mask(length, dist.shape[0]), tilt(traj.attitude), -np.inf).max(0)
        ),
        "effort": control_effort(traj.actions, length),
        "rotor_dev_rms_rad_s": np.sqrt(_masked_mean(dev2, amask)),
        "smoothness": smoothness(traj.actions, length),
        "episode_s": length * traj.dt,
    }
    for i, ax in enumerate(AXES):
        out[f"overshoot_{ax}_m"] = os_axis[:, i]
    own = get_task(traj.task).episode_metrics(traj)
    out |= own
    # numbers get mean and median; text (a fleet's collision pairs) is listed per episode
    out["task_metrics"] = tuple(k for k, v in own.items() if np.asarray(v).dtype.kind in "biuf")
    out["task_labels"] = tuple(k for k in own if k not in out["task_metrics"])
    out["episode_rows"] = int(traj.meta.get("num_drones", 1))  # a fleet: K rows per episode
    return out


def _stat(fn, x: np.ndarray) -> float:
    x = np.asarray(x, dtype=np.float64)
    x = x[np.isfinite(x)]
    return float(fn(x)) if x.size else math.nan


def summarize(per_episode: dict[str, Any], task: str = "hover") -> dict[str, Any]:
    """One row of scalars: rates, means, medians and 95th percentiles (NaN-free subsets)."""
    ep = per_episode
    rows = ep.get("episode_rows", 1)
    n = len(ep["success"]) // rows
    ends = ep["reason"][::rows]  # the rows of a fleet episode share its reason
    reasons = {r: int(np.sum(ends == r)) for r in END_REASONS}
    for r in np.unique(ends):
        reasons.setdefault(str(r), int(np.sum(ends == r)))
    p95 = lambda x: np.percentile(x, 95)  # noqa: E731
    settled = np.isfinite(ep["settling_time_s"])
    row: dict[str, Any] = {
        "episodes": n,
        "success_rate": float(np.mean(ep["success"])),
        "crash_rate": float(np.mean(ep["crashed"])),
        "reasons": reasons,
        "final_error_mean_m": _stat(np.mean, ep["final_error_m"]),
        "final_error_median_m": _stat(np.median, ep["final_error_m"]),
        "final_error_p95_m": _stat(p95, ep["final_error_m"]),
        "rms_error_mean_m": _stat(np.mean, ep["rms_error_m"]),
        "settled_rate": float(np.mean(settled)),
        "settling_time_mean_s": _stat(np.mean, ep["settling_time_s"]),
        "settling_time_median_s": _stat(np.median, ep["settling_time_s"]),
        "settling_time_p95_s": _stat(p95, ep["settling_time_s"]),
        "overshoot_mean_m": _stat(np.mean, ep["overshoot_m"]),
        "overshoot_p95_m": _stat(p95, ep["overshoot_m"]),
        "overshoot_median_pct": _stat(np.median, ep["overshoot_pct"]),
    }
    for ax in AXES:
        row[f"overshoot_{ax}_mean_m"] = _stat(np.mean, ep[f"overshoot_{ax}_m"])
    row |= {
        "max_tilt_mean_deg": _stat(np.mean, ep["max_tilt_deg"]),
        "max_tilt_max_deg": _stat(np.max, ep["max_tilt_deg"]),
        "effort_mean": _stat(np.mean, ep["effort"]),
        "rotor_dev_rms_rad_s": _stat(np.mean, ep["rotor_dev_rms_rad_s"]),
        "smoothness_mean": _stat(np.mean, ep["smoothness"]),
        "episode_mean_s": _stat(np.mean, ep["episode_s"]),
    }
    for key in ep.get("task_metrics", ()):  # the task's own: mean and median of each
        for stat, fn in (("mean", np.mean), ("median", np.median)):
            row[stat_key(key, stat)] = _stat(fn, ep[key])
    for key in ep.get("task_labels", ()):  # one entry per episode (a fleet's first row)
        row[key] = [str(v) for v in ep[key][::rows] if str(v)]
    if rows > 1:
        row["drones_per_episode"] = rows
    return row


UNITS = ("_m", "_s", "_m_s", "_deg", "_pct", "_rad_s")


def stat_key(key: str, stat: str) -> str:
    """Summary key of a statistic of a per-episode metric: ``tracking_rms_m`` + ``mean`` ->
    ``tracking_rms_mean_m`` (the unit stays last); ``waypoints_reached_mean`` without one."""
    for unit in sorted(UNITS, key=len, reverse=True):
        if key.endswith(unit):
            return f"{key[: -len(unit)]}_{stat}{unit}"
    return f"{key}_{stat}"


def evaluate_trajectories(traj: Trajectories, settle_tol_m: float | None = None):
    """``(summary row, per-episode arrays)`` of one agent's rollout."""
    ep = episode_metrics(traj, settle_tol_m)
    row = {"agent": traj.agent, "task": traj.task, **summarize(ep, traj.task)}
    return row, ep


def training_summary(traj: Trajectories) -> dict[str, Any]:
    """The figures of a training-time evaluation (``summary.json`` ``final_eval``)."""
    return {
        "episodes": int(traj.episodes),
        "success_rate": float(traj.success.mean()),
        "final_error_mean_m": float(np.mean(traj.final_error_m)),
        "final_error_median_m": float(np.median(traj.final_error_m)),
        "mean_reward": float(traj.returns.mean()),
        "std_reward": float(traj.returns.std()),
        "mean_length": float(traj.length.mean()),
    }
