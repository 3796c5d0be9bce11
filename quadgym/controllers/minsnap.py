"""Minimum-snap trajectory through the gates, timed to the fastest feasible lap.

**Trajectory** (Mellinger and Kumar, ICRA 2011; the unconstrained form of Richter, Bry and
Roy, ISRR 2013): per axis, one 7th-order polynomial per segment between consecutive
waypoints (the start, then every gate centre of every lap), minimizing ``sum_i int snap^2``
subject to the waypoint positions, rest at the start (velocity, acceleration, jerk 0) and
continuity of derivatives 1-6 at every interior waypoint; velocities there and the final
state are free (natural boundary conditions). The equality-constrained QP is solved in
closed form through its KKT system. Each segment is written in normalized time
``tau = (t - t_i) / T_i`` for conditioning.

**Time allocation.** Scaling every segment time by ``a`` leaves the path unchanged and scales
the k-th derivative by ``a^-k``; so for a relative allocation the fastest feasible total time
is a bisection on ``a`` (:func:`fastest_scale`). Feasible (:func:`feasibility`): along the
sampled trajectory, the thrust that flatness demands (docs/model.md "Rigid body";
``f_t R e3 = m (g e3 - r'') - K_t r'``, as in :mod:`quadgym.controllers.flatness`) stays
within ``[min, max]`` fractions of ``QuadrotorParams.max_thrust_N``, the tilt of ``R e3``
within ``max_tilt_rad`` and the body rate ``|z_b x z_b'|`` within ``max_body_rate_rad_s``.
The relative allocation is searched too (:func:`plan_track`): segment times proportional to
``distance^beta`` for a few ``beta``, then coordinate descent on each segment's share; a
candidate path counts only if its sphere of ``vehicle_radius_m`` keeps ``clearance_m`` from
every gate frame, pole, box and the ground (:func:`quadgym.geometry.contacts` on the
sampled path) and crosses every gate forward.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from quadgym.config import ConfigError, check_number
from quadgym.dynamics.params import QuadrotorParams
from quadgym.geometry import Track, TrackBatch, contacts

DEGREE = 7  # minimum snap: 2 * 4 - 1
N_COEFF = DEGREE + 1
CONTINUITY = 6  # derivatives 1..6 continuous at interior waypoints
RUN_OUT_M = 2.0  # the trajectory ends this far past the last gate


def _falling(i: np.ndarray, d: int) -> np.ndarray:
    """``i! / (i - d)!`` (0 where i < d)."""
    out = np.ones_like(i, dtype=np.float64)
    for k in range(d):
        out = out * (i - k)
    return np.where(i >= d, out, 0.0)


def _snap_cost(duration_s: float) -> np.ndarray:
    """``(8, 8)`` Hessian of ``int_0^T snap^2 dt`` in the normalized coefficients."""
    i = np.arange(N_COEFF)
    fi = _falling(i, 4)
    power = i[:, None] + i[None, :] - 7
    with np.errstate(divide="ignore", invalid="ignore"):
        q = np.where(power > 0, np.outer(fi, fi) / np.maximum(power, 1), 0.0)
    return q / duration_s**7


def _row(d: int, tau: float, duration_s: float) -> np.ndarray:
    """Coefficients ``(8,)`` of the d-th time derivative at normalized time ``tau``."""
    i = np.arange(N_COEFF)
    powers = np.where(i >= d, float(tau) ** np.maximum(i - d, 0), 0.0)
    return _falling(i, d) * powers / duration_s**d


def solve_min_snap(waypoints_m, durations_s) -> np.ndarray:
    """Normalized coefficients ``(M, 8, 3)`` of the minimum-snap path (module docstring).

    Args:
        waypoints_m: ``(M + 1, 3)`` positions, the first the start (at rest).
        durations_s: ``(M,)`` segment times.
    """
    w = np.asarray(waypoints_m, dtype=np.float64)
    t = np.asarray(durations_s, dtype=np.float64)
    m = t.size
    if w.shape != (m + 1, 3) or not (np.isfinite(w).all() and (t > 0).all()):
        raise ValueError(f"need (M + 1, 3) finite waypoints and M > 0 durations, got {w.shape}")
    n = N_COEFF * m
    q = np.zeros((n, n))
    rows, rhs = [], []

    def constraint(entries, value):
        row = np.zeros(n)
        for seg, vec in entries:
            row[seg * N_COEFF : (seg + 1) * N_COEFF] += vec
        rows.append(row)
        rhs.append(value)

    zero = np.zeros(3)
    for s in range(m):
        q[s * N_COEFF : (s + 1) * N_COEFF, s * N_COEFF : (s + 1) * N_COEFF] = _snap_cost(t[s])
        constraint([(s, _row(0, 0.0, t[s]))], w[s])
        constraint([(s, _row(0, 1.0, t[s]))], w[s + 1])
    for d in (1, 2, 3):
        constraint([(0, _row(d, 0.0, t[0]))], zero)
    for s in range(m - 1):
        for d in range(1, CONTINUITY + 1):
            constraint([(s, _row(d, 1.0, t[s])), (s + 1, -_row(d, 0.0, t[s + 1]))], zero)
    a, b = sp.csr_matrix(np.array(rows)), np.array(rhs)
    kkt = sp.bmat([[2.0 * sp.csr_matrix(q), a.T], [a, None]], format="csc")
    # sparse LU (SuperLU): the KKT matrix is mostly zeros, and a dense solve goes through
    # multithreaded BLAS, which thrashes on a loaded machine (53 ms against 0.8 ms here)
    sol = spla.splu(kkt).solve(np.concatenate([np.zeros((n, 3)), b]))
    return sol[:n].reshape(m, N_COEFF, 3)


@dataclass(frozen=True)
class PolynomialTrajectory:
    """Piecewise polynomial ``r(t)`` (NED m) with segment times; evaluates r..snap at any t.

    ``coeffs`` ``(M, 8, 3)`` are in normalized time per segment; ``durations_s`` ``(M,)``.
    Times outside ``[0, duration_s]`` are clipped to it. ``yaw_rad`` is the fixed reference
    yaw, or None for yaw along the horizontal velocity (the start yaw below 0.5 m/s).
    """

    coeffs: np.ndarray
    durations_s: np.ndarray
    start_yaw_rad: float = 0.0
    yaw_along_velocity: bool = False

    @property
    def duration_s(self) -> float:
        """Total time."""
        return float(self.durations_s.sum())

    @property
    def knot_times_s(self) -> np.ndarray:
        """``(M + 1,)`` times of the waypoints."""
        return np.concatenate([[0.0], np.cumsum(self.durations_s)])

    def scaled(self, factor: float) -> PolynomialTrajectory:
        """The same path with every segment time times ``factor`` (module docstring)."""
        return PolynomialTrajectory(
            self.coeffs, self.durations_s * factor, self.start_yaw_rad, self.yaw_along_velocity
        )

    def evaluate(self, t_s, order: int = 0) -> np.ndarray:
        """The ``order``-th derivative ``(len(t), 3)`` at times ``t_s`` (0 = position)."""
        t = np.clip(np.atleast_1d(np.asarray(t_s, dtype=np.float64)), 0.0, self.duration_s)
        knots = self.knot_times_s
        seg = np.clip(np.searchsorted(knots, t, side="right") - 1, 0, self.durations_s.size - 1)
        dur = self.durations_s[seg]
        tau = (t - knots[seg]) / dur
        i = np.arange(N_COEFF)
        basis = _falling(i, order) * tau[:, None] ** np.maximum(i - order, 0)
        basis = np.where(i >= order, basis, 0.0) / dur[:, None] ** order
        return np.einsum("ti,tik->tk", basis, self.coeffs[seg])

    def yaw(self, t_s) -> np.ndarray:
        """Reference yaw ``(len(t),)`` rad (class docstring)."""
        t = np.atleast_1d(np.asarray(t_s, dtype=np.float64))
        fixed = np.full(t.shape, self.start_yaw_rad)
        if not self.yaw_along_velocity:
            return fixed
        v = self.evaluate(t, 1)
        moving = np.hypot(v[:, 0], v[:, 1]) > 0.5
        return np.where(moving, np.arctan2(v[:, 1], v[:, 0]), fixed)

    def reference(self, t_s) -> dict[str, np.ndarray]:
        """``position, velocity, accel, jerk, snap`` ``(N, 3)`` and ``yaw`` ``(N,)`` at ``t_s``.

        ``velocity`` and ``accel`` are what :class:`~quadgym.controllers.feedforward.
        FeedforwardController` reads (``act(state, position, yaw, reference=...)``).
        """
        names = ("position", "velocity", "accel", "jerk", "snap")
        out = {name: self.evaluate(t_s, k) for k, name in enumerate(names)}
        out["yaw"] = self.yaw(t_s)
        return out

    def horizon(self, t_s, steps: int, dt_s: float) -> dict[str, np.ndarray]:
        """:meth:`reference` at ``t_s`` plus the next ``steps`` points every ``dt_s``.

        For N start times ``t_s`` ``(N,)``: ``horizon_offset`` ``(N, steps + 1, 3)`` =
        ``r(t + k dt) - r(t)``, ``horizon_velocity`` and ``horizon_accel`` alike (what
        :class:`~quadgym.controllers.mpc.MPCController` reads).
        """
        t = np.atleast_1d(np.asarray(t_s, dtype=np.float64))
        grid = (t[:, None] + dt_s * np.arange(steps + 1)).reshape(-1)
        shape = (t.size, steps + 1, 3)
        pos = self.evaluate(grid, 0).reshape(shape)
        out = self.reference(t)
        out["horizon_offset"] = pos - pos[:, :1]
        out["horizon_velocity"] = self.evaluate(grid, 1).reshape(shape)
        out["horizon_accel"] = self.evaluate(grid, 2).reshape(shape)
        return out


# --------------------------------------------------------------------------- feasibility
@dataclass(frozen=True)
class Limits:
    """What a feasible trajectory keeps to (fractions of ``QuadrotorParams.max_thrust_N``)."""

    max_thrust_fraction: float = 0.8
    min_thrust_fraction: float = 0.1
    max_tilt_rad: float = 0.7
    max_body_rate_rad_s: float = 3.0
    vehicle_radius_m: float = 0.4
    clearance_m: float = 0.1
    samples_per_segment: int = 60

    def __post_init__(self) -> None:
        if not 0 <= self.min_thrust_fraction < self.max_thrust_fraction <= 1:
            raise ConfigError("need 0 <= min_thrust_fraction < max_thrust_fraction <= 1")
        for name in ("max_tilt_rad", "max_body_rate_rad_s", "vehicle_radius_m"):
            check_number(name, getattr(self, name), gt=0)


def _samples(traj: PolynomialTrajectory, per_segment: int) -> np.ndarray:
    knots = traj.knot_times_s
    frac = np.linspace(0.0, 1.0, per_segment, endpoint=False)
    t = (knots[:-1, None] + traj.durations_s[:, None] * frac).reshape(-1)
    return np.append(t, traj.duration_s)


def feasibility(traj: PolynomialTrajectory, params: QuadrotorParams, limits: Limits) -> dict:
    """Peak thrust fraction, minimum thrust fraction, tilt and body rate along ``traj``.

    Returns a dict of floats and ``feasible`` (bool) against ``limits``.
    """
    t = _samples(traj, limits.samples_per_segment)
    v, a, j = (traj.evaluate(t, k) for k in (1, 2, 3))
    m = params.mass_kg
    k_t = params.k_t_N_s_m if params.translational_drag else 0.0
    force = -m * a - k_t * v
    force[:, 2] += m * params.gravity_m_s2
    thrust = np.linalg.norm(force, axis=1)
    z_b = force / thrust[:, None]
    dforce = -m * j - k_t * a  # d/dt of force
    dz_b = (dforce - (dforce * z_b).sum(1)[:, None] * z_b) / thrust[:, None]
    out = {
        "max_thrust_fraction": float(thrust.max() / params.max_thrust_N),
        "min_thrust_fraction": float(thrust.min() / params.max_thrust_N),
        "max_tilt_rad": float(np.arccos(np.clip(z_b[:, 2], -1, 1)).max()),
        "max_body_rate_rad_s": float(np.linalg.norm(dz_b, axis=1).max()),
        "max_speed_m_s": float(np.linalg.norm(v, axis=1).max()),
    }
    out["feasible"] = bool(
        out["max_thrust_fraction"] <= limits.max_thrust_fraction
        and out["min_thrust_fraction"] >= limits.min_thrust_fraction
        and out["max_tilt_rad"] <= limits.max_tilt_rad
        and out["max_body_rate_rad_s"] <= limits.max_body_rate_rad_s
    )
    return out


def fastest_scale(traj, params, limits, tolerance: float = 1e-3) -> float:
    """Smallest time factor ``a`` with ``traj.scaled(a)`` feasible, by bisection on log a."""
    lo, hi = 1e-3, 1.0
    while not feasibility(traj.scaled(hi), params, limits)["feasible"]:
        lo, hi = hi, hi * 2.0
        if hi > 1e6:
            raise ValueError("no time scale makes the trajectory feasible: check the limits")
    while feasibility(traj.scaled(lo), params, limits)["feasible"] and lo > 1e-9:
        lo /= 2.0
    while hi / lo > 1.0 + tolerance:
        mid = math.sqrt(lo * hi)
        lo, hi = (
            (lo, mid) if feasibility(traj.scaled(mid), params, limits)["feasible"] else (mid, hi)
        )
    return hi


# --------------------------------------------------------------------------- planning
@dataclass(frozen=True)
class RacePlan:
    """A planned lap sequence: the timed trajectory and what was checked on it."""

    trajectory: PolynomialTrajectory
    feasibility: dict
    clearance_m: float  # smallest distance of the vehicle sphere to any solid along the path
    beta: float  # segment times ~ distance^beta before the descent

    @property
    def gate_times_s(self) -> np.ndarray:
        """``(G laps,)`` times at the gate centres; the last is the race time."""
        return self.trajectory.knot_times_s[1:-1]


def track_waypoints(track: Track, run_out_m: float = RUN_OUT_M) -> np.ndarray:
    """``(2 + G laps, 3)``: the start, every gate centre of every lap, then a point
    ``run_out_m`` past the last gate along its normal (the race is through it, not to it)."""
    centers = np.array([g.center_m for g in track.gates], dtype=np.float64)
    last = track.gates[-1]
    normal = last.rotation[:, 0]
    end = centers[-1] + run_out_m * normal
    start = np.asarray(track.start.position_m, dtype=np.float64)
    return np.concatenate([start[None], np.tile(centers, (track.laps, 1)), end[None]])


def path_clearance(traj: PolynomialTrajectory, track: Track, limits: Limits) -> float:
    """Smallest clearance of the vehicle sphere along ``traj``; -inf if a gate is passed
    backwards (its normal against the velocity at its waypoint)."""
    t = _samples(traj, limits.samples_per_segment)
    pos = traj.evaluate(t, 0)[:, None, :]
    hit = contacts(TrackBatch.from_track(track), pos, radius_m=limits.vehicle_radius_m)
    normals = np.tile(np.array([g.rotation[:, 0] for g in track.gates]), (track.laps, 1))
    vel = traj.evaluate(traj.knot_times_s[1:-1], 1)
    if np.any((vel * normals).sum(axis=1) <= 0.0):
        return -math.inf
    return float(hit.clearance_m[0])


def _timed(waypoints, shares, params, limits, start_yaw, along):
    traj = PolynomialTrajectory(solve_min_snap(waypoints, shares), shares, start_yaw, along)
    return traj.scaled(fastest_scale(traj, params, limits))


def plan_track(
    track: Track,
    params: QuadrotorParams,
    limits: Limits | None = None,
    yaw_along_velocity: bool = False,
    betas=(0.5, 0.75, 1.0),
    descent_rounds: int = 2,
    best_effort: bool = False,
) -> RacePlan:
    """Fastest feasible minimum-snap trajectory through ``track`` (module docstring).

    With ``best_effort``, a track on which no candidate keeps the clearance starts the
    descent from the candidate that comes closest to it instead of raising; the descent
    takes the first allocation that keeps the margin, then only faster ones, so the plan
    keeps the margin where a rescaled allocation does and is otherwise that clearest
    candidate (``clearance_m`` below the margin, negative where the path touches a solid).

    Raises:
        ValueError: no candidate allocation keeps the clearance (the message names it).
    """
    limits = limits or Limits()
    w = track_waypoints(track)
    dist = np.linalg.norm(np.diff(w, axis=0), axis=1)
    yaw0 = track.start.yaw_rad
    best, best_beta, clearest = None, None, (-math.inf, None, None)
    for beta in betas:
        traj = _timed(w, dist**beta, params, limits, yaw0, yaw_along_velocity)
        clear = path_clearance(traj, track, limits)
        if clear > clearest[0]:
            clearest = (clear, traj, beta)
        if clear >= limits.clearance_m and (best is None or traj.duration_s < best.duration_s):
            best, best_beta = traj, beta
    keeps = best is not None
    if best is None and best_effort and clearest[1] is not None:
        best, best_beta = clearest[1], clearest[2]
    if best is None:
        raise ValueError(
            f"no min-snap allocation keeps {limits.clearance_m} m clearance on "
            f"track {track.name!r} (best {clearest[0]:.3f} m)"
        )
    for _ in range(descent_rounds):
        for i in range(best.durations_s.size):
            for factor in (0.85, 1.15):
                shares = best.durations_s.copy()
                shares[i] *= factor
                traj = _timed(w, shares, params, limits, yaw0, yaw_along_velocity)
                faster = traj.duration_s < best.duration_s or not keeps
                if faster and path_clearance(traj, track, limits) >= limits.clearance_m:
                    best, keeps = traj, True
    return RacePlan(
        best, feasibility(best, params, limits), path_clearance(best, track, limits), best_beta
    )
