"""Decentralized collision avoidance: ORCA in 3D, shaping each drone's reference velocity.

Optimal Reciprocal Collision Avoidance (van den Berg, Guy, Lin & Manocha, "Reciprocal n-Body
Collision Avoidance", ISRR 2011, sec. 4-5; the 3D form of their RVO2-3D library). Each drone
sees its k nearest neighbours (:func:`quadgym.fleet.neighbours.nearest_neighbours`) and, per
neighbour, the velocity obstacle of a sphere of the summed radii truncated at the time
horizon ``tau``. ``u`` is the smallest change of the relative velocity that leaves the
obstacle, ``n`` its outward normal; each drone takes half the responsibility, so its allowed
velocities are the half-space ``(v - (v_i + u / 2)) . n >= 0``. The new velocity is the one
closest to the preferred one (straight at the goal) in all half-spaces and the speed ball.

No Python package with ORCA installs here (``rvo2`` and ``pyorca`` have no PyPI
distribution), so the geometry is written out below. The 3D linear programme of RVO2 is
replaced by Dykstra's alternating projections (Boyle & Dykstra 1986), which converge to the
same point (the Euclidean projection of the preferred velocity onto the intersection) and run
batched: each sweep handles all N x K drones at once, one constraint slot at a time (the loop
is over the k neighbour slots, never over drones). When the half-spaces do not intersect
(dense crowds) Dykstra returns a compromise after ``iterations`` sweeps, where RVO2 would
minimize the largest violation instead.

Perfectly symmetric head-on encounters leave ORCA with normals along the line of centres, so
both drones only brake (a deadlock). ``right_hand_bias`` tilts every normal by that fraction
about the vertical, toward the right of the approach; the tilt is the same function of the
geometry for both drones, so they stay reciprocal and pass right-hand side to right-hand
side, as in road traffic. All vectors NED (z down), world frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from quadgym.config import check, check_number, is_number
from quadgym.fleet.neighbours import nearest_neighbours

_DOWN = np.array([0.0, 0.0, 1.0])
_EPS = 1e-12


@dataclass(frozen=True)
class OrcaConfig:
    """ORCA parameters (YAML ``avoidance``; keys are these field names).

    ``radius_m`` is each drone's sphere plus a safety margin (the sum of two is the
    obstacle radius); ``time_horizon_s`` the look-ahead ``tau``; ``neighbours`` how many
    nearest drones constrain each one; ``sensing_range_m`` ignores drones farther away.
    """

    radius_m: float = 0.55
    time_horizon_s: float = 2.0
    max_speed_m_s: float = 2.0
    neighbours: int = 6
    sensing_range_m: float = 10.0
    right_hand_bias: float = 0.1
    iterations: int = 60

    def __post_init__(self) -> None:
        for key in ("radius_m", "time_horizon_s", "max_speed_m_s", "sensing_range_m"):
            check_number(f"avoidance.{key}", getattr(self, key), gt=0)
        bias = self.right_hand_bias
        check(is_number(bias) and 0 <= bias <= 1, "avoidance.right_hand_bias", "in [0, 1]", bias)
        for key in ("neighbours", "iterations"):
            value = getattr(self, key)
            integer = isinstance(value, int) and not isinstance(value, bool)
            check(integer and value >= 1, f"avoidance.{key}", "an integer >= 1", value)


def preferred_velocity(position_m, goal_m, max_speed_m_s: float, gain_1_s: float = 1.0):
    """Straight-line reference velocity ``(N, K, 3)``: ``gain (goal - p)`` capped at
    ``max_speed`` (full speed far away, slowing down linearly near the goal)."""
    error = np.asarray(goal_m, dtype=np.float64) - np.asarray(position_m, dtype=np.float64)
    v = gain_1_s * error
    speed = np.linalg.norm(v, axis=-1, keepdims=True)
    return v * np.minimum(1.0, max_speed_m_s / np.maximum(speed, _EPS))


def _unit(w):
    norm = np.linalg.norm(w, axis=-1, keepdims=True)
    return w / np.maximum(norm, _EPS), norm[..., 0]


def _cutoff_and_cone(rel_pos, rel_vel, combined_m, inv_tau):
    """``(u, n)`` for neighbours not yet in contact (ORCA paper sec. 5.2; RVO2-3D Agent.cpp):
    the closest boundary point is on the truncating sphere or on the cone's side."""
    w = rel_vel - inv_tau * rel_pos
    w_dot_p = np.einsum("...k,...k->...", w, rel_pos)
    w_len2 = np.einsum("...k,...k->...", w, w)
    on_sphere = (w_dot_p < 0.0) & (w_dot_p * w_dot_p > combined_m**2 * w_len2)
    n_sphere, w_len = _unit(w)
    u_sphere = (combined_m * inv_tau - w_len)[..., None] * n_sphere
    # Cone side: t solves the tangency |v - t p| = t r on the leg through the velocity.
    a = np.einsum("...k,...k->...", rel_pos, rel_pos)
    b = np.einsum("...k,...k->...", rel_pos, rel_vel)
    cross = np.cross(rel_pos, rel_vel)
    c = np.einsum("...k,...k->...", rel_vel, rel_vel) - np.einsum(
        "...k,...k->...", cross, cross
    ) / np.maximum(a - combined_m**2, _EPS)
    t = (b + np.sqrt(np.maximum(b * b - a * c, 0.0))) / np.maximum(a, _EPS)
    n_cone, w_cone_len = _unit(rel_vel - t[..., None] * rel_pos)
    u_cone = (combined_m * t - w_cone_len)[..., None] * n_cone
    sphere = on_sphere[..., None]
    return np.where(sphere, u_sphere, u_cone), np.where(sphere, n_sphere, n_cone)


def orca_halfspaces(rel_pos, rel_vel, velocity, valid, cfg: OrcaConfig, dt_s: float):
    """ORCA half-spaces ``(point, normal)`` ``(N, K, k, 3)``: allowed ``(v - point) . n >= 0``.

    ``rel_pos`` = ``p_j - p_i`` and ``rel_vel`` = ``v_i - v_j`` per neighbour slot; padding
    slots (``valid`` False) get a zero normal, which every velocity satisfies.
    """
    combined = 2.0 * cfg.radius_m
    dist2 = np.einsum("...k,...k->...", rel_pos, rel_pos)
    u, n = _cutoff_and_cone(rel_pos, rel_vel, combined, 1.0 / cfg.time_horizon_s)
    # Already overlapping: leave within one control step (ORCA paper sec. 5.2, last case).
    n_hit, w_len = _unit(rel_vel - rel_pos / dt_s)
    u_hit = (combined / dt_s - w_len)[..., None] * n_hit
    hit = (dist2 <= combined**2)[..., None]
    u, n = np.where(hit, u_hit, u), np.where(hit, n_hit, n)
    if cfg.right_hand_bias > 0:
        right = np.cross(_DOWN, n)  # NED: down x forward = right
        n, _ = _unit(n - cfg.right_hand_bias * right)
    n = np.where(valid[..., None], n, 0.0)
    return velocity[..., None, :] + 0.5 * u, n


def _project_halfspace(z, point, normal):
    gap = np.einsum("...k,...k->...", z - point, normal)
    return z + np.maximum(-gap, 0.0)[..., None] * normal


def _project_ball(z, radius):
    speed = np.linalg.norm(z, axis=-1, keepdims=True)
    return z * np.minimum(1.0, radius / np.maximum(speed, _EPS))


def closest_feasible(
    preferred, point, normal, max_speed: float, iterations: int, tol_m_s: float = 1e-9
):
    """Dykstra's projection of ``preferred`` ``(N, K, 3)`` onto the half-spaces ``(point,
    normal)`` ``(N, K, m, 3)`` and the ball ``|v| <= max_speed``.

    Stops early at a fixed point: a sweep in which no projection moved any velocity by more
    than ``tol_m_s`` leaves the iterate and every correction unchanged.
    """
    x = preferred.copy()
    slots = point.shape[-2]
    increments = np.zeros((slots + 1, *x.shape))
    for _ in range(iterations):
        moved = 0.0
        for s in range(slots + 1):
            z = x + increments[s]
            if s < slots:
                y = _project_halfspace(z, point[..., s, :], normal[..., s, :])
            else:
                y = _project_ball(z, max_speed)
            increments[s] = z - y
            moved = max(moved, float(np.max(np.abs(y - x), initial=0.0)))
            x = y
        if moved <= tol_m_s:
            break
    return x


def orca_velocity(position_m, velocity_m_s, preferred_m_s, cfg: OrcaConfig, dt_s: float):
    """New reference velocity ``(N, K, 3)`` for every drone of N envs x K drones.

    Args:
        position_m: ``(N, K, 3)`` NED positions.
        velocity_m_s: ``(N, K, 3)`` current world-frame velocities.
        preferred_m_s: ``(N, K, 3)`` the velocities each drone would fly without others
            (e.g. :func:`preferred_velocity`).
        cfg: ORCA parameters.
        dt_s: the control period (how fast drones already overlapping must separate).
    """
    vel = np.asarray(velocity_m_s, dtype=np.float64)
    nb = nearest_neighbours(position_m, vel, cfg.neighbours, max_range_m=cfg.sensing_range_m)
    rel_pos, rel_vel = nb.features[..., :3], -nb.features[..., 3:]  # v_i - v_j
    point, normal = orca_halfspaces(rel_pos, rel_vel, vel, nb.valid, cfg, dt_s)
    preferred = np.asarray(preferred_m_s, dtype=np.float64)
    return closest_feasible(preferred, point, normal, cfg.max_speed_m_s, cfg.iterations)


class OrcaReference:
    """A position controller flying each drone's ORCA-shaped straight-line velocity.

    Per drone, from its own observation only (decentralized): the preferred velocity points
    straight at the goal (:func:`preferred_velocity`, the goal is the origin of the decoded
    state), ORCA (:func:`orca_halfspaces`, :func:`closest_feasible`) shapes it with the
    observation's ``neighbours`` term (relative position and velocity of the nearest drones,
    padding flagged 0) and the drone's world velocity ``vel``; the inner controller (e.g.
    the cascaded PID) then gets the target ``p + v_ref / position_p``, whose position loop
    asks for exactly ``v_ref`` (the test of tests/test_fleet_avoidance.py). With
    ``avoid=False`` (or no ``neighbours`` term) it flies the straight line alone.

    Args:
        inner: a controller with ``act(state, target_position, target_yaw)`` and
            ``config.position_p`` (the PID), optionally ``reset(mask)`` and ``dt``.
        cfg: ORCA parameters.
        dt_s: the control period.
        avoid: shape the reference with ORCA.
        planar: avoid in the horizontal plane only (relative z ignored, the vertical part of
            the preferred velocity kept): drones stay level, out of each other's downwash.
    """

    uses_observation = True  # ControllerAgent passes the observation and its layout

    def __init__(
        self, inner, cfg: OrcaConfig, dt_s: float, avoid: bool = True, planar: bool = False
    ) -> None:
        self.inner, self.cfg, self.dt_s, self.avoid = inner, cfg, dt_s, avoid
        self.planar = planar
        self.position_p = np.asarray(inner.config.position_p, dtype=np.float64)
        self.dt = getattr(inner, "dt", dt_s)

    def reset(self, mask) -> None:
        """Clear the inner controller's integrators where ``mask``."""
        reset = getattr(self.inner, "reset", None)
        if reset is not None:
            reset(mask)

    def reference_velocity(self, position_m, observation, layout) -> np.ndarray:
        """``v_ref`` ``(M, 3)`` world NED of each drone (goal at the origin)."""
        cfg = self.cfg
        goal = np.zeros_like(position_m)
        v_pref = preferred_velocity(position_m, goal, cfg.max_speed_m_s)
        if not self.avoid or "neighbours" not in layout.slices:
            return v_pref
        obs = np.asarray(observation, dtype=np.float64)
        nb = obs[:, layout.slices["neighbours"]].reshape(len(obs), -1, 7)
        rel_pos, rel_vel = nb[..., :3], -nb[..., 3:6]  # p_j - p_i, v_i - v_j
        in_range = np.linalg.norm(rel_pos, axis=-1) <= cfg.sensing_range_m
        valid = (nb[..., 6] > 0.5) & in_range
        velocity = obs[:, layout.slices["vel"]]
        vertical = np.zeros_like(v_pref)
        if self.planar:  # ORCA in the horizontal plane; the vertical command passes through
            flat = np.array([1.0, 1.0, 0.0])
            rel_pos, rel_vel, velocity = rel_pos * flat, rel_vel * flat, velocity * flat
            vertical, v_pref = v_pref * (1.0 - flat), v_pref * flat
        point, normal = orca_halfspaces(rel_pos, rel_vel, velocity, valid, cfg, self.dt_s)
        v = closest_feasible(v_pref, point, normal, cfg.max_speed_m_s, cfg.iterations)
        return v + vertical

    def act(self, state, target_position, target_yaw, observation=None, layout=None):
        """Rotor commands ``(M, 4)`` of the inner controller on the shaped reference."""
        x = np.asarray(state, dtype=np.float64)
        target = np.broadcast_to(np.asarray(target_position, dtype=np.float64), (len(x), 3))
        v_ref = self.reference_velocity(x[:, 9:12] - target, observation, layout)
        return self.inner.act(x, x[:, 9:12] + v_ref / self.position_p, target_yaw)
