"""``track``: follow a time-parameterized reference r(t) (circle, figure-eight, random).

The target is the reference point at the episode time ``t = steps * dt``; the reference
(kind, size, period, start phase) is drawn per episode by
:func:`quadgym.tasks.reference.sample_reference` and kept in
``TaskState.task_fields["reference"]`` as one ``(3 + 9 K, N)`` array: centre (3), then
amplitudes, angular rates and phases ``(3 K)`` each, axis-major
(``quadgym.tasks.reference.Reference`` flattened; K = terms per axis). The
reference starts at the home point at ``t = 0``, so hover's start distribution applies.

Observation: hover's, with ``err`` = position - r(t), ``vel`` = velocity - r'(t), plus
``ref_vel`` r'(t), ``ref_acc`` r''(t) and ``lookahead`` r(t + k dt) - r(t) for k in
``track.lookahead_steps``. Reward: hover's terms on the position and velocity tracking
errors. Success: no crash and the RMS position error over the steps after
``track.transient_s`` below ``track.success_rms_m`` at the time limit (``info`` adds
``tracking_rms_m`` and ``tracking_max_m``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from quadgym.tasks.config import TaskConfig
from quadgym.tasks.hover import HoverTask
from quadgym.tasks.observation import ObservationLayout
from quadgym.tasks.reference import Reference, TrackConfig, sample_reference
from quadgym.tasks.registry import register
from quadgym.tasks.state import TaskState


@dataclass(frozen=True)
class TrackTaskConfig(TaskConfig):
    """TaskConfig with the ``track`` section (:class:`~quadgym.tasks.reference.TrackConfig`)."""

    track: TrackConfig = field(default_factory=TrackConfig)


def pack_reference(ref: Reference) -> np.ndarray:
    """``Reference`` -> the ``(3 + 9 K, N)`` array kept in ``TaskState.reference``."""
    n = ref.center.shape[1]
    return np.concatenate([ref.center, *(a.reshape(-1, n) for a in ref[1:])])


def unpack_reference(packed: np.ndarray) -> Reference:
    """Inverse of :func:`pack_reference`."""
    packed = np.asarray(packed, dtype=np.float64)
    k = (packed.shape[0] - 3) // 9
    n = packed.shape[1]
    a, w, p = (packed[3 + 3 * k * i : 3 + 3 * k * (i + 1)].reshape(3, k, n) for i in range(3))
    return Reference(packed[:3].copy(), a, w, p)


class TrackTask(HoverTask):
    """Track ``r(t)``; ``targets[0]`` is the current reference point."""

    name = "track"
    env_id = "quadgym/Track-v0"
    config_class = TrackTaskConfig
    state_fields = ("reference", "track_stats")
    summary_columns = (
        ("track rms [m]", "tracking_rms_mean_m", "{:.3f}"),
        ("track max [m]", "tracking_max_mean_m", "{:.3f}"),
        ("lag [s]", "tracking_lag_mean_s", "{:.2f}"),
    )

    def __init__(self, cfg: TaskConfig, params, plant) -> None:
        super().__init__(cfg, params, plant)
        tc = cfg.track
        self.k_terms = tc.random_terms if tc.reference == "random" else 1
        self.moving_axes = (0, 1, 2) if tc.reference == "random" else (0, 1)  # shapes: z fixed
        self.lookahead = tuple(tc.lookahead_steps)
        self.transient_steps = round(tc.transient_s * cfg.control_hz)

    @staticmethod
    def make_layout(cfg: TaskConfig, params) -> ObservationLayout:
        """Hover's terms plus r', r'' and the lookahead points."""
        return ObservationLayout.from_config(cfg, params, tuple(cfg.track.lookahead_steps))

    # ------------------------------------------------------------ the reference, over components
    def _terms(self, ref, axis: int):
        k = self.k_terms
        for j in range(k):
            i = 3 + axis * k + j
            yield ref[i], ref[i + 3 * k], ref[i + 6 * k]

    def _position(self, ref, t, m) -> list:
        """r(t) as 3 components (``reference.evaluate``'s sum, written over components)."""
        out = []
        for axis in range(3):
            if axis not in self.moving_axes:
                out.append(ref[axis])
                continue
            total = 0.0
            for amp, omega, phase in self._terms(ref, axis):
                total = total + amp * (m.sin(omega * t + phase) - m.sin(phase))
            out.append(ref[axis] + total)
        return out

    def _velocity_accel(self, ref, t, m, accel: bool = True) -> tuple[list, list | None]:
        """r'(t) and (if ``accel``) r''(t), 3 components each."""
        vel, acc = [], []
        for axis in range(3):
            v = a = ref[axis] * 0.0  # zero of the component's kind (float or row)
            if axis in self.moving_axes:
                for amp, omega, phase in self._terms(ref, axis):
                    arg = omega * t + phase
                    v = v + amp * omega * m.cos(arg)
                    if accel:
                        a = a + amp * omega * omega * m.sin(arg)
            vel.append(v)
            acc.append(-a)
        return vel, (acc if accel else None)

    # ------------------------------------------------------------ task functions
    def initial_fields(self, rng: np.random.Generator, n: int) -> dict:
        """Draw the references (size, period, phase) before hover's start around r(0)."""
        home = np.asarray(self.cfg.target_position_m, dtype=np.float64)
        ref = sample_reference(rng, n, home, self.cfg.track)
        return {"reference": pack_reference(ref), "track_stats": np.zeros((2, n))}

    def _advance(self, s: TaskState, a, rng):
        ref = s.task_fields["reference"]
        t = (s.steps + 1) * self.dt
        target = np.array([self._position(ref, t, np)])
        nxt, rot, vel = super()._advance(s._replace(targets=target), a, rng)
        dist = nxt.distance_m
        after = nxt.steps > self.transient_steps  # counts toward the RMS
        stats = s.task_fields["track_stats"]
        stats = np.array([stats[0] + dist * dist * after, np.maximum(stats[1], dist * after)])
        own = {"reference": ref, "track_stats": stats}
        return nxt._replace(task_fields=own), rot, vel

    def _reference_inputs(self, s: TaskState, vel, rot):
        ref, t = s.task_fields["reference"], s.steps * self.dt
        ref_vel, ref_acc = self._velocity_accel(ref, t, np)
        here = self._position(ref, t, np)
        ahead = []
        for k in self.lookahead:
            p = self._position(ref, t + k * self.dt, np)
            ahead += [p[i] - here[i] for i in range(3)]
        rel = [vel[i] - ref_vel[i] for i in range(3)]
        return rel, {"ref_vel": ref_vel, "ref_acc": ref_acc, "lookahead": ahead}

    def _reward(self, s: TaskState, a, nxt: TaskState, rot, vel, code):
        """Hover's reward terms on the tracking errors |p - r| and |v - r'|."""
        ref = nxt.task_fields["reference"]
        ref_vel, _ = self._velocity_accel(ref, nxt.steps * self.dt, np, accel=False)
        rel = [vel[i] - ref_vel[i] for i in range(3)]
        return super()._reward(s, a, nxt, rot, rel, code)

    def tracking_error(self, state: TaskState) -> tuple[np.ndarray, np.ndarray]:
        """RMS and max position error ``(N,)`` m after the transient (NaN before it ends)."""
        count = state.steps - self.transient_steps
        stats = state.task_fields["track_stats"]
        with np.errstate(invalid="ignore", divide="ignore"):
            rms = np.where(count > 0, np.sqrt(stats[0] / np.maximum(count, 1)), np.nan)
        return rms, np.where(count > 0, stats[1], np.nan)

    def success(self, state, code, terminated):
        """Not crashed and the RMS error after the transient below ``track.success_rms_m``."""
        rms, _ = self.tracking_error(state)
        return ~terminated & (rms < self.cfg.track.success_rms_m)

    def episode_info(self, state: TaskState, done: np.ndarray) -> dict:
        """``tracking_rms_m`` and ``tracking_max_m`` after the transient."""
        rms, worst = self.tracking_error(state)
        return {"tracking_rms_m": rms, "tracking_max_m": worst}

    @classmethod
    def trajectory_meta(cls, cfg: TaskConfig) -> dict:
        """The transient after which the tracking metrics count."""
        return {"transient_s": cfg.track.transient_s}

    @classmethod
    def episode_metrics(cls, traj) -> dict[str, np.ndarray]:
        """Tracking RMS, max and lag after the transient (:func:`tracking_errors`)."""
        rms, worst, lag = tracking_errors(
            traj.position, traj.target, traj.length, traj.dt, traj.meta["transient_s"]
        )
        return {"tracking_rms_m": rms, "tracking_max_m": worst, "tracking_lag_s": lag}


def tracking_errors(
    position: np.ndarray,
    reference: np.ndarray,
    length: np.ndarray,
    dt: float,
    transient_s: float,
    max_lag_s: float = 2.0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(rms_m, max_m, lag_s)`` ``(N,)`` of flown ``position`` against ``reference`` r(t_k)
    (both ``(T+1, N, 3)``) over samples ``k0 = round(transient_s / dt) < k <= length``
    (module docstring). The lag scores every shift ``j`` on the same samples
    ``k0 + J < k <= length - J`` (``J = max_lag_s / dt`` steps).
    """
    samples = position.shape[0]
    k0 = round(transient_s / dt)
    k = np.arange(samples)[:, None]
    valid = (k > k0) & (k <= np.asarray(length)[None, :])
    count = valid.sum(0)
    dist = np.linalg.norm(position - reference, axis=-1)
    sq = np.where(valid, dist, 0.0) ** 2
    with np.errstate(invalid="ignore", divide="ignore"):
        rms = np.where(count > 0, np.sqrt(sq.sum(0) / count), np.nan)
    worst = np.where(count > 0, np.where(valid, dist, -np.inf).max(0), np.nan)
    big = round(max_lag_s / dt)
    shifts = np.arange(-big, big + 1)
    scored = valid & (k > k0 + big) & (k + big <= np.asarray(length)[None, :])
    cost = np.full((shifts.size, position.shape[1]), np.inf)
    for i, j in enumerate(shifts):  # r(t - j dt) is reference sample k - j
        shifted = np.roll(reference, j, axis=0)
        sq = np.sum((position - shifted) ** 2, axis=-1)
        cost[i] = np.where(scored, sq, 0.0).sum(0)
    lag = np.where(scored.any(0), shifts[np.argmin(cost, axis=0)] * dt, np.nan)
    return rms, worst, lag


register(TrackTask)
