"""LQI: LQR with integral action on position and yaw (docs/model.md "Linear model at hover").

Design (:func:`design_lqi`) is apart from application (:class:`LQIController`). The plant is
the lag-aware 16-state hover model (:func:`~quadgym.dynamics.linearize.hover_lag_linear_model`:
rigid body + first-order rotors, input = rotor-speed command deviation in rad/s), discretized
with a zero-order hold at the control period ``dt`` and augmented with four integrator states
``xi = [int e_x, int e_y, int e_z, int e_psi]`` updated exactly as the controller does,
``xi[k+1] = xi[k] + dt * e[k]``. The gain of the augmented discrete plant comes from
``scipy.linalg.solve_discrete_are``:
``u = u_hover - K_x (x - x_ref) - K_i xi``, where ``u_hover = Omega_hover / k_m`` is the
gravity trim of the design vehicle. The position error is scaled to at most
``max_position_error_m`` (the design is linear about hover).

Saturation: ``u`` is split into collective, roll/pitch and yaw patterns and fitted into the
command range by :func:`~quadgym.dynamics.mixer.allocate` (roll/pitch kept, collective
shifted, yaw last), so attitude control survives a saturated collective. Anti-windup
(conditional integration plus a clamp): an integrator component does not integrate on a step
where its increment would push a rotor command further in the direction the allocation cut
it, and every component is clamped to ``+-integral_limit``. Errors are formed as in
:class:`~quadgym.controllers.lqr.LQRController` (heading frame, yaw wrapped); the horizontal
integrals are kept in the world frame and rotated into the heading frame when applied, so a
constant world-frame force is still cancelled after the vehicle turns.
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg

from quadgym.config import ConfigError, check_number
from quadgym.controllers.config import FromConfig, load_controller_config
from quadgym.controllers.lqr import LQRController, discretize_zoh, scaled_input_weights
from quadgym.dynamics.linearize import hover_lag_linear_model
from quadgym.dynamics.mixer import allocate
from quadgym.dynamics.params import QuadrotorParams
from quadgym.dynamics.state import INPUT_DIM, STATE_DIM

INTEGRAL_DIM = 4  # x, y, z (m s) and yaw (rad s)
# rows of the 16-state error that are integrated: x, y, z, psi
_INTEGRATED = (9, 10, 11, 2)


@dataclass(frozen=True)
class LQIConfig:
    """Weights and anti-windup settings (YAML ``configs/controller/lqi.yaml``; keys = fields).

    ``q_diag`` (16) weights the state deviation in docs/model.md order (rotor speeds last, in
    (rad/s)^2); ``q_integral_diag`` (4) the integrals of the x, y, z error (m s) and of the yaw
    error (rad s); ``r_diag`` (4) the rotor-speed command deviations (rad/s)^2.
    ``integral_limit`` (4) clamps each integral; ``max_position_error_m`` scales the position
    error to at most this norm (m) before it is fed back or integrated (the linear design
    holds near hover; far targets are approached at the speed the loop gives at that
    distance); ``anti_windup`` switches conditional integration off (only for demonstrating
    windup; the clamp still applies).
    """

    q_diag: tuple[float, ...] = ()
    q_integral_diag: tuple[float, ...] = ()
    r_diag: tuple[float, ...] = ()
    integral_limit: tuple[float, ...] = (2.0, 2.0, 2.0, 2.0)
    max_position_error_m: float = 2.0
    anti_windup: bool = True

    def __post_init__(self) -> None:
        for key, size, strict in (
            ("q_diag", STATE_DIM, False),
            ("q_integral_diag", INTEGRAL_DIM, False),
            ("r_diag", INPUT_DIM, True),
            ("integral_limit", INTEGRAL_DIM, True),
        ):
            values = getattr(self, key)
            if len(values) != size:
                raise ConfigError(f"{key} needs {size} entries, got {len(values)}")
            ok = all(math.isfinite(v) and (v > 0 if strict else v >= 0) for v in values)
            if not ok:
                allowed = "> 0" if strict else ">= 0"
                raise ConfigError(f"{key} entries must be finite and {allowed}, got {values}")
        check_number("max_position_error_m", self.max_position_error_m, gt=0)

    def replace(self, **changes: Any) -> LQIConfig:
        """``dataclasses.replace`` with validation."""
        return dataclasses.replace(self, **changes)


def load_lqi_config(config_path: str | os.PathLike | None = None) -> LQIConfig:
    """Read a LQI YAML (default the packaged ``controller/lqi``); unknown keys are errors."""
    return load_controller_config(LQIConfig, "lqi", config_path)


def augmented_plant(params: QuadrotorParams, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Discrete ``(A 20x20, B 20x4)``: ZOH lag-aware model plus ``xi += dt * [x y z psi]``."""
    a, b, _ = hover_lag_linear_model(params)
    ad, bd = discretize_zoh(a, b, dt)
    n = STATE_DIM + INTEGRAL_DIM
    a_aug = np.zeros((n, n))
    a_aug[:STATE_DIM, :STATE_DIM] = ad
    a_aug[STATE_DIM:, STATE_DIM:] = np.eye(INTEGRAL_DIM)
    for i, row in enumerate(_INTEGRATED):
        a_aug[STATE_DIM + i, row] = dt
    b_aug = np.zeros((n, INPUT_DIM))
    b_aug[:STATE_DIM] = bd
    return a_aug, b_aug


def design_lqi(params: QuadrotorParams, config: LQIConfig, dt: float) -> np.ndarray:
    """Gain ``K`` (4 x 20) = ``[K_x | K_i]`` of the augmented discrete plant at period ``dt``."""
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be a finite number > 0 seconds, got {dt!r}")
    if not params.rotor_lag:
        raise ValueError("LQI is designed on the lag-aware model: needs params.rotor_lag=True")
    a, b = augmented_plant(params, float(dt))
    q = np.diag(np.concatenate([config.q_diag, config.q_integral_diag]))
    r = np.diag(scaled_input_weights(params, "lag_aware", config.r_diag))
    try:
        p = scipy.linalg.solve_discrete_are(a, b, q, r)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise ValueError(f"LQI Riccati equation has no stabilizing solution: {exc}") from exc
    k = np.linalg.solve(r + b.T @ p @ b, b.T @ p @ a)
    if not np.isfinite(k).all() or np.abs(np.linalg.eigvals(a - b @ k)).max() >= 1.0:
        raise ValueError("LQI design is not stabilizing (check q_integral_diag)")
    return k


class LQIController(FromConfig):
    """Applies ``u = u_hover - K_x e - K_i xi`` to N vehicles and integrates ``xi``.

    Args:
        params: design vehicle (trim, linear model, command limits).
        dt: control period in s (the integrator step; the design uses the same).
        config: weights and anti-windup settings.
    """

    config_class = LQIConfig
    config_name = "lqi"

    def __init__(self, params: QuadrotorParams, dt: float, config: LQIConfig) -> None:
        gain = design_lqi(params, config, dt)
        self.params = params
        self.dt = float(dt)
        self.config = config
        self.gain = gain
        self.gain.setflags(write=False)
        self._k_int = gain[:, STATE_DIM:]
        self._error = LQRController(params, gain[:, :STATE_DIM], "lag_aware").error
        self._u_hover = params.omega_hover_cmd_rad_s
        self._lo, self._hi = params.omega_cmd_min_rad_s, params.omega_cmd_max_rad_s
        self._limit = np.asarray(config.integral_limit, dtype=np.float64)
        # per-rotor pattern of a pure yaw command: the spins (docs/model.md "Rotor layouts")
        self._yaw_pattern = np.asarray(params.rotor_spin, dtype=np.float64)
        self._xi: np.ndarray | None = None  # (N, 4), x and y in the world frame

    @property
    def integral(self) -> np.ndarray | None:
        """Copy of the integrator state (N, 4): world x, y, z (m s), yaw (rad s); or None."""
        return None if self._xi is None else self._xi.copy()

    def reset(self, mask=None) -> None:
        """Zero the integrators of the envs selected by ``mask`` (bool (N,); None = all)."""
        if self._xi is None:
            return
        if mask is None:
            self._xi[:] = 0.0
        else:
            self._xi[np.asarray(mask, dtype=bool)] = 0.0

    def act(self, state, target_position=None, target_yaw=None, trim=None) -> np.ndarray:
        """Rotor-speed commands (N, 4) rad/s for ``state`` (N, 16); advances the integrators.

        ``target_position`` (N, 3) or (3,) NED m (default origin), ``target_yaw`` (N,) or
        scalar rad (default 0); ``trim`` (N, 4) rad/s replaces ``u_hover`` (feedforward,
        :mod:`quadgym.controllers.feedforward`).
        """
        err = self._error(state, target_position, target_yaw)
        dist = np.linalg.norm(err[:, 9:12], axis=1, keepdims=True)
        err[:, 9:12] *= np.minimum(1.0, self.config.max_position_error_m / np.maximum(dist, 1e-12))
        n = err.shape[0]
        if self._xi is None or self._xi.shape[0] != n:
            self._xi = np.zeros((n, INTEGRAL_DIM))
        psi = np.asarray(state, dtype=np.float64).reshape(n, STATE_DIM)[:, 2]
        c, s = np.cos(psi), np.sin(psi)
        xi_h = self._xi.copy()  # world -> heading frame: Rz(psi)^T
        xi_h[:, 0] = c * self._xi[:, 0] + s * self._xi[:, 1]
        xi_h[:, 1] = -s * self._xi[:, 0] + c * self._xi[:, 1]
        u_trim = self._u_hover if trim is None else trim
        u_raw = u_trim - err @ self.gain[:, :STATE_DIM].T - xi_h @ self._k_int.T
        u = self._desaturate(u_raw)
        inc = self.dt * err[:, list(_INTEGRATED)]
        if self.config.anti_windup:
            inc = self._conditional(inc, u_raw - u)
        # heading -> world: Rz(psi)
        inc_w = inc.copy()
        inc_w[:, 0] = c * inc[:, 0] - s * inc[:, 1]
        inc_w[:, 1] = s * inc[:, 0] + c * inc[:, 1]
        self._xi = np.clip(self._xi + inc_w, -self._limit, self._limit)
        return u

    __call__ = act

    def _desaturate(self, u_raw: np.ndarray) -> np.ndarray:
        """Commands within limits, keeping roll/pitch before collective before yaw."""
        collective = u_raw.mean(axis=1)
        dev = u_raw - collective[:, None]
        yaw = (dev @ self._yaw_pattern)[:, None] * self._yaw_pattern / 4.0
        u, _, _, _ = allocate(collective, dev - yaw, yaw, self._lo, self._hi)
        return u

    def _conditional(self, inc: np.ndarray, cut: np.ndarray) -> np.ndarray:
        """Zero increments that push a rotor where its command was cut (conditional integration).

        ``cut = u_raw - u`` per rotor: positive where the allocation lowered the command.
        """
        du = -inc[:, None, :] * self._k_int[None]  # (N, rotor, integral) change of u
        tol = 1e-9 * self._hi
        deepens = ((cut > tol)[:, :, None] & (du > 0)) | ((cut < -tol)[:, :, None] & (du < 0))
        return np.where(deepens.any(axis=1), 0.0, inc)
