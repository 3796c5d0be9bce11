"""Rendering: ``rgb_array`` frames and the live ``human`` window, one matplotlib 3-D drawing.

:func:`draw_state` draws the body with its rotors (front arm red, "+" layout of docs/model.md)
and the target in an east-north-up view (world NED ``(x, y, z)`` drawn as ``(y, x, -z)``).
:func:`render_frame` draws it on an off-screen Agg canvas; :class:`HumanWindow` in a Tk window
(matplotlib's ``FigureCanvasTkAgg``, independent of pyplot and of ``MPLBACKEND``), paced at the
env's ``metadata["render_fps"]`` (like Gymnasium's classic-control human mode), dropping the
frames it cannot draw in time.
"""

from __future__ import annotations

import math
import os
import sys
import time
from collections.abc import Sequence

import numpy as np

from quadgym.tasks.core import rotation_rows

ARMS_BODY = np.array([[1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]], dtype=np.float64)
VIEW_HALF_SPAN_M = 1.5
MIN_FRAME_GAP_S = 0.1  # the human window draws at least 10 frames per second of wall time
MAX_LAG_S = 0.25  # a slow caller is followed, not caught up with


class NoDisplayError(RuntimeError):
    """``render_mode="human"`` where no window can be shown."""


def _enu(p):
    p = np.atleast_2d(p)
    return p[:, 1], p[:, 0], -p[:, 2]


def draw_state(ax, x: np.ndarray, target: np.ndarray, params) -> None:
    """Draw state ``x`` (16,) and ``target`` (3,) (NED) on the 3-D axes ``ax`` (cleared)."""
    ax.cla()
    R = np.array(rotation_rows(x[0:3])).reshape(3, 3)
    pos = x[9:12]
    rotors = (R @ (params.arm_length_m * ARMS_BODY).T).T + pos
    for a, b, color in ((0, 2, "tab:red"), (1, 3, "tab:blue")):
        ax.plot(*_enu(np.stack([rotors[a], rotors[b]])), color=color, lw=3)
    ax.scatter(*_enu(rotors), color="k", s=12)
    ax.scatter(*_enu(target), color="tab:green", marker="x", s=60)
    lim, centre = VIEW_HALF_SPAN_M, target
    ax.set_xlim(centre[1] - lim, centre[1] + lim)
    ax.set_ylim(centre[0] - lim, centre[0] + lim)
    ax.set_zlim(-centre[2] - lim, -centre[2] + lim)
    ax.set_xlabel("east")
    ax.set_ylabel("north")
    ax.set_zlabel("up")


def render_frame(x: np.ndarray, target: np.ndarray, params, cache: dict, size_px: int = 320):
    """Draw state ``x`` (16,) and ``target`` (3,) (NED); returns ``(H, W, 3)`` uint8."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    if "fig" not in cache:
        fig = Figure(figsize=(size_px / 80, size_px / 80), dpi=80)
        cache["fig"], cache["canvas"] = fig, FigureCanvasAgg(fig)
        cache["ax"] = fig.add_subplot(projection="3d")
    draw_state(cache["ax"], x, target, params)
    cache["canvas"].draw()
    return np.asarray(cache["canvas"].buffer_rgba())[:, :, :3].copy()


def has_display() -> bool:
    """Whether a window can be opened here (macOS, Windows, or an X display)."""
    return sys.platform in ("darwin", "win32") or bool(os.environ.get("DISPLAY"))


def render_modes() -> list[str]:
    """An env's ``metadata["render_modes"]`` here: ``"human"`` only where a display exists.

    The classes declare both modes (``gym.make(..., render_mode="human")`` reaches the env and
    its clear error); an instance lists what works on this machine, so Gymnasium's
    ``check_env``, which opens every listed mode, passes on a headless machine too.
    """
    return ["rgb_array", "human"] if has_display() else ["rgb_array"]


def check_display() -> None:
    """Raise :class:`NoDisplayError` (one line) where a window cannot be opened."""
    if has_display():
        return
    raise NoDisplayError(
        'render_mode="human" needs a display, but DISPLAY is not set; use '
        'render_mode="rgb_array", or run under a virtual display (xvfb-run python ...)'
    )


class _LivePanel:
    """The artists of one env's panel, updated in place (a redraw from scratch is slower)."""

    def __init__(self, ax) -> None:
        empty = ([], [], [])
        self.ax = ax
        self.arms = [ax.plot(*empty, color=c, lw=3)[0] for c in ("tab:red", "tab:blue")]
        self.hubs = ax.plot(*empty, ls="", marker="o", ms=3, color="k")[0]
        self.target = ax.plot(*empty, ls="", marker="x", ms=8, mew=2, color="tab:green")[0]
        ax.set_xlabel("east")
        ax.set_ylabel("north")
        ax.set_zlabel("up")

    def update(self, x: np.ndarray, target: np.ndarray, params) -> None:
        """Move the body to state ``x`` (16,) and the marker to ``target`` (3,), NED."""
        R = np.array(rotation_rows(x[0:3])).reshape(3, 3)
        rotors = (R @ (params.arm_length_m * ARMS_BODY).T).T + x[9:12]
        for line, (a, b) in zip(self.arms, ((0, 2), (1, 3))):
            line.set_data_3d(*_enu(np.stack([rotors[a], rotors[b]])))
        self.hubs.set_data_3d(*_enu(rotors))
        self.target.set_data_3d(*_enu(target))
        e, n, u = (float(v[0]) for v in _enu(target))
        lim = VIEW_HALF_SPAN_M
        self.ax.set_xlim(e - lim, e + lim)
        self.ax.set_ylim(n - lim, n + lim)
        self.ax.set_zlim(u - lim, u + lim)


class HumanWindow:
    """A Tk window showing the rendered envs live, one 3-D panel each.

    Args:
        fps: steps per second shown (``metadata["render_fps"]``, the control rate: real
            time); frames that cannot be drawn in time are dropped (:meth:`show`).
        panels: number of envs drawn side by side.
        title: the window title.
    """

    def __init__(self, fps: float, panels: int = 1, title: str = "quadgym") -> None:
        check_display()
        try:
            import tkinter

            from matplotlib.backends.backend_tkagg import FigureCanvasTkAgg
            from matplotlib.figure import Figure

            self.root = tkinter.Tk()
        except Exception as exc:  # no Tk, or the display refused the connection
            raise NoDisplayError(
                f'render_mode="human" could not open a window: {" ".join(str(exc).split())}'
            ) from exc
        self.root.title(title)
        self.root.protocol("WM_DELETE_WINDOW", self.close)
        self.fig = Figure(figsize=(4.0 * panels, 4.0), dpi=80)
        self.panels = [
            _LivePanel(self.fig.add_subplot(1, panels, i + 1, projection="3d"))
            for i in range(panels)
        ]
        self.canvas = FigureCanvasTkAgg(self.fig, master=self.root)
        self.canvas.get_tk_widget().pack(fill="both", expand=True)
        self.period_s = 1.0 / float(fps)
        self.next_s = time.perf_counter()
        self.is_open = True
        self.shown = self.drawn = 0  # steps shown, frames drawn (the rest were dropped)
        self.drawn_s = -math.inf

    def show(self, states: Sequence[np.ndarray], targets: Sequence[np.ndarray], params) -> None:
        """Show one step (a state (16,) and target (3,) per panel) in its real-time slot.

        Step ``k`` belongs at ``k / fps`` after the first. Ahead of it the call waits; behind
        it (drawing a frame takes longer than a step) the frame is dropped, so the flight
        plays in real time, but at least every :data:`MIN_FRAME_GAP_S` a frame is drawn (a
        slow caller still sees every step). The window processes its events every call.
        """
        if not self.is_open:
            return
        now = time.perf_counter()
        if now <= self.next_s + self.period_s or now - self.drawn_s >= MIN_FRAME_GAP_S:
            for panel, x, target in zip(self.panels, states, targets):
                panel.update(x, target, params)
            self.canvas.draw()
            self.drawn += 1
            self.drawn_s = time.perf_counter()
        self.root.update()
        now = time.perf_counter()
        if self.next_s > now:
            time.sleep(self.next_s - now)
        self.next_s = max(self.next_s + self.period_s, now - MAX_LAG_S)
        self.shown += 1

    def close(self) -> None:
        """Destroy the window (idempotent)."""
        if self.is_open:
            self.is_open = False
            self.root.destroy()


def show_human(env) -> None:
    """Draw ``env.render_envs`` of a ``QuadVectorEnv`` in its window (opened on first use)."""
    if env._renderer is None:
        fps, n = env.metadata["render_fps"], len(env.render_envs)
        env._renderer = HumanWindow(fps, n, f"quadgym {env.cfg.task}")
    idx = env.render_envs
    env._renderer.show(env.task_state.x[:, idx].T, env.target[idx], env.params)


def close_renderer(renderer) -> None:
    """Release what :func:`render_frame` cached or close a :class:`HumanWindow`."""
    if isinstance(renderer, HumanWindow):
        renderer.close()
    elif renderer:
        renderer.clear()
