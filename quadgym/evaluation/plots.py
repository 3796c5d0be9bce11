"""PNG plots of evaluation results (matplotlib ``Figure`` + Agg canvas; no pyplot state).

Every figure overlays all agents (one colour each). Sample episodes are the same episode
indices for every agent, so with the shared seed they start from the same states. Medians over
time use the episodes still running at that time. Files are written atomically (temp file in
the same directory, then ``os.replace``).
"""

from __future__ import annotations

import io
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Patch
from matplotlib.ticker import FuncFormatter

from quadgym.evaluation.labels import AGENT_COLORS, agent_labels, format_length, length_unit
from quadgym.evaluation.rollout import Trajectories
from quadgym.files import atomic_write_bytes

COLORS = AGENT_COLORS  # tab10, the report's agent colours too
AXIS_LABELS = ("x (north) [m]", "y (east) [m]", "z (down) [m]")


def save_figure(fig: Figure, path: str | Path, dpi: int = 110) -> Path:
    """Render ``fig`` to PNG bytes and write them atomically to ``path``."""
    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    atomic_write_bytes(path, buf.getvalue())
    return Path(path)


def _nanpercentile(x: np.ndarray, q, axis: int = 1) -> np.ndarray:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return np.nanpercentile(x, q, axis=axis)


def _labels(trajs: Sequence[Trajectories]) -> list[str]:
    """Short agent labels (:func:`~quadgym.evaluation.labels.agent_labels`)."""
    return agent_labels([t.agent for t in trajs])


def length_axis(ax, axis: str = "y") -> None:
    """Tick labels of a metre axis in the unit each value reads best in (mm, cm, m)."""
    fmt = FuncFormatter(lambda v, _pos: format_length(v, 2) if v > 0 else "0")
    (ax.yaxis if axis == "y" else ax.xaxis).set_major_formatter(fmt)


def _samples(traj: Trajectories, samples: int) -> np.ndarray:
    return np.arange(min(samples, traj.episodes))


def _draw_targets_3d(ax, trajs: Sequence[Trajectories], samples: int) -> None:
    """The targets (stars) of the sample episodes, or a moving one as a dashed path."""
    targets = np.unique(
        np.concatenate([t.target[:, _samples(t, samples)].reshape(-1, 3) for t in trajs]), axis=0
    )
    if len(targets) > 50:  # a moving target (track): the reference as a dashed line
        ref = trajs[0].masked(trajs[0].target)
        for j, i in enumerate(_samples(trajs[0], samples)):
            label = "reference" if j == 0 else None
            ax.plot(ref[:, i, 0], ref[:, i, 1], -ref[:, i, 2], "k--", lw=1.0, label=label)
    else:
        t = targets
        ax.scatter(t[:, 0], t[:, 1], -t[:, 2], color="k", marker="*", s=60, label="target")


def plot_trajectories_3d(
    trajs: Sequence[Trajectories], path, samples: int = 5, title: str = ""
) -> Path:
    """3-D paths (altitude = -z up) of ``samples`` episodes per agent, start o, end x."""
    fig = Figure(figsize=(7.5, 6.5))
    ax = fig.add_subplot(projection="3d")
    names = _labels(trajs)
    for c, traj in enumerate(trajs):
        color = COLORS[c % len(COLORS)]
        pos = traj.masked(traj.position)
        for j, i in enumerate(_samples(traj, samples)):
            p = pos[:, i]
            ax.plot(
                p[:, 0],
                p[:, 1],
                -p[:, 2],
                color=color,
                lw=1.2,
                alpha=0.85,
                label=names[c] if j == 0 else None,
            )
            ax.scatter(p[0, 0], p[0, 1], -p[0, 2], color=color, marker="o", s=14)
            k = traj.length[i]
            ax.scatter(p[k, 0], p[k, 1], -p[k, 2], color=color, marker="x", s=24)
    from quadgym.evaluation.race_plots import draw_track_3d

    if not draw_track_3d(ax, trajs[0]):  # a race draws episode 0's gates and obstacles
        _draw_targets_3d(ax, trajs, samples)
    ax.set_xlabel("x (north) [m]")
    ax.set_ylabel("y (east) [m]")
    ax.set_zlabel("altitude -z [m]")
    ax.set_title(title or f"trajectories ({min(samples, trajs[0].episodes)} sample episodes)")
    ax.legend(loc="upper left", fontsize=8)
    return save_figure(fig, path)


def plot_axes_vs_time(
    trajs: Sequence[Trajectories], path, samples: int = 5, title: str = ""
) -> Path:
    """Per-axis position error vs time: sample episodes (left), median |e| + IQR (right)."""
    fig = Figure(figsize=(11, 8), layout="constrained")
    axes = fig.subplots(3, 2, sharex=True)
    names = _labels(trajs)
    for c, traj in enumerate(trajs):
        color = COLORS[c % len(COLORS)]
        t = traj.time
        err = traj.masked(traj.error)
        for a in range(3):
            ax = axes[a, 0]
            for j, i in enumerate(_samples(traj, samples)):
                ax.plot(
                    t,
                    err[:, i, a],
                    color=color,
                    lw=0.9,
                    alpha=0.8,
                    label=names[c] if (j == 0 and a == 0) else None,
                )
            q25, q50, q75 = _nanpercentile(np.abs(err[:, :, a]), [25, 50, 75])
            axes[a, 1].plot(t, q50, color=color, lw=1.8, label=names[c] if a == 0 else None)
            axes[a, 1].fill_between(t, q25, q75, color=color, alpha=0.2, lw=0)
    for a in range(3):
        axes[a, 0].axhline(0.0, color="k", lw=0.6)
        axes[a, 0].set_ylabel(f"error {AXIS_LABELS[a]}")
        axes[a, 1].set_ylabel(f"|error| {AXIS_LABELS[a][0]}")
        axes[a, 1].set_yscale("log")
        axes[a, 1].set_ylim(bottom=1e-4)
        length_axis(axes[a, 1])
    axes[0, 0].set_title("sample episodes (same starts for every agent)")
    axes[0, 1].set_title("median |error| over episodes, 25-75 % band")
    axes[2, 0].set_xlabel("time [s]")
    axes[2, 1].set_xlabel("time [s]")
    axes[0, 0].legend(fontsize=8)
    if title:
        fig.suptitle(title)
    return save_figure(fig, path)


def plot_error_vs_time(
    trajs: Sequence[Trajectories],
    path,
    samples: int = 5,
    title: str = "",
    tolerance: float | None = None,
) -> Path:
    """Distance to target vs time: median + 25-75 % band (thick), sample episodes (thin)."""
    fig = Figure(figsize=(9, 5), layout="constrained")
    ax = fig.subplots()
    names = _labels(trajs)
    for c, traj in enumerate(trajs):
        color = COLORS[c % len(COLORS)]
        t = traj.time
        dist = traj.masked(traj.distance)
        for i in _samples(traj, samples):
            ax.plot(t, dist[:, i], color=color, lw=0.7, alpha=0.45)
        q25, q50, q75 = _nanpercentile(dist, [25, 50, 75])
        ax.plot(t, q50, color=color, lw=2.0, label=f"{names[c]} (median)")
        ax.fill_between(t, q25, q75, color=color, alpha=0.18, lw=0)
    tol = trajs[0].success_radius_m if tolerance is None else tolerance
    ax.axhline(tol, color="k", ls="--", lw=0.8, label=f"tolerance {format_length(tol)}")
    ax.set_yscale("log")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("distance to target")
    length_axis(ax)
    ax.set_title(title or "position error")
    ax.legend(fontsize=8)
    return save_figure(fig, path)


def _bar(ax, labels, values, color, title, err=None, fmt="{:.3g}", scale=1.0) -> None:
    """Bars of ``values`` (times ``scale``) with their values written on top."""
    x = np.arange(len(labels))
    vals = np.asarray(values, dtype=float) * scale
    shown = np.nan_to_num(vals, nan=0.0)
    ax.bar(x, shown, color=color)
    if err is not None:
        upper = np.nan_to_num(np.asarray(err, dtype=float) * scale - shown, nan=0.0).clip(0)
        ax.errorbar(
            x, shown, yerr=[np.zeros_like(upper), upper], fmt="none", ecolor="k", capsize=3, lw=0.8
        )
    for xi, v in zip(x, vals):
        ax.annotate(
            "n/a" if not np.isfinite(v) else fmt.format(v),
            (xi, 0 if not np.isfinite(v) else v),
            ha="center",
            va="bottom",
            fontsize=7,
        )
    ax.set_xticks(x, labels, fontsize=8)
    ax.set_title(title, fontsize=9)


def _length_bar(ax, labels, rows, key, color, title, err_key=None) -> None:
    """A bar chart of a metre metric in mm, cm or m (whichever its largest value reads in)."""
    values = np.array([r.get(key, np.nan) for r in rows], dtype=float)
    err = None if err_key is None else np.array([r.get(err_key, np.nan) for r in rows], float)
    top = np.nanmax(np.concatenate([values, err if err is not None else values, [0.0]]))
    unit, factor = length_unit(float(top) if top > 0 else 1.0)
    _bar(ax, labels, values, color, f"{title} [{unit}]", err=err, scale=factor)


def summary_figure(rows: Sequence[dict[str, Any]], title: str = "") -> Figure:
    """The :func:`plot_summary` figure: short agent labels under the bars, full names in a
    legend, lengths in mm/cm/m."""
    names = [r["agent"] for r in rows]
    labels = agent_labels(names)
    colors = [COLORS[i % len(COLORS)] for i in range(len(rows))]
    width = max(12.0, 1.1 * len(rows) * 3)
    fig = Figure(figsize=(width, 7.0), layout="constrained")
    axes = fig.subplots(2, 3).ravel()
    g = lambda k: [r.get(k, np.nan) for r in rows]  # noqa: E731
    _bar(axes[0], labels, g("success_rate"), colors, "success rate", fmt="{:.0%}")
    axes[0].set_ylim(0, 1.1)
    _bar(axes[1], labels, g("crash_rate"), colors, "crash rate", fmt="{:.0%}")
    axes[1].set_ylim(0, 1.1)
    _length_bar(
        axes[2],
        labels,
        rows,
        "final_error_median_m",
        colors,
        "final error: median, bar to p95",
        "final_error_p95_m",
    )
    _length_bar(axes[3], labels, rows, "rms_error_mean_m", colors, "RMS position error (mean)")
    _bar(axes[4], labels, g("settling_time_median_s"), colors, "settling time [s] (median)")
    _bar(axes[5], labels, g("effort_mean"), colors, "control effort: mean |a|²")
    for ax in axes[2:]:
        top = ax.get_ylim()[1]
        ax.set_ylim(0, top * 1.15 if top > 0 else 1)
    handles = [
        Patch(color=c, label=f"{lab} = {n}" if lab != n else n)
        for c, lab, n in zip(colors, labels, names)
    ]
    fig.legend(handles=handles, loc="outside lower center", ncols=min(3, len(rows)), fontsize=8)
    if title:
        fig.suptitle(title)
    return fig


def plot_summary(rows: Sequence[dict[str, Any]], path, title: str = "") -> Path:
    """Bars per agent: success, crash, final error (median, whisker to p95), RMS error,
    settling time (median), control effort."""
    return save_figure(summary_figure(rows, title), path)


def plot_all(
    trajs: Sequence[Trajectories],
    rows: Sequence[dict[str, Any]],
    out_dir,
    samples: int = 5,
    title: str = "",
    tolerance: float | None = None,
) -> list[Path]:
    """The standard set: 3-D, per-axis, error vs time, summary bars (returns the paths)."""
    out = Path(out_dir)
    suffix = f" - {title}" if title else ""
    fleet = []
    if trajs and trajs[0].meta.get("num_drones", 1) > 1:  # a fleet task: all paths from above
        from quadgym.evaluation.fleet_plots import plot_fleet_top_view

        fleet = [plot_fleet_top_view(trajs, out / "fleet_top_view.png", 3, f"paths{suffix}")]
    from quadgym.evaluation.race_plots import race_plots

    return [
        *fleet,
        *race_plots(trajs, out, samples, suffix),  # a race: the track with the paths, speeds
        plot_trajectories_3d(trajs, out / "trajectories_3d.png", samples, f"trajectories{suffix}"),
        plot_axes_vs_time(trajs, out / "trajectories_axes.png", samples, f"per-axis error{suffix}"),
        plot_error_vs_time(
            trajs, out / "error_vs_time.png", samples, f"position error{suffix}", tolerance
        ),
        plot_summary(rows, out / "summary.png", f"summary{suffix}"),
    ]
