"""Wind through the disturbance input d (MODEL.md "Rigid body": d = body force + torque).

The air velocity (world frame) is a per-episode mean in a random horizontal direction plus
Ornstein-Uhlenbeck gusts; it acts as a linear drag force ``k (v_wind - v)``.
"""

from __future__ import annotations

import numpy as np

from quadgym.tasks.config import WindConfig


def sample_mean_wind(rng: np.random.Generator, n: int, cfg: WindConfig) -> np.ndarray:
    """Mean air velocity ``(3, n)``: ``mean_speed`` in a uniformly random horizontal direction."""
    heading = rng.uniform(-np.pi, np.pi, size=n)
    return np.stack([np.cos(heading), np.sin(heading), np.zeros(n)]) * cfg.mean_speed_m_s


def sample_gust(rng: np.random.Generator, n: int, cfg: WindConfig) -> np.ndarray:
    """Stationary start of the gust process ``(3, n)``."""
    return cfg.gust_std_m_s * rng.standard_normal((3, n))


def advance_gust(gust: np.ndarray, rng: np.random.Generator, dt: float, cfg: WindConfig):
    """Exact OU update over ``dt``: keeps std ``gust_std`` and correlation time ``gust_tau``."""
    a = np.exp(-dt / cfg.gust_tau_s)
    return a * gust + cfg.gust_std_m_s * np.sqrt(1.0 - a * a) * rng.standard_normal(gust.shape)


def wind_disturbance(air_velocity, velocity_world, rot: tuple, cfg: WindConfig) -> np.ndarray:
    """Disturbance d ``(6, N)``: the drag force ``k (v_air - v)`` rotated into the body frame."""
    fx, fy, fz = cfg.force_per_speed_N_s_m * (air_velocity - velocity_world)
    d = np.zeros((6, fx.shape[0]))
    d[0] = rot[0] * fx + rot[3] * fy + rot[6] * fz  # R^T f
    d[1] = rot[1] * fx + rot[4] * fy + rot[7] * fz
    d[2] = rot[2] * fx + rot[5] * fy + rot[8] * fz
    return d
