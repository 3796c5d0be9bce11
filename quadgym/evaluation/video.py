"""MP4 flight videos: agents side by side on the same seeded episodes.

:func:`write_comparison_video` draws recorded :class:`~quadgym.evaluation.rollout.Trajectories`
(one per agent, e.g. from :func:`~quadgym.evaluation.rollout.compare`): one 3-D panel per agent,
the first ``episodes`` episodes one after the other. The panel fits the recording
(:mod:`quadgym.evaluation.video_scenes`): one vehicle (arms and rotor discs from the recorded
attitude; front arm red, "+" layout of MODEL.md) with its trail and target (waypoints, or
the reference path when the target moves); a fleet's whole group, one colour per drone, near
misses and contacts drawn (:mod:`quadgym.evaluation.video_fleet`); a race's gates at their
poses, poles and boxes, the gates passed (:mod:`quadgym.evaluation.video_race`). An overlay
gives the time, the task's figures and, once the episode ended, its reason. Axes are
east-north-up (world NED ``(x, y, z)`` drawn as ``(y, x, -z)``).

Frames are drawn with matplotlib's Agg canvas (one figure, artists updated in place) and
encoded with imageio's ffmpeg writer (H.264, yuv420p: plays in browsers and common players);
``imageio-ffmpeg`` ships the ffmpeg binary.
"""

from __future__ import annotations

import contextlib
import errno
import os
import shutil
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from quadgym.evaluation import world
from quadgym.evaluation.rollout import Trajectories
from quadgym.evaluation.video_scenes import enu, panel_class
from quadgym.files import file_mode

DEFAULT_FPS = 25.0


@dataclass(frozen=True)
class VideoResult:
    """What :func:`write_comparison_video` wrote."""

    path: Path
    frames: int
    fps: float
    width: int
    height: int
    episodes: int
    agents: tuple[str, ...]


def frame_samples(length: int, stride: int, hold_frames: int) -> np.ndarray:
    """Sample indices drawn for an episode of ``length`` steps: every ``stride``-th sample,
    the last one, then the last one held for ``hold_frames`` frames."""
    idx = np.arange(0, length + 1, stride)
    if idx[-1] != length:
        idx = np.append(idx, length)
    return np.concatenate([idx, np.full(hold_frames, length)]).astype(np.int64)


def _limits(panels, trajs: Sequence[Trajectories], ep: int, arm_m: float) -> tuple:
    """Equal-span ENU limits covering every panel's flight, targets and world in ``ep``."""
    pts = [panel.points(t, ep) for panel, t in zip(panels, trajs)]
    e, n, u = enu(np.concatenate(pts))
    lo, hi = np.array([e.min(), n.min(), u.min()]), np.array([e.max(), n.max(), u.max()])
    centre, span = (lo + hi) / 2.0, max(float(np.max(hi - lo)) + 4.0 * arm_m, 1.0)
    return tuple((c - span / 2.0, c + span / 2.0) for c in centre)


def _draw_episode(canvas, panels, trajs, ep, stride, hold, arm_length_m, emit) -> int:
    """Draw episode ``ep`` of every agent, ``emit`` each RGB frame; returns the frame count."""
    length = max(int(t.length[world.episode_rows(t, ep)].max()) for t in trajs)
    lim = _limits(panels, trajs, ep, arm_length_m)
    for panel, traj in zip(panels, trajs):
        small = not panel.true_scale  # drawn at least 1/12 of the view, to stay visible
        arm = max(arm_length_m, (lim[0][1] - lim[0][0]) / 12.0) if small else arm_length_m
        panel.start_episode(traj, ep, lim, arm)
    canvas.draw()  # the static part: floor grid, targets, the world, titles
    background = canvas.copy_from_bbox(canvas.figure.bbox)
    samples = frame_samples(length, stride, hold)
    for k in samples:
        canvas.restore_region(background)
        for panel, traj in zip(panels, trajs):
            panel.draw_sample(traj, ep, int(k))
        emit(np.asarray(canvas.buffer_rgba())[:, :, :3])
    return len(samples)


def _check(trajs: Sequence[Trajectories], episodes: int, path: Path) -> None:
    if not trajs or not all(isinstance(t, Trajectories) for t in trajs):
        raise ValueError("trajs must be a non-empty list of Trajectories")
    if path.suffix.lower() != ".mp4":
        raise ValueError(f"path must end in .mp4, got {str(path)!r}")
    have = min(world.episode_count(t) for t in trajs)
    if not (isinstance(episodes, (int, np.integer)) and 1 <= episodes <= have):
        raise ValueError(f"episodes must be an integer in [1, {have}], got {episodes!r}")
    if len({t.dt for t in trajs}) != 1:
        raise ValueError(f"trajectories have different control periods {[t.dt for t in trajs]}")
    rows = episodes * world.drones_per_episode(trajs[0])
    first = trajs[0].initial_state[:rows]
    for t in trajs[1:]:
        if not np.array_equal(t.initial_state[:rows], first):
            raise ValueError(
                f"agent {t.agent!r} starts from other states than {trajs[0].agent!r}; roll "
                "them out on the same seed (quadgym.evaluation.compare)"
            )


def _check_options(fps, panel_px) -> tuple[float, int, int]:
    """Validated ``(fps, panel width, panel height)``."""
    fps = DEFAULT_FPS if fps is None else float(fps)
    if not (np.isfinite(fps) and fps > 0):
        raise ValueError(f"fps must be a number > 0, got {fps!r}")
    width, height = (int(v) for v in panel_px)
    if width % 8 or height % 8 or width < 64 or height < 64:
        raise ValueError(f"panel_px must be multiples of 8 and >= 64, got {panel_px!r}")
    return fps, width, height


def _figure(trajs: Sequence[Trajectories], width: int, height: int):
    """``(canvas, panels, header)``: one panel per agent side by side, a title line above."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    n = len(trajs)
    fig = Figure(figsize=(n * width / 100.0, height / 100.0), dpi=100)
    canvas = FigureCanvasAgg(fig)
    fig.subplots_adjust(left=0.0, right=1.0, bottom=0.02, top=0.9, wspace=0.0)
    panels = [panel_class(t)(fig, i, n, t.agent, t) for i, t in enumerate(trajs)]
    return canvas, panels, fig.text(0.5, 0.97, "", ha="center", va="top", fontsize=9)


@contextlib.contextmanager
def _atomic_mp4(path: Path, fps: float):
    """Yields ``append(frame)`` of an H.264 MP4 written to a temp file beside ``path`` and
    renamed onto it when the block ends without error (else removed)."""
    import imageio.v2 as imageio

    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=".mp4", dir=path.parent)
    os.fchmod(fd, file_mode())
    os.close(fd)
    try:
        writer = imageio.get_writer(
            tmp,
            format="FFMPEG",
            mode="I",
            fps=fps,
            codec="libx264",
            pixelformat="yuv420p",
            macro_block_size=8,
            ffmpeg_log_level="error",
            output_params=["-movflags", "+faststart"],
        )
        frames = 0

        def append(frame) -> None:
            nonlocal frames
            try:
                writer.append_data(frame)
            except OSError:  # ffmpeg quit (a full disk, ...); its message spans many lines
                raise _incomplete(path, f"ffmpeg stopped after {frames} frames") from None
            frames += 1

        with writer:
            yield append
        _check_complete(tmp, frames, path)
        with open(tmp, "rb") as fh:  # on disk before it takes the final name
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def _check_complete(tmp: str, frames: int, path: Path) -> None:
    """OSError unless the MP4 that ffmpeg closed holds every frame: imageio-ffmpeg does not
    check ffmpeg's exit status, so a full disk would otherwise leave a truncated file."""
    import imageio_ffmpeg

    try:
        counted, _ = imageio_ffmpeg.count_frames_and_secs(tmp)
    except (RuntimeError, OSError, ValueError) as exc:
        counted, why = 0, " ".join(str(exc).split())[:200]
    else:
        why = f"{counted} of {frames} frames readable"
    if counted != frames:
        raise _incomplete(path, why)


def _incomplete(path: Path, why: str) -> OSError:
    """The one-line error of an MP4 that could not be completed (ENOSPC when the disk is full)."""
    free = shutil.disk_usage(path.parent).free
    return OSError(
        errno.ENOSPC if free < 2**20 else errno.EIO,
        f"{path.name} could not be completed ({why}; {free / 2**20:.1f} MB free)",
        str(path),
    )


def write_comparison_video(
    trajs: Sequence[Trajectories],
    path: str | os.PathLike,
    episodes: int = 1,
    fps: float | None = None,
    panel_px: tuple[int, int] = (480, 360),
    hold_s: float = 0.5,
    arm_length_m: float | None = None,
) -> VideoResult:
    """Write an MP4 of the first ``episodes`` episodes, one panel per agent, side by side.

    Args:
        trajs: one :class:`Trajectories` per agent, rolled out on the same seed.
        path: the ``.mp4`` to write (atomically: temp file in the same directory, rename).
        episodes: how many episodes per agent (shown one after the other).
        fps: video frame rate; samples are subsampled by ``round(control_hz / fps)`` so the
            video plays in (near) real time. Default 25.
        panel_px: (width, height) of one panel in pixels (multiples of 8).
        hold_s: how long the final state of each episode stays on screen, seconds.
        arm_length_m: arm length drawn (default the packaged vehicle's); drawn at least 1/12
            of the view so the vehicle stays visible.
    """
    from quadgym.extras import require

    require("video", "a flight video", ("imageio", "imageio_ffmpeg"))
    path = Path(path)
    _check(trajs, episodes, path)
    fps, width, height = _check_options(fps, panel_px)
    if arm_length_m is None:
        from quadgym.dynamics import QuadrotorParams

        arm_length_m = QuadrotorParams.default().arm_length_m
    stride = max(1, round(1.0 / (trajs[0].dt * fps)))
    hold = max(0, round(hold_s * fps))
    n = len(trajs)
    canvas, panels, header = _figure(trajs, width, height)
    frames = 0
    with _atomic_mp4(path, fps) as append:
        for ep in range(episodes):
            header.set_text(f"episode {ep + 1}/{episodes} (same seeded start for all)")
            frames += _draw_episode(canvas, panels, trajs, ep, stride, hold, arm_length_m, append)
    return VideoResult(
        path, frames, fps, n * width, height, episodes, tuple(t.agent for t in trajs)
    )
