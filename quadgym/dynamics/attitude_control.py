"""The loops above the body-rate loop: velocity -> thrust vector -> attitude -> body rates.

Pure functions over ``(N, k)`` arrays (N vehicles), shared by the cascaded PID baseline
(:mod:`quadgym.controllers.pid`) and the ``attitude`` / ``velocity`` action modes
(:mod:`quadgym.tasks.actions`), which run them with the body-rate loop of
:mod:`quadgym.dynamics.rate_control` at the physics rate. The structure is PX4's
``mc_pos_control`` (velocity PI, thrust vector with tilt limit) and ``mc_att_control``
(attitude P on the rotation error). All vectors are NED; ``R`` is body-to-world (docs/model.md
"Frames"); thrust acts along ``-z`` body, so the body z axis points along the thrust vector
``F = m (g e3 - a_des)`` of a desired acceleration ``a_des``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from quadgym.config import check, is_number
from quadgym.dynamics.model import rotation_terms
from quadgym.dynamics.params import QuadrotorParams


def _check_vector(section: str, key: str, value, size: int) -> None:
    ok = len(value) == size and all(is_number(v) and v >= 0 for v in value)
    check(ok, f"{section}.{key}", f"{size} finite numbers >= 0", value)


def _check_fraction(section: str, key: str, value, hi: float) -> None:
    check(is_number(value) and 0 < value < hi, f"{section}.{key}", f"in (0, {hi:.4g})", value)


@dataclass(frozen=True)
class AttitudeControlGains:
    """The ``attitude`` action mode: action scales and the attitude P loop (YAML keys).

    ``a1, a2`` ask for roll and pitch angles ``a * max_tilt_rad``, ``a3`` for the yaw rate
    ``a3 * max_yaw_rate_rad_s``. ``attitude_p_1_s`` (roll, pitch) is the body-rate set point
    per rad of attitude error; it must stay below the rate loop's bandwidth (its ``kp_1_s``).
    """

    attitude_p_1_s: tuple[float, float] = (2.0, 2.0)
    max_tilt_rad: float = 0.5
    max_yaw_rate_rad_s: float = 1.5

    def __post_init__(self) -> None:
        _check_vector("attitude_control", "attitude_p_1_s", self.attitude_p_1_s, 2)
        _check_fraction("attitude_control", "max_tilt_rad", self.max_tilt_rad, math.pi / 2)
        _check_vector("attitude_control", "max_yaw_rate_rad_s", (self.max_yaw_rate_rad_s,), 1)


@dataclass(frozen=True)
class VelocityControlGains:
    """The ``velocity`` action mode: set-point scales, the velocity PI and its limits.

    ``a0..a2`` ask for the world (NED) velocity ``a * max_speed_m_s``, ``a3`` for the yaw rate
    ``a3 * max_yaw_rate_rad_s``. The velocity PI gives the desired acceleration (``velocity_p``
    1/s, ``velocity_i`` 1/s^2, integral term clamped to ``velocity_integral_limit_m_s2``);
    :func:`thrust_vector` limits it (``max_tilt_rad``, ``min_thrust_fraction``).
    """

    max_speed_m_s: tuple[float, float, float] = (2.0, 2.0, 1.5)
    max_yaw_rate_rad_s: float = 1.5
    velocity_p_1_s: tuple[float, float, float] = (1.5, 1.5, 2.0)
    velocity_i_1_s2: tuple[float, float, float] = (0.3, 0.3, 1.0)
    velocity_integral_limit_m_s2: tuple[float, float, float] = (3.0, 3.0, 8.0)
    attitude_p_1_s: tuple[float, float] = (2.0, 2.0)
    max_tilt_rad: float = 0.5
    min_thrust_fraction: float = 0.1

    def __post_init__(self) -> None:
        for key in (
            "max_speed_m_s",
            "velocity_p_1_s",
            "velocity_i_1_s2",
            "velocity_integral_limit_m_s2",
        ):
            _check_vector("velocity_control", key, getattr(self, key), 3)
        _check_vector("velocity_control", "attitude_p_1_s", self.attitude_p_1_s, 2)
        _check_vector("velocity_control", "max_yaw_rate_rad_s", (self.max_yaw_rate_rad_s,), 1)
        _check_fraction("velocity_control", "max_tilt_rad", self.max_tilt_rad, math.pi / 2)
        _check_fraction("velocity_control", "min_thrust_fraction", self.min_thrust_fraction, 1)


def rotation_matrices(euler: np.ndarray) -> np.ndarray:
    """``R`` (N, 3, 3) of Z-Y-X Euler angles ``euler`` (N, 3) (docs/model.md "Frames")."""
    s, c = np.sin(euler), np.cos(euler)
    terms = rotation_terms(s[:, 0], c[:, 0], s[:, 1], c[:, 1], s[:, 2], c[:, 2])
    return np.stack(terms, axis=1).reshape(-1, 3, 3)


def desired_rotation(z_body: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """``R_des`` (N, 3, 3) with third column ``z_body`` (unit, down) and heading ``yaw``."""
    x_c = np.stack([np.cos(yaw), np.sin(yaw), np.zeros_like(yaw)], axis=1)
    y_b = np.cross(z_body, x_c)
    y_b /= np.linalg.norm(y_b, axis=1, keepdims=True)
    x_b = np.cross(y_b, z_body)
    return np.stack([x_b, y_b, z_body], axis=2)


def attitude_error(r_des: np.ndarray, rot: np.ndarray) -> np.ndarray:
    """Rotation vector (N, 3) of ``R_des^T R``: body frame, exact up to +-pi."""
    from scipy.spatial.transform import Rotation  # here: ``import quadgym`` stays light

    return Rotation.from_matrix(np.einsum("nji,njk->nik", r_des, rot)).as_rotvec()


def rate_setpoint(att_err: np.ndarray, attitude_p, max_rate) -> np.ndarray:
    """Attitude P: ``w_sp = -K_att att_err`` (N, 3) rad/s, clipped to ``+-max_rate``."""
    max_rate = np.asarray(max_rate, dtype=np.float64)
    return np.clip(-np.asarray(attitude_p) * att_err, -max_rate, max_rate)


def yaw_rate_feedforward(rot: np.ndarray, yaw_rate: np.ndarray) -> np.ndarray:
    """Body rates (N, 3) of a pure heading rotation at ``yaw_rate`` (N,): ``R^T e3 psi_dot``."""
    return rot[:, 2, :] * yaw_rate[:, None]


def thrust_vector(
    acc_des: np.ndarray, params: QuadrotorParams, max_tilt_rad: float, min_thrust_fraction: float
):
    """Thrust force ``F = m (g e3 - a_des)`` (N, 3) world, limited, and the limit flags.

    ``F_z`` is kept at least ``min_thrust_fraction m g`` and the horizontal part is cut to
    ``F_z tan(max_tilt_rad)`` (vertical before horizontal, as PX4).

    Returns:
        ``(force (N, 3), tilt_limited (N,), floor_limited (N,))``.
    """
    g, m = params.gravity_m_s2, params.mass_kg
    force = m * (np.array([0.0, 0.0, g]) - acc_des)
    floor = min_thrust_fraction * m * g
    floor_limited = force[:, 2] < floor
    force[:, 2] = np.maximum(force[:, 2], floor)
    horizontal = np.linalg.norm(force[:, :2], axis=1)
    cap = force[:, 2] * math.tan(max_tilt_rad)
    tilt_limited = horizontal > cap
    force[:, :2] *= np.where(tilt_limited, cap / np.maximum(horizontal, 1e-12), 1.0)[:, None]
    return force, tilt_limited, floor_limited


def collective_thrust(force: np.ndarray, rot: np.ndarray) -> np.ndarray:
    """Collective thrust (N,) N: the part of ``force`` along the current thrust axis ``R e3``."""
    return np.maximum(np.einsum("ni,ni->n", force, rot[:, :, 2]), 0.0)


def freeze(inc: np.ndarray, limited: np.ndarray, push: np.ndarray) -> np.ndarray:
    """Zero increments of limited components whose sign matches the saturated ``push``."""
    return np.where(limited & (np.sign(inc) == np.sign(push)) & (push != 0), 0.0, inc)


def velocity_integral_step(
    acc_i, e_vel, dt: float, velocity_i, limit, force, flags, anti_windup: bool = True
) -> np.ndarray:
    """Next integral term ``a_i`` (N, 3) m/s^2 of the velocity PI, with anti-windup.

    ``a_i += dt K_i e_v``, except (``anti_windup``) where the increment would push a limited
    quantity further: the vertical part while the thrust is saturated (``thrust_sign`` +1:
    short of thrust, -1: above it) or at its floor, the horizontal part while the tilt limit
    cuts ``F``; then clamped to ``+-limit``.

    Args:
        flags: ``(tilt_limited (N,), floor_limited (N,), thrust_sign (N,))``.
    """
    tilt_limited, floor_limited, thrust_sign = flags
    inc = dt * np.asarray(velocity_i) * e_vel
    if anti_windup:
        # a_z more negative asks for more thrust: frozen when short of it (+1), and a_z more
        # positive asks for less: frozen at the floor
        z_push = np.where(floor_limited, 1.0, -thrust_sign)
        inc[:, 2:] = freeze(inc[:, 2:], (z_push != 0)[:, None], z_push[:, None])
        inc[:, :2] = freeze(inc[:, :2], tilt_limited[:, None], -force[:, :2])
    limit = np.asarray(limit, dtype=np.float64)
    return np.clip(acc_i + inc, -limit, limit)
