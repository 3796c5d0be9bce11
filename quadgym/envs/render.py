"""``rgb_array`` frames: a small matplotlib 3-D view of the body, its rotors and the target."""

from __future__ import annotations

import numpy as np

from quadgym.tasks.core import rotation_rows


def render_frame(x: np.ndarray, target: np.ndarray, params, cache: dict, size_px: int = 320):
    """Draw state ``x`` (16,) and ``target`` (3,) (NED); returns ``(H, W, 3)`` uint8."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    if "fig" not in cache:
        fig = Figure(figsize=(size_px / 80, size_px / 80), dpi=80)
        cache["fig"], cache["canvas"] = fig, FigureCanvasAgg(fig)
        cache["ax"] = fig.add_subplot(projection="3d")
    fig, ax = cache["fig"], cache["ax"]
    ax.cla()
    R = np.array(rotation_rows(*x[0:3])).reshape(3, 3)
    pos = x[9:12]
    arm = params.arm_length_m
    rotors = (R @ (arm * np.array([[1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]]).T)).T + pos

    # Plot in an east-north-up view: (y, x, -z).
    def enu(p):
        p = np.atleast_2d(p)
        return p[:, 1], p[:, 0], -p[:, 2]

    for a, b, color in ((0, 2, "tab:red"), (1, 3, "tab:blue")):
        ax.plot(*enu(np.stack([rotors[a], rotors[b]])), color=color, lw=3)
    ax.scatter(*enu(rotors), color="k", s=12)
    ax.scatter(*enu(target), color="tab:green", marker="x", s=60)
    lim = 1.5
    centre = target
    ax.set_xlim(centre[1] - lim, centre[1] + lim)
    ax.set_ylim(centre[0] - lim, centre[0] + lim)
    ax.set_zlim(-centre[2] - lim, -centre[2] + lim)
    ax.set_xlabel("east")
    ax.set_ylabel("north")
    ax.set_zlabel("up")
    cache["canvas"].draw()
    frame = np.asarray(cache["canvas"].buffer_rgba())[:, :, :3]
    return frame.copy()
