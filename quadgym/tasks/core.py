"""Pure task functions on struct-of-arrays states: sampling, observation, reward, termination.

All arrays here are ``(k, N)`` struct-of-arrays (``X`` is the ``(16, N)`` simulator state), so
every function is vectorized over environments. Nothing here keeps state; randomness comes in
as a ``numpy.random.Generator``.
"""

from __future__ import annotations

import numpy as np

from quadgym.dynamics import QuadrotorParams
from quadgym.dynamics import state as S
from quadgym.dynamics.model import rotation_terms, wrap_angle  # noqa: F401 (re-export)
from quadgym.tasks.config import InitConfig, RewardConfig, TaskConfig, TerminationConfig

# Termination reasons (index into REASONS); 0 = still flying.
FLYING, GROUND, FLIPPED, OUT_OF_BOUNDS, NONFINITE, COMPLETED = range(6)
REASONS = ("", "ground", "flipped", "out_of_bounds", "nonfinite", "completed")


def rotation_rows(phi, theta, psi) -> tuple:
    """Body-to-world rotation R = Rz(psi) Ry(theta) Rx(phi) (MODEL.md "Frames"), 9 rows."""
    return rotation_terms(np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta),
                          np.sin(psi), np.cos(psi))  # fmt: skip


def quaternion_from_euler(phi, theta, psi) -> tuple:
    """Unit quaternion ``(q0, q1, q2, q3)`` of Z-Y-X Euler angles, sign-canonical (q0 >= 0).

    Seed section 2.3.3: ``q = cos(a/2) + sin(a/2) e``; q and -q are the same rotation, so the
    sign is fixed to keep observations continuous.
    """
    c1, s1 = np.cos(0.5 * phi), np.sin(0.5 * phi)
    c2, s2 = np.cos(0.5 * theta), np.sin(0.5 * theta)
    c3, s3 = np.cos(0.5 * psi), np.sin(0.5 * psi)
    q0 = c1 * c2 * c3 + s1 * s2 * s3
    q1 = s1 * c2 * c3 - c1 * s2 * s3
    q2 = c1 * s2 * c3 + s1 * c2 * s3
    q3 = c1 * c2 * s3 - s1 * s2 * c3
    sign = np.where(q0 < 0, -1.0, 1.0)
    return q0 * sign, q1 * sign, q2 * sign, q3 * sign


def quaternion_to_rotation(q0, q1, q2, q3) -> tuple:
    """Rotation matrix rows of a unit quaternion (no trigonometry; seed section 2.3.3)."""
    return (
        1 - 2 * (q2 * q2 + q3 * q3), 2 * (q1 * q2 - q0 * q3), 2 * (q1 * q3 + q0 * q2),
        2 * (q1 * q2 + q0 * q3), 1 - 2 * (q1 * q1 + q3 * q3), 2 * (q2 * q3 - q0 * q1),
        2 * (q1 * q3 - q0 * q2), 2 * (q2 * q3 + q0 * q1), 1 - 2 * (q1 * q1 + q2 * q2),
    )  # fmt: skip


def world_velocity(X: np.ndarray, rot: tuple, params: QuadrotorParams, out=None) -> np.ndarray:
    """World-frame (NED) velocity ``(3, N)``: ``R [u v w]``, or the state itself (simplified)."""
    if params.model == "simplified":
        return X[S.BODY_VELOCITY]
    u, v, w = X[S.U], X[S.V], X[S.W]
    if out is None:
        out = np.empty((3, X.shape[1]))
    out[0] = rot[0] * u + rot[1] * v + rot[2] * w
    out[1] = rot[3] * u + rot[4] * v + rot[5] * w
    out[2] = rot[6] * u + rot[7] * v + rot[8] * w
    return out


def norm3(v) -> np.ndarray:
    """Euclidean norm over the first axis of a ``(3, N)`` array (cheap at small N)."""
    return np.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])


def sample_initial_state(
    rng: np.random.Generator, n: int, home: np.ndarray, init: InitConfig, params: QuadrotorParams
) -> np.ndarray:
    """``(16, n)`` uniform start around ``home`` (3, n); rotors at hover speed."""
    X = np.empty((S.STATE_DIM, n))
    u = rng.uniform(-1.0, 1.0, size=(12, n))
    X[S.POSITION] = home + init.position_m * u[0:3]
    X[S.PHI] = init.attitude_rad * u[3]
    X[S.THETA] = init.attitude_rad * u[4]
    X[S.PSI] = init.yaw_rad * u[5]
    X[S.BODY_VELOCITY] = init.velocity_m_s * u[6:9]
    X[S.BODY_RATES] = init.body_rate_rad_s * u[9:12]
    X[S.ROTORS] = params.omega_hover_rad_s
    return X


def sample_waypoints(rng: np.random.Generator, n: int, cfg: TaskConfig) -> np.ndarray:
    """Targets ``(K, 3, n)`` (NED, m): the hover point, the given waypoints, or random ones."""
    home = np.asarray(cfg.target_position_m, dtype=np.float64)
    if cfg.task == "hover":
        return np.broadcast_to(home[None, :, None], (1, 3, n)).copy()
    wp = cfg.waypoint
    if wp.waypoints:
        rel = np.asarray(wp.waypoints, dtype=np.float64)[:, :, None]
        return np.broadcast_to(home[None, :, None] + rel, (len(wp.waypoints), 3, n)).copy()
    box = np.asarray(wp.random_box_m, dtype=np.float64)[None, :, None]
    return home[None, :, None] + box * rng.uniform(-1.0, 1.0, size=(wp.num_random, 3, n))


def termination_code(
    X: np.ndarray, dist: np.ndarray, cos_tilt: np.ndarray, cfg: TerminationConfig
) -> np.ndarray | None:
    """Per-env crash reason (``FLYING`` = 0), or None when no env crashed (the common case).

    Non-finite states are reported by the caller (it sanitizes the state first).
    """
    far = dist > cfg.max_distance_m
    flipped = cos_tilt < np.cos(cfg.max_tilt_rad)
    ground = X[S.Z] > cfg.ground_z_m
    if not (far | flipped | ground).any():
        return None
    code = np.zeros(X.shape[1], dtype=np.int64)
    code[far] = OUT_OF_BOUNDS
    code[flipped] = FLIPPED
    code[ground] = GROUND
    return code


def reward(
    dist,
    speed,
    cos_tilt,
    yaw_err,
    rate_norm,
    action,
    prev_action,
    crashed,
    reached,
    w: RewardConfig,
) -> np.ndarray:
    """Per-step reward ``(N,)`` from the terms of :class:`RewardConfig` (all vectorized).

    ``action`` and ``prev_action`` are ``(4, N)``; ``crashed``/``reached`` are bool ``(N,)``
    or None (none this step).
    """
    tilt = np.arccos(np.minimum(np.maximum(cos_tilt, -1.0), 1.0))
    da = action - prev_action
    r = (
        w.alive
        - w.position * dist
        + w.precision * np.exp(dist * (-1.0 / w.precision_scale_m))
        - w.velocity * speed
        - w.attitude * tilt
        - w.yaw * np.abs(yaw_err)
        - w.body_rate * rate_norm
        - w.action * np.add.reduce(action * action, 0)
        - w.action_rate * np.add.reduce(da * da, 0)
    )
    if crashed is not None:
        r -= w.crash * crashed
    if reached is not None:
        r += w.waypoint * reached
    return r
