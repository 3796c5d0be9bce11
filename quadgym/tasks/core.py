"""Kinematic and array helpers shared by the tasks and layers.

Task code works on ``(N,)`` rows and ``(k, N)`` blocks of a struct-of-arrays, the env axis last
(``x[S.EULER]`` is the ``(3, N)`` block of the Euler angles; one NumPy call serves a block).
Nothing here keeps state.
"""

from __future__ import annotations

import numpy as np

from quadgym.dynamics import QuadrotorParams
from quadgym.dynamics import state as S

# R and the world velocity live with the physics (dynamics/frames.py, with its N = 1 path);
# the task code imports them from here.
from quadgym.dynamics.frames import rotation_rows as rotation_rows
from quadgym.dynamics.frames import velocity_world as velocity_world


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
    sign = (q0 < 0) * -2.0 + 1.0  # -1 where q0 < 0, else 1 (float or row)
    return q0 * sign, q1 * sign, q2 * sign, q3 * sign


def quaternion_to_rotation(q0, q1, q2, q3) -> tuple:
    """Rotation matrix rows of a unit quaternion (no trigonometry; seed section 2.3.3)."""
    return (
        1 - 2 * (q2 * q2 + q3 * q3),
        2 * (q1 * q2 - q0 * q3),
        2 * (q1 * q3 + q0 * q2),
        2 * (q1 * q2 + q0 * q3),
        1 - 2 * (q1 * q1 + q3 * q3),
        2 * (q2 * q3 - q0 * q1),
        2 * (q1 * q3 - q0 * q2),
        2 * (q2 * q3 + q0 * q1),
        1 - 2 * (q1 * q1 + q2 * q2),
    )


def norm3(v):
    """Euclidean norm of 3 components (rows of a block, or a list of them)."""
    return np.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])


def push(queue: np.ndarray, item) -> np.ndarray:
    """``(L, k, N)`` queue with ``item`` (k rows) in front, the oldest entry dropped."""
    return np.concatenate((np.asarray(item)[None], queue[:-1]), axis=0)


def pick(queue: np.ndarray, delay: np.ndarray) -> np.ndarray:
    """Entry ``delay[i]`` of the queue for each env ``i``: ``(k, N)``."""
    return queue[delay, :, np.arange(queue.shape[2])].T


def current_target(targets: np.ndarray, index: np.ndarray, k: int) -> np.ndarray:
    """Current target rows ``(3, N)`` of ``targets`` ``(K, 3, N)`` (index clipped to K - 1)."""
    if k == 1:
        return targets[0]
    i = np.minimum(index, k - 1)
    return targets[i, :, np.arange(targets.shape[2])].T


def physics_step(dynamics, x: np.ndarray, cmd, d, coeffs) -> tuple[np.ndarray, np.ndarray | None]:
    """One physics step; a non-finite env is zeroed and flagged ``(N,)`` bool (None when every
    env stayed finite): reported by the task as ``nonfinite``, never warned or observed."""
    x, finite = dynamics.step_finite(x, cmd, d, coeffs)
    if finite:
        return x, None
    nonfinite = ~np.isfinite(x).all(axis=0)
    x[:, nonfinite] = np.nan_to_num(x[:, nonfinite], nan=0.0, posinf=0.0, neginf=0.0)
    return x, nonfinite


def fly_substeps(task, s, a, disturbance=None):
    """A control step's physics substeps one by one, recording the positions they pass.

    ``task`` (a fleet or a race: tasks whose contacts are swept over each substep) gives its
    ``action_latency``, action mode (``actions``, ``inner_loop``: its rate loop runs every
    substep), ``substeps`` and one-substep ``substep_dynamics``; ``disturbance(x)`` (default:
    the step's ``s.disturbance``) the body disturbance at each substep's state. Returns
    ``(x, nonfinite, rate-loop integral, action queue, positions (substeps + 1, 3, N) m)``.
    """
    applied, queue = a, s.action_queue
    if task.action_latency is not None:
        applied, queue = task.action_latency.apply(s, a)
    x, integral, nonfinite = s.x, s.rate_integral, None
    cmd = None if task.inner_loop else task.actions.command(applied)
    path = np.empty((task.substeps + 1, 3, x.shape[1]))
    path[0] = x[S.POSITION]
    for i in range(task.substeps):
        d = s.disturbance if disturbance is None else disturbance(x)
        if task.inner_loop:
            cmd, integral = task.actions.substep_command(applied, x, integral)
        x, bad = physics_step(task.substep_dynamics, x, cmd, d, s.coeffs)
        if bad is not None:
            nonfinite = bad if nonfinite is None else nonfinite | bad
        path[i + 1] = x[S.POSITION]
    return x, nonfinite, integral, queue, path


def sample_start(rng, n: int, home: np.ndarray, init, params: QuadrotorParams) -> np.ndarray:
    """``(16, n)`` uniform start around ``home`` (3, 1); rotors at hover speed."""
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
