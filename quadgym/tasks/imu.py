"""IMU observation model (seed section 9): noisy gyro + accelerometer, complementary filter.

The accelerometer reads the gravity reaction in body axes, ``a = -(specific force)``: at rest
``a = R^T [0 0 g] = g [-s(theta), s(phi)c(theta), c(phi)c(theta)]``. Tilt from it follows
MODEL.md "Sensors": ``pitch = atan(-a_x / sqrt(a_y^2 + a_z^2))`` and the usual roll
``atan2(a_y, a_z)`` (the notes' ``atan(-a_y / ...)`` has the wrong sign for this frame). In
thrust-borne flight the accelerometer mostly sees thrust, so the filter leans on the gyro.
"""

from __future__ import annotations

import numpy as np

from quadgym.dynamics import state as S
from quadgym.dynamics.model import Coefficients, rotor_wrench


def accelerometer(X: np.ndarray, d: np.ndarray | None, c: Coefficients) -> np.ndarray:
    """Noise-free reading ``(3, N)``: minus the non-gravitational force per mass, body frame."""
    u, v, w = X[S.BODY_VELOCITY]
    f_t = rotor_wrench(*X[S.ROTORS], c)[0]
    fx, fy, fz = -c.k_t * u, -c.k_t * v, -c.k_t * w - f_t
    if d is not None:
        fx, fy, fz = fx + d[0], fy + d[1], fz + d[2]
    return -np.stack([fx, fy, fz]) * c.inv_m


def tilt_from_accelerometer(a: np.ndarray) -> tuple:
    """(roll, pitch) in rad from accelerometer readings ``(3, N)`` (MODEL.md "Sensors")."""
    ax, ay, az = a
    pitch = np.arctan(-ax / np.sqrt(ay * ay + az * az + 1e-12))
    roll = np.arctan2(ay, az)
    return roll, pitch


def euler_rates(euler: np.ndarray, gyro: np.ndarray) -> np.ndarray:
    """Euler-angle rates ``(3, N)`` from body rates (MODEL.md "Rigid body", first 3 lines)."""
    phi, theta = euler[0], euler[1]
    p, q, r = gyro
    sph, cph, cth = np.sin(phi), np.cos(phi), np.cos(theta)
    qs_rc = q * sph + r * cph
    return np.stack([p + qs_rc * np.tan(theta), q * cph - r * sph, qs_rc / cth])


def complementary_update(
    est: np.ndarray, gyro: np.ndarray, accel: np.ndarray, dt: float, alpha: float
) -> np.ndarray:
    """One filter step: integrate the gyro, pull roll/pitch toward the accelerometer tilt."""
    pred = est + dt * euler_rates(est, gyro)
    roll, pitch = tilt_from_accelerometer(accel)
    out = pred.copy()
    out[0] = alpha * pred[0] + (1.0 - alpha) * roll
    out[1] = alpha * pred[1] + (1.0 - alpha) * pitch
    return out
