"""Wind through the disturbance input d (docs/model.md "Rigid body": d = body force + torque).

The air velocity (world frame) is a per-episode mean in a random horizontal direction plus
gusts, Ornstein-Uhlenbeck (``model: ou``) or Dryden turbulence (``model: dryden``,
:mod:`quadgym.disturbances.dryden`, MIL-F-8785C low-altitude form at ``altitude_m``, with
optional angular gusts acting as a torque); it acts as a linear drag force ``k (v_wind - v)``.
The functions work on components (floats for one vehicle, ``(N,)`` rows for N; see
:mod:`quadgym.dynamics.ops`); random draws are ``(3, n)`` arrays from the generator passed in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from quadgym.config import ConfigError
from quadgym.disturbances import dryden
from quadgym.dynamics.frames import body_components

_MAX_ALTITUDE_M = dryden.MAX_ALTITUDE_FT * dryden.FT_M


@dataclass(frozen=True)
class WindConfig:
    """Wind as an air velocity (world frame) acting through a linear drag force.

    Mean speed in a random horizontal direction per episode plus Ornstein-Uhlenbeck gusts;
    the force ``force_per_speed * (v_wind - v)`` enters the model's disturbance input d.
    """

    enabled: bool = False
    mean_speed_m_s: float = 3.0
    gust_std_m_s: float = 1.0
    gust_tau_s: float = 1.0
    force_per_speed_N_s_m: float = 0.3
    # Dryden: gust intensities and scales follow mean_speed_m_s and altitude_m (gust_std_m_s
    # and gust_tau_s are the OU model's); moment_per_rate_Nm_s_rad > 0 adds the angular
    # gusts p_g, q_g, r_g as a body torque moment_per_rate * rate.
    model: Literal["ou", "dryden"] = "ou"
    altitude_m: float = 2.0
    moment_per_rate_Nm_s_rad: float = 0.0

    def __post_init__(self) -> None:
        if self.model not in ("ou", "dryden"):
            raise ConfigError(f"wind.model must be ou or dryden, got {self.model!r}")
        if not (math.isfinite(self.altitude_m) and 0 < self.altitude_m <= _MAX_ALTITUDE_M):
            raise ConfigError(
                f"wind.altitude_m must be in (0, {_MAX_ALTITUDE_M:.1f}] m (the "
                f"low-altitude Dryden form), got {self.altitude_m!r}"
            )
        for key in (
            "mean_speed_m_s",
            "gust_std_m_s",
            "force_per_speed_N_s_m",
            "moment_per_rate_Nm_s_rad",
        ):
            value = getattr(self, key)
            if not (math.isfinite(value) and value >= 0):
                raise ConfigError(f"wind.{key} must be a finite number >= 0, got {value!r}")
        if not (math.isfinite(self.gust_tau_s) and self.gust_tau_s > 0):
            raise ConfigError(
                f"wind.gust_tau_s must be a finite number > 0, got {self.gust_tau_s!r}"
            )


def sample_mean_wind(
    rng: np.random.Generator, n: int, cfg: WindConfig, spread_m_s: float = 0.0
) -> np.ndarray:
    """Mean air velocity ``(3, n)``: ``mean_speed`` in a uniformly random horizontal direction;
    with ``spread_m_s`` > 0 the speed is ``max(0, mean_speed + spread U(-1, 1))`` per env."""
    heading = rng.uniform(-np.pi, np.pi, size=n)
    speed = cfg.mean_speed_m_s
    if spread_m_s > 0:
        speed = np.maximum(0.0, speed + spread_m_s * rng.uniform(-1.0, 1.0, size=n))
    return np.stack([np.cos(heading), np.sin(heading), np.zeros(n)]) * speed


def sample_gust(rng: np.random.Generator, n: int, cfg: WindConfig) -> np.ndarray:
    """Stationary start of the gust process ``(3, n)``."""
    return cfg.gust_std_m_s * rng.standard_normal((3, n))


def gust_coefficients(dt: float, cfg: WindConfig) -> tuple[float, float]:
    """``(a, b)`` of the exact OU update ``gust' = a gust + b noise`` over ``dt`` (keeps std
    ``gust_std`` and correlation time ``gust_tau``)."""
    a = np.exp(-dt / cfg.gust_tau_s)
    return a, cfg.gust_std_m_s * np.sqrt(1.0 - a * a)


def advance_gust(gust, noise, a: float, b: float) -> list:
    """One OU step per component: ``a gust + b noise`` (``noise`` standard normal)."""
    return [a * g + b * z for g, z in zip(gust, noise)]


def wind_disturbance(air_velocity, velocity_world, rot, force_per_speed: float) -> list:
    """Disturbance d (6 components): the drag force ``k (v_air - v)`` rotated to the body frame."""
    fx, fy, fz = (force_per_speed * (a - v) for a, v in zip(air_velocity, velocity_world))
    zero = fx - fx  # +0.0 (a float or a row of zeros)
    return [
        *body_components(rot, (fx, fy, fz)),  # R^T f
        zero,
        zero,
        zero,
    ]


def dryden_params(cfg: WindConfig) -> dryden.DrydenParams | None:
    """The Dryden parameters of a ``model: dryden`` wind (None for OU gusts or no wind)."""
    if not cfg.enabled or cfg.model != "dryden":
        return None
    return dryden.DrydenParams.from_wind(
        cfg.mean_speed_m_s, cfg.altitude_m, with_rates=cfg.moment_per_rate_Nm_s_rad > 0
    )


def _heading(air_mean) -> np.ndarray:
    return np.arctan2(air_mean[1], air_mean[0])


def sample_turbulence(rng: np.random.Generator, air_mean: np.ndarray, params) -> tuple:
    """Stationary Dryden filter state ``(S, n)`` and its gust ``(3, n)`` world m/s."""
    state = dryden.initial(rng, air_mean.shape[1], params)
    return state, dryden.gust_velocity(state, params, _heading(air_mean))


def advance_turbulence(state, air_mean, rng: np.random.Generator, dt: float, params) -> tuple:
    """One Dryden step over components: ``(state, gust (3), rates (3) or None)``, world
    frame, as rows (``(S, N)`` arrays) or Python lists for one vehicle (N = 1 path)."""
    scalar = not isinstance(state, np.ndarray)
    x = np.asarray(state, dtype=np.float64)
    am = np.asarray(air_mean, dtype=np.float64)
    if scalar:
        x, am = x[:, None], am[:, None]
    heading = _heading(am)
    x, gust = dryden.step(x, rng, dt, params, heading)
    rates = dryden.gust_rates(x, params, heading) if params.with_rates else None
    if scalar:
        return (
            x[:, 0].tolist(),
            gust[:, 0].tolist(),
            None if rates is None else rates[:, 0].tolist(),
        )
    return x, gust, rates


def add_wind_moment(d: list, rates_world, rot, moment_per_rate: float) -> list:
    """d with the torque ``k R^T rates`` of angular gusts (rates world frame, rad/s) added."""
    tx, ty, tz = (moment_per_rate * w for w in rates_world)
    return [
        *d[:3],
        d[3] + rot[0] * tx + rot[3] * ty + rot[6] * tz,
        d[4] + rot[1] * tx + rot[4] * ty + rot[7] * tz,
        d[5] + rot[2] * tx + rot[5] * ty + rot[8] * tz,
    ]
