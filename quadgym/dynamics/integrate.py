"""Fixed-step integration of N quadrotors at once (RK4 default, explicit Euler).

Public arrays are ``(N, 16)``; internally the state is a ``(16, N)`` struct-of-arrays so each
component is a contiguous row. With N = 1 the same right-hand side runs on Python floats,
which avoids NumPy's per-call overhead (one RK4 step then costs tens of microseconds).
"""

from __future__ import annotations

import itertools
import math
from typing import Literal

import numpy as np

from quadgym.dynamics.model import RHS, ZERO_DISTURBANCE, Coefficients
from quadgym.dynamics.ops import ARRAY_OPS, SCALAR_OPS
from quadgym.dynamics.params import QuadrotorParams
from quadgym.dynamics.state import DISTURBANCE_DIM, INPUT_DIM, ROTORS, STATE_DIM

Integrator = Literal["rk4", "euler"]
INTEGRATORS = ("rk4", "euler")


def _rk4(f, x, h, ops):
    """One classical Runge-Kutta step of ``x' = f(x)``, generic over the vector ``ops``."""
    axpy, _, combine = ops
    k1 = f(x)
    k2 = f(axpy(x, 0.5 * h, k1))
    k3 = f(axpy(x, 0.5 * h, k2))
    k4 = f(axpy(x, h, k3))
    return combine(x, h / 6.0, k1, k2, k3, k4)


def _euler(f, x, h, ops):
    """One explicit Euler step."""
    return ops[1](x, h, f(x))


_METHODS = {"rk4": _rk4, "euler": _euler}


def _combine_inplace(x, a, k1, k2, k3, k4):
    """``x + a (k1 + 2 (k2 + k3) + k4)`` into a new array, using k2 as scratch."""
    k2 += k3
    k2 *= 2.0
    k2 += k1
    k2 += k4
    k2 *= a
    return x + k2


def _axpy_new(x, a, k):
    return x + a * k


def _axpy_list(x, a, k):
    return [xi + a * ki for xi, ki in zip(x, k)]


def _combine_list(x, a, k1, k2, k3, k4):
    return [xi + a * (a1 + 2.0 * (a2 + a3) + a4) for xi, a1, a2, a3, a4 in zip(x, k1, k2, k3, k4)]


_LIST_OPS = (_axpy_list, _axpy_list, _combine_list)


def _check_array(name: str, value, shape: tuple) -> np.ndarray:
    """Return ``value`` as float64 of ``shape`` (N may be any) or raise ValueError naming it."""
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == len(shape) - 1:
        arr = arr[None]
    if arr.ndim != len(shape) or any(s is not None and s != d for s, d in zip(shape, arr.shape)):
        want = "(N, " + ", ".join(str(s) for s in shape[1:]) + ")"
        raise ValueError(f"{name} must have shape {want}, got {np.shape(value)}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} contains NaN or inf")
    return arr


def _check_inputs(state, omega_cmd, disturbance):
    """Validate ``(N, 16)`` state, ``(N, 4)`` commands and optional ``(N, 6)`` disturbance."""
    x = _check_array("state", state, (None, STATE_DIM))
    cmd = _check_array("omega_cmd", omega_cmd, (None, INPUT_DIM))
    n = x.shape[0]
    if cmd.shape[0] != n:
        raise ValueError(f"omega_cmd has {cmd.shape[0]} rows but state has {n}")
    d = None
    if disturbance is not None:
        d = _check_array("disturbance", disturbance, (None, DISTURBANCE_DIM))
        if d.shape[0] != n:
            raise ValueError(f"disturbance has {d.shape[0]} rows but state has {n}")
    return x, cmd, d


class QuadrotorDynamics:
    """Integrates the model of ``params`` with a fixed step for N vehicles at once.

    Args:
        params: vehicle parameters (``model`` picks the full or simplified equations).
        dt: time advanced by one :meth:`step` call, seconds.
        substeps: integrator steps per call (each of ``dt / substeps``).
        integrator: ``"rk4"`` (default) or ``"euler"``.
    """

    def __init__(
        self,
        params: QuadrotorParams | None = None,
        dt: float = 0.02,
        substeps: int = 1,
        integrator: Integrator = "rk4",
    ) -> None:
        self.params = params if params is not None else QuadrotorParams.default()
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be a finite number > 0 seconds, got {dt!r}")
        if not (isinstance(substeps, int) and substeps >= 1):
            raise ValueError(f"substeps must be an integer >= 1, got {substeps!r}")
        if integrator not in _METHODS:
            raise ValueError(f"integrator must be one of {INTEGRATORS}, got {integrator!r}")
        self.dt = float(dt)
        self.substeps = substeps
        self.integrator = integrator
        self.coefficients = Coefficients.from_params(self.params)
        self._rhs = RHS[self.params.model]
        self._method = _METHODS[integrator]
        self._cmd_lo = self.params.omega_cmd_min_rad_s
        self._cmd_hi = self.params.omega_cmd_max_rad_s
        self._ws = None  # reused (16, N) stage buffers of step_soa
        self._scalar_coefficients = None  # (coefficients, the same as floats) of _step_one

    # ----------------------------------------------------------------- public (N, 16) API
    def step(self, state, omega_cmd, disturbance=None) -> np.ndarray:
        """Advance ``state`` (N, 16) by ``dt`` under rotor commands ``omega_cmd`` (N, 4, rad/s).

        Commands are saturated to ``[omega_cmd_min, omega_cmd_max]``. ``disturbance`` is the
        body-frame wind force and torque ``d`` (N, 6), held constant over the step.
        """
        x, cmd, d = _check_inputs(state, omega_cmd, disturbance)
        n = x.shape[0]
        if n == 1:
            out = self.step_scalar(
                x[0].tolist(), cmd[0].tolist(), None if d is None else d[0].tolist()
            )
            return np.array([out])
        return self.step_soa(x.T.copy(), cmd.T, None if d is None else d.T).T.copy()

    def derivatives(self, state, omega_cmd, disturbance=None) -> np.ndarray:
        """Time derivative ``(N, 16)`` under saturated commands (lag off: rotors at
        ``motor_gain * cmd``)."""
        x, cmd, d = _check_inputs(state, omega_cmd, disturbance)
        cmd = np.clip(cmd, self._cmd_lo, self._cmd_hi)
        if not self.params.rotor_lag:
            # Instantaneous rotors: the model sees motor_gain * command, exactly as step() does.
            x = x.copy()
            x[:, ROTORS] = self.coefficients.gain * cmd
        if d is None:
            d = np.zeros((x.shape[0], DISTURBANCE_DIM))
        return np.stack(self._rhs(x.T, cmd.T, d.T, self.coefficients, ARRAY_OPS), axis=1)

    # ----------------------------------------------------------------- kernels (no checks)
    def step_soa(self, x, cmd, d=None, coefficients: Coefficients | None = None) -> np.ndarray:
        """Kernel: advance a ``(16, N)`` state under ``(4, N)`` commands; returns a new array.

        ``coefficients`` may carry per-environment ``(N,)`` arrays (domain randomization).
        Inputs are not validated: callers own that. Stage buffers are reused between calls
        (fresh half-megabyte arrays each stage cost page faults at large N).
        """
        c = self.coefficients if coefficients is None else coefficients
        if x.shape[1] == 1:
            return self._step_one(x, cmd, d, c)
        return self._step_many(x, cmd, d, c)

    def step_finite(self, x, cmd, d=None, coefficients=None) -> tuple[np.ndarray, bool]:
        """:meth:`step_soa` without NumPy's overflow and invalid warnings, and whether the new
        state's sum is finite (then every entry is; False where one is NaN or inf, or where huge
        finite entries overflow the sum).

        With N = 1 the float kernel warns of nothing (it raises, and :meth:`_step_one` redoes
        such a step quietly on the array kernel), so a sum of floats tests the result and no
        ``np.errstate`` is entered (a few microseconds of a single-env step).
        """
        if x.shape[1] == 1:
            x = self.step_soa(x, cmd, d, coefficients)
            return x, math.isfinite(sum(x[:, 0].tolist()))
        with np.errstate(invalid="ignore", over="ignore"):
            x = self.step_soa(x, cmd, d, coefficients)
            return x, math.isfinite(x.sum())

    def _step_many(self, x, cmd, d, c: Coefficients) -> np.ndarray:
        """The array kernel of :meth:`step_soa`."""
        cmd = np.clip(cmd, self._cmd_lo, self._cmd_hi)
        if d is None:
            d = ZERO_DISTURBANCE
        if not self.params.rotor_lag:
            x = x.copy()
            x[ROTORS] = c.gain * cmd
        rhs = self._rhs
        ks, xs = self._workspace(x.shape[1])
        stage = itertools.cycle(ks)

        def f(s):
            out = next(stage)
            for i, v in enumerate(rhs(s, cmd, d, c, ARRAY_OPS)):
                out[i] = v
            return out

        def axpy(x0, a, k):
            np.multiply(k, a, out=xs)
            return np.add(xs, x0, out=xs)

        h = self.dt / self.substeps
        for _ in range(self.substeps):
            x = self._method(f, x, h, (axpy, _axpy_new, _combine_inplace))
        return x

    def _step_one(self, x, cmd, d, c) -> np.ndarray:
        """:meth:`step_soa` of one vehicle on Python floats (NumPy's per-call overhead is most
        of the cost at N = 1); the numbers equal the array kernel's (tests/test_dynamics.py).
        A state that overflows ``math`` (``sin(inf)``) is redone on the array kernel."""
        cached = self._scalar_coefficients
        if cached is None or cached[0] is not c:  # a new vehicle (a reset): convert once
            cached = self._scalar_coefficients = (c, Coefficients(*(_as_float(v) for v in c)))
        scalars = cached[1]
        dd = None if d is None else np.asarray(d)[:, 0].tolist()
        try:
            out = self.step_scalar(x[:, 0].tolist(), np.asarray(cmd)[:, 0].tolist(), dd, scalars)
        except (ValueError, OverflowError):
            with np.errstate(invalid="ignore", over="ignore"):
                return self._step_many(x, cmd, d, c)
        return np.array(out)[:, None]

    def _workspace(self, n: int):
        ws = self._ws
        if ws is None or ws[1].shape[1] != n:
            ws = self._ws = ([np.empty((STATE_DIM, n)) for _ in range(4)], np.empty((STATE_DIM, n)))
        return ws

    def step_scalar(self, x: list, cmd: list, d: list | None = None, coefficients=None) -> list:
        """Kernel for one vehicle on Python floats: 16-list state, 4-list commands."""
        c = self.coefficients if coefficients is None else coefficients
        lo, hi = self._cmd_lo, self._cmd_hi
        cmd = [lo if v < lo else hi if v > hi else v for v in cmd]
        if d is None:
            d = ZERO_DISTURBANCE
        if not self.params.rotor_lag:
            x = list(x)
            x[12:16] = [c.gain * v for v in cmd]
        rhs = self._rhs

        def f(s):
            return rhs(s, cmd, d, c, SCALAR_OPS)

        h = self.dt / self.substeps
        for _ in range(self.substeps):
            x = self._method(f, x, h, _LIST_OPS)
        return x


def _as_float(value):
    """A coefficient of one vehicle as Python floats (a ``(1,)`` array -> its float)."""
    if isinstance(value, np.ndarray):
        return float(value.reshape(-1)[0])
    if isinstance(value, (tuple, list)):
        return tuple(_as_float(v) for v in value)
    return value


def step(
    state,
    omega_cmd,
    params: QuadrotorParams | None = None,
    dt: float = 0.02,
    substeps: int = 1,
    integrator: Integrator = "rk4",
    disturbance=None,
) -> np.ndarray:
    """Functional form of :meth:`QuadrotorDynamics.step` (builds the integrator each call)."""
    return QuadrotorDynamics(params, dt, substeps, integrator).step(state, omega_cmd, disturbance)
