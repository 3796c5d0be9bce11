"""Cascaded PID: position -> attitude -> body rate -> mixer.

docs/model.md "Frames", "Rotor forces".

The structure of PX4's multicopter controller (``mc_pos_control`` -> ``mc_att_control`` ->
``mc_rate_control``) and of gym-pybullet-drones' ``DSLPIDControl``; the code is our own.
All vectors are NED; ``R`` is body-to-world (docs/model.md "Frames").

The loops above the body-rate loop are the shared functions of
:mod:`quadgym.dynamics.attitude_control` (also run by the ``attitude`` and ``velocity`` action
modes).

1. Position PID (world frame): ``a_des = Kp e_p - Kd v + a_i``, ``e_p = p_ref - p``, the
   integral term ``a_i`` (m/s^2) integrating ``Ki e_p``. Gravity feedforward: the thrust
   vector is ``F = m (g e3 - a_des)``; ``F_z`` is kept above ``min_thrust_fraction * m g``
   and its horizontal part limited to ``F_z tan(max_tilt_rad)`` (vertical before horizontal).
2. Desired attitude: body z along ``F`` (thrust acts along -z body), heading from the target
   yaw; collective thrust ``T = F . (R e3)`` (the part of F along the current thrust axis).
3. Attitude P: rate setpoint ``w_sp = -K_att rotvec(R_des^T R)`` (body frame, exact to +-pi),
   clipped to ``max_rate_rad_s``.
4. Rate PID (body frame): angular acceleration ``Kp e_w + alpha_i - Kd dw/dt`` (derivative on
   the measured rate, no setpoint kick), times the design inertia = body torque.
5. Saturation-aware inverse mixer (the shared
   :func:`quadgym.dynamics.mixer.mix_prioritized`): roll/pitch first, then collective
   thrust, then yaw; rotor command ``sqrt(Omega^2) / k_m``.

Anti-windup: each integral stops integrating on a step where the quantity it feeds is
limited (thrust saturated, tilt limit active, roll/pitch or yaw torque scaled by the mixer)
in the direction the increment would push, and each integral term is clamped.
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass
from typing import Any

import numpy as np

from quadgym.config import ConfigError, check, is_number
from quadgym.controllers.config import FromConfig, load_controller_config, target_rows
from quadgym.dynamics.attitude_control import (
    attitude_error,
    collective_thrust,
    desired_rotation,
    freeze,
    rate_setpoint,
    thrust_vector,
    velocity_integral_step,
)
from quadgym.dynamics.mixer import allocate, mix_prioritized  # noqa: F401 (re-exported)
from quadgym.dynamics.model import rotation_terms
from quadgym.dynamics.params import QuadrotorParams
from quadgym.dynamics.state import STATE_DIM

_VECTOR_KEYS = (
    "position_p",
    "max_speed_m_s",
    "velocity_p",
    "velocity_i",
    "velocity_integral_limit_m_s2",
    "attitude_p",
    "max_rate_rad_s",
    "rate_p",
    "rate_i",
    "rate_d",
    "rate_integral_limit_rad_s2",
)


@dataclass(frozen=True)
class PIDConfig:
    """Gains of the cascade (YAML ``configs/controller/pid.yaml``; keys = fields).

    Vectors have 3 entries: ``[x, y, z]`` world for the position loop, ``[roll, pitch, yaw]``
    body for the attitude and rate loops. Units: ``position_p`` 1/s^2, ``position_i`` 1/s^3,
    ``position_d`` 1/s, ``attitude_p`` 1/s, ``rate_p`` 1/s, ``rate_i`` 1/s^2, ``rate_d`` -
    (angular acceleration per rate error); integral limits bound the integral *terms*.
    """

    position_p: tuple[float, ...] = (1.0, 1.0, 1.0)
    max_speed_m_s: tuple[float, ...] = (3.0, 3.0, 2.0)
    velocity_p: tuple[float, ...] = (2.0, 2.0, 2.5)
    velocity_i: tuple[float, ...] = (1.0, 1.0, 1.0)
    velocity_integral_limit_m_s2: tuple[float, ...] = (3.0, 3.0, 8.0)
    max_tilt_rad: float = 0.6
    min_thrust_fraction: float = 0.1
    attitude_p: tuple[float, ...] = (3.0, 3.0, 2.0)
    max_rate_rad_s: tuple[float, ...] = (3.0, 3.0, 1.5)
    rate_p: tuple[float, ...] = (10.0, 10.0, 6.0)
    rate_i: tuple[float, ...] = (2.0, 2.0, 1.0)
    rate_d: tuple[float, ...] = (1.78, 1.78, 0.0)
    rate_integral_limit_rad_s2: tuple[float, ...] = (5.0, 5.0, 2.0)
    anti_windup: bool = True

    def __post_init__(self) -> None:
        for key in _VECTOR_KEYS:
            values = getattr(self, key)
            if len(values) != 3:
                raise ConfigError(f"{key} needs 3 entries, got {len(values)}")
            if not all(math.isfinite(v) and v >= 0 for v in values):
                raise ConfigError(f"{key} entries must be finite and >= 0, got {values}")
        tilt, thrust = self.max_tilt_rad, self.min_thrust_fraction
        check(is_number(tilt) and 0 < tilt < math.pi / 2, "max_tilt_rad", "in (0, pi/2)", tilt)
        check(is_number(thrust) and 0 < thrust < 1, "min_thrust_fraction", "in (0, 1)", thrust)

    def replace(self, **changes: Any) -> PIDConfig:
        """``dataclasses.replace`` with validation."""
        return dataclasses.replace(self, **changes)


def load_pid_config(config_path: str | os.PathLike | None = None) -> PIDConfig:
    """Read a PID YAML (default the packaged ``controller/pid``); unknown keys are errors."""
    return load_controller_config(PIDConfig, "pid", config_path)


# --------------------------------------------------------------------------- helpers
def _kinematics(x: np.ndarray, simplified: bool):
    """Rotation ``R`` (N, 3, 3), body rates (N, 3) and world velocity (N, 3) of states x."""
    sin, cos = np.sin(x[:, 0:3]), np.cos(x[:, 0:3])
    terms = rotation_terms(sin[:, 0], cos[:, 0], sin[:, 1], cos[:, 1], sin[:, 2], cos[:, 2])
    rot = np.stack(terms, axis=1).reshape(-1, 3, 3)
    if not simplified:
        return rot, x[:, 3:6], np.einsum("nij,nj->ni", rot, x[:, 6:9])
    dphi, dtheta, dpsi = x[:, 3], x[:, 4], x[:, 5]  # Euler rates in the simplified model
    sph, cph, sth, cth = sin[:, 0], cos[:, 0], sin[:, 1], cos[:, 1]
    rates = np.stack(
        [dphi - sth * dpsi, cph * dtheta + sph * cth * dpsi, -sph * dtheta + cph * cth * dpsi],
        axis=1,
    )
    return rot, rates, x[:, 6:9]


class PIDController(FromConfig):
    """Cascaded PID for N vehicles (module docstring); integrators sized lazily to N.

    Args:
        params: design vehicle (mass for gravity feedforward, inertia, mixer, limits).
        dt: control period in s.
        config: gains.
    """

    config_class = PIDConfig
    config_name = "pid"

    def __init__(self, params: QuadrotorParams, dt: float, config: PIDConfig) -> None:
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be a finite number > 0 seconds, got {dt!r}")
        self.params = params
        self.dt = float(dt)
        self.config = config
        self._g = dict((k, np.asarray(getattr(config, k), dtype=np.float64)) for k in _VECTOR_KEYS)
        self._inertia = np.array([params.ixx_kg_m2, params.iyy_kg_m2, params.izz_kg_m2])
        self._simplified = params.model == "simplified"
        self._acc_i = self._rate_i = self._prev_rates = self._has_prev = None

    @property
    def integral(self) -> np.ndarray | None:
        """Copy of the integral terms (N, 6): position (m/s^2, world), rate (rad/s^2, body)."""
        if self._acc_i is None:
            return None
        return np.concatenate([self._acc_i, self._rate_i], axis=1)

    def reset(self, mask=None) -> None:
        """Zero integrators and the rate-derivative memory of the envs in ``mask`` (None = all)."""
        if self._acc_i is None:
            return
        sel = slice(None) if mask is None else np.asarray(mask, dtype=bool)
        for arr in (self._acc_i, self._rate_i, self._prev_rates):
            arr[sel] = 0.0
        self._has_prev[sel] = False

    def _ensure(self, n: int) -> None:
        if self._acc_i is None or self._acc_i.shape[0] != n:
            self._acc_i, self._rate_i, self._prev_rates = (np.zeros((n, 3)) for _ in range(3))
            self._has_prev = np.zeros(n, dtype=bool)

    def act(self, state, target_position=None, target_yaw=None) -> np.ndarray:
        """Rotor-speed commands (N, 4) rad/s for ``state`` (N, 16); advances the integrators.

        ``target_position`` (N, 3) or (3,) NED m (default origin), ``target_yaw`` (N,) or
        scalar rad (default 0).
        """
        x = np.asarray(state, dtype=np.float64)
        x = x[None] if x.ndim == 1 else x
        if x.ndim != 2 or x.shape[1] != STATE_DIM:
            raise ValueError(f"state must have shape (N, {STATE_DIM}), got {np.shape(state)}")
        n = x.shape[0]
        self._ensure(n)
        pos_ref, yaw_ref = target_rows(n, target_position, target_yaw)
        rot, rates, vel = _kinematics(x, self._simplified)
        e_pos = pos_ref - x[:, 9:12]
        force, tilt_limited, floor_limited, e_vel = self._thrust_vector(e_pos, vel)
        thrust_axis = force / np.linalg.norm(force, axis=1, keepdims=True)
        thrust = collective_thrust(force, rot)
        att_err = attitude_error(desired_rotation(thrust_axis, yaw_ref), rot)
        rate_sp = rate_setpoint(att_err, self._g["attitude_p"], self._g["max_rate_rad_s"])
        torque, e_rate = self._rate_loop(rate_sp, rates)
        omega_sq, thrust_sign, rp_scale, yaw_scale = mix_prioritized(
            np.concatenate([thrust[:, None], torque], axis=1), self.params
        )
        limits = (tilt_limited, floor_limited, thrust_sign, rp_scale, yaw_scale)
        self._integrate(e_vel, e_rate, torque, force, limits)
        cmd = np.sqrt(omega_sq) / self.params.motor_gain
        return np.clip(cmd, self.params.omega_cmd_min_rad_s, self.params.omega_cmd_max_rad_s)

    __call__ = act

    def _thrust_vector(self, e_pos: np.ndarray, vel: np.ndarray):
        """Thrust force ``F`` (N, 3) world after limits, tilt/floor-limited flags, e_vel."""
        vel_sp = np.clip(
            self._g["position_p"] * e_pos, -self._g["max_speed_m_s"], self._g["max_speed_m_s"]
        )
        e_vel = vel_sp - vel
        acc = self._g["velocity_p"] * e_vel + self._acc_i
        cfg = self.config
        force, tilt_limited, floor_limited = thrust_vector(
            acc, self.params, cfg.max_tilt_rad, cfg.min_thrust_fraction
        )
        return force, tilt_limited, floor_limited, e_vel

    def _rate_loop(self, rate_sp: np.ndarray, rates: np.ndarray):
        """Body torque (N, 3) from the rate PID and the rate error (N, 3)."""
        e_rate = rate_sp - rates
        d_rates = np.where(self._has_prev[:, None], (rates - self._prev_rates) / self.dt, 0.0)
        self._prev_rates = rates.copy()
        self._has_prev[:] = True
        alpha = self._g["rate_p"] * e_rate + self._rate_i - self._g["rate_d"] * d_rates
        return self._inertia * alpha, e_rate

    def _integrate(self, e_vel, e_rate, torque, force, limits) -> None:
        """Advance the integral terms with conditional integration and clamps.

        ``limits = (tilt_limited, floor_limited, thrust_sign, rp_scale, yaw_scale)``.
        """
        tilt_limited, floor_limited, thrust_sign, rp_scale, yaw_scale = limits
        self._acc_i = velocity_integral_step(
            self._acc_i,
            e_vel,
            self.dt,
            self._g["velocity_i"],
            self._g["velocity_integral_limit_m_s2"],
            force,
            (tilt_limited, floor_limited, thrust_sign),
            self.config.anti_windup,
        )
        inc_r = self.dt * self._g["rate_i"] * e_rate
        if self.config.anti_windup:
            limited = np.stack([rp_scale < 1.0, rp_scale < 1.0, yaw_scale < 1.0], axis=1)
            inc_r = freeze(inc_r, limited, torque)
        lim_r = self._g["rate_integral_limit_rad_s2"]
        self._rate_i = np.clip(self._rate_i + inc_r, -lim_r, lim_r)
