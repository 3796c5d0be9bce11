"""Plots of a grid evaluation: one axis swept (``sweep.png``), two axes as heatmaps per agent
and the best agent per cell (``winner.png``). The trajectory plots are in
:mod:`quadgym.evaluation.plots`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.colors import ListedColormap
from matplotlib.figure import Figure

from quadgym.evaluation.labels import agent_labels, format_length
from quadgym.evaluation.plots import COLORS, length_axis, save_figure


def plot_sweep(rows: Sequence[dict[str, Any]], param: str, path, title: str = "") -> Path:
    """Success rate and final error (median, p95 dashed) vs the swept value, per agent."""
    fig = Figure(figsize=(11, 4.5), layout="constrained")
    ax_s, ax_e = fig.subplots(1, 2)
    agents = list(dict.fromkeys(r["agent"] for r in rows))
    for c, (name, label) in enumerate(zip(agents, agent_labels(agents))):
        color = COLORS[c % len(COLORS)]
        sub = [r for r in rows if r["agent"] == name]
        x = np.array([float(r["cell"][param]) for r in sub])
        order = np.argsort(x)
        x = x[order]
        s = np.array([r["success_rate"] for r in sub])[order]
        e = np.array([r["final_error_median_m"] for r in sub], dtype=float)[order]
        e95 = np.array([r["final_error_p95_m"] for r in sub], dtype=float)[order]
        ax_s.plot(x, s, "o-", color=color, label=label)
        ax_e.plot(x, e, "o-", color=color, label=f"{label} median")
        ax_e.plot(x, e95, "^--", color=color, lw=0.8, alpha=0.7, label=f"{label} p95")
    ax_s.set_ylim(-0.05, 1.05)
    ax_s.set_ylabel("success rate")
    ax_e.set_yscale("log")
    ax_e.set_ylabel("final error")
    length_axis(ax_e)
    for ax in (ax_s, ax_e):
        ax.set_xlabel(param)
        ax.grid(alpha=0.3)
    ax_s.legend(fontsize=8)
    ax_e.legend(fontsize=7)
    fig.suptitle(title or f"sweep over {param}")
    return save_figure(fig, path)


def _grid_matrix(rows, grid, agent: str, key: str) -> np.ndarray:
    """``(len(axis0), len(axis1))`` values of ``key`` for ``agent`` (NaN where missing)."""
    (a0, a1), out = grid.axes, np.full(grid.shape, np.nan)
    for r in rows:
        if r["agent"] == agent:
            v = r.get(key)
            i, j = a0.values.index(r["cell"][a0.param]), a1.values.index(r["cell"][a1.param])
            out[i, j] = np.nan if v is None else v
    return out


def _heatmap(fig, ax, values, grid, title, fmt, cmap, vmin=None, vmax=None, text=None) -> None:
    """``values`` coloured, ``text`` (default ``values``) written in each cell with ``fmt``
    (a format string or a function of the value)."""
    a0, a1 = grid.axes
    text = values if text is None else text
    im = ax.imshow(values, origin="lower", aspect="auto", cmap=cmap, vmin=vmin, vmax=vmax)
    ax.set_xticks(range(len(a1.values)), [str(v) for v in a1.values])
    ax.set_yticks(range(len(a0.values)), [str(v) for v in a0.values])
    ax.set_xlabel(a1.param)
    ax.set_ylabel(a0.param)
    ax.set_title(title)
    for (i, j), v in np.ndenumerate(text):
        ax.text(
            j,
            i,
            "n/a" if not np.isfinite(v) else fmt(v) if callable(fmt) else fmt.format(v),
            ha="center",
            va="center",
            fontsize=8,
            color="black",
            bbox={"fc": "white", "alpha": 0.6, "lw": 0},
        )
    fig.colorbar(im, ax=ax, shrink=0.85)


def plot_heatmaps(rows: Sequence[dict[str, Any]], grid, agent: str, path) -> Path:
    """Success rate and median final error of one agent over a 2-D grid."""
    fig = Figure(figsize=(11, 4.5), layout="constrained")
    ax_s, ax_e = fig.subplots(1, 2)
    success = _grid_matrix(rows, grid, agent, "success_rate")
    error = _grid_matrix(rows, grid, agent, "final_error_median_m")
    _heatmap(fig, ax_s, success, grid, "success rate", "{:.0%}", "RdYlGn", 0.0, 1.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        log_err = np.log10(np.where(error > 0, error, np.nan))
    _heatmap(
        fig,
        ax_e,
        log_err,
        grid,
        "median final error (colour: log10 of metres)",
        format_length,
        "viridis_r",
        text=error,
    )
    fig.suptitle(agent)
    return save_figure(fig, path)


def plot_winner(cells: Sequence[dict[str, Any]], grid, path) -> Path:
    """Best agent per cell of a 2-D grid (success, then median final error); ties listed."""
    a0, a1 = grid.axes
    agents = list(dict.fromkeys(a for c in cells for a in c["winners"]))
    short = dict(zip(agents, agent_labels(agents)))
    names = list(dict.fromkeys(" = ".join(c["winners"]) for c in cells))
    index = np.full(grid.shape, np.nan)
    fig = Figure(figsize=(1.6 * len(a1.values) + 3, 0.8 * len(a0.values) + 2), layout="constrained")
    ax = fig.subplots()
    for c in cells:
        i, j = a0.values.index(c["cell"][a0.param]), a1.values.index(c["cell"][a1.param])
        index[i, j] = names.index(" = ".join(c["winners"]))
        text = "\n= ".join(short[a] for a in c["winners"])
        ax.text(j, i, text, ha="center", va="center", fontsize=7)
    cmap = ListedColormap([COLORS[k % len(COLORS)] for k in range(len(names))])
    ax.imshow(
        index,
        origin="lower",
        aspect="auto",
        cmap=cmap,
        alpha=0.45,
        vmin=-0.5,
        vmax=len(names) - 0.5,
    )
    ax.set_xticks(range(len(a1.values)), [str(v) for v in a1.values])
    ax.set_yticks(range(len(a0.values)), [str(v) for v in a0.values])
    ax.set_xlabel(a1.param)
    ax.set_ylabel(a0.param)
    ax.set_title("best agent per cell (success rate, then median final error)", fontsize=9)
    renamed = [f"{short[a]} = {a}" for a in agents if short[a] != a]
    if renamed:
        fig.text(0.01, 0.0, "; ".join(renamed), fontsize=7, va="bottom", wrap=True)
    return save_figure(fig, path)
