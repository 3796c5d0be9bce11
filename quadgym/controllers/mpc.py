"""Linear time-varying MPC around a moving reference, solved by OSQP with warm start.

**Model.** Along the reference (positions, velocities, accelerations over the horizon), the
flatness map of :func:`~quadgym.controllers.flatness.flat_reference` gives reference states
``xbar_k`` (16: attitude, body velocity, rotor speeds; body rates 0) and rotor commands
``ubar_k``. The 16-state model (rigid body + first-order rotor lag, docs/model.md) is
linearized at each ``(xbar_k, ubar_k)`` by
:func:`~quadgym.dynamics.linearize.numerical_jacobian` and discretized with a zero-order hold
at the control period (:func:`~quadgym.controllers.lqr.discretize_zoh`). In the error
``e_k = x_k - xbar_k`` (yaw wrapped)::

    e_{k+1} = A_k e_k + B_k du_k + c_k,   c_k = f_d(xbar_k, ubar_k) - xbar_{k+1}

where ``f_d`` is one RK4 step of the simulator (:class:`~quadgym.dynamics.QuadrotorDynamics`)
and ``c_k`` makes up for the reference not being an exact trajectory of the model.

**QP** (sparse form of OSQP's MPC example, https://osqp.org/docs/examples/mpc.html):
minimize ``sum_{k<H} (e_k' Q e_k + du_k' R du_k) + e_H' P e_H`` over ``e_0..e_H, du_0..du_{H-1}``
subject to the dynamics, ``e_0`` = the measured error, rotor commands within
``[omega_cmd_min, omega_cmd_max]`` and body rates within ``+-max_body_rate_rad_s`` for
``k >= 2``. ``Q, R`` are the lag-aware LQR weights (``configs/controller/lqr.yaml``) and
``P`` the discrete Riccati solution at hover, so with no constraint active the MPC is the
discrete LQR. One OSQP problem per env keeps its sparsity and is updated in place each step
(matrix values, bounds), warm-started from the previous solution shifted by one step. If
OSQP does not solve, the terminal LQR gain acts instead (counted in ``fallbacks``).

**Reference.** ``act(state, target_position, target_yaw, reference)`` takes the reference as
a dict: ``horizon_offset`` ``(N, >= H + 1, 3)`` (``r(t + k dt) - r(t)``),
``horizon_velocity`` and ``horizon_accel`` (from
:meth:`~quadgym.controllers.minsnap.PolynomialTrajectory.horizon`), or the Track-v0
observation's ``velocity``, ``accel`` and ``lookahead`` (``r(t + k dt) - r(t)`` at
``lookahead_steps``), from which a quartic per axis is fitted and sampled over the horizon.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.sparse as sp

from quadgym.config import ConfigError, check_number
from quadgym.controllers.config import FromConfig
from quadgym.controllers.flatness import flat_reference
from quadgym.controllers.lqr import discretize_zoh
from quadgym.dynamics import state as S
from quadgym.dynamics.integrate import QuadrotorDynamics
from quadgym.dynamics.linearize import DEFAULT_EPS, hover_trim, numerical_jacobian
from quadgym.dynamics.model import wrap_angle
from quadgym.dynamics.params import QuadrotorParams

NX, NU = S.STATE_DIM, S.INPUT_DIM


@dataclass(frozen=True)
class MPCConfig:
    """MPC settings (YAML ``configs/controller/mpc.yaml``; keys = fields).

    ``q_diag`` (16) and ``r_diag`` (4) weight the state error and the rotor-command deviation
    as in the lag-aware LQR; ``horizon_steps`` control periods are predicted;
    ``max_body_rate_rad_s`` bounds p, q, r; ``lookahead_steps`` are the control steps of the
    Track-v0 lookahead points (``track.lookahead_steps``); ``max_position_error_m`` scales
    the initial position error to at most this norm (the model is linear about the
    reference); OSQP stops at ``eps`` (absolute and relative) or ``max_iter``.
    """

    horizon_steps: int = 25
    q_diag: tuple[float, ...] = (1, 1, 1, 0.1, 0.1, 0.1, 1, 1, 1, 10, 10, 10, 0, 0, 0, 0)
    r_diag: tuple[float, ...] = (0.01, 0.01, 0.01, 0.01)
    max_body_rate_rad_s: float = 3.0
    lookahead_steps: tuple[int, ...] = (10, 25)
    max_position_error_m: float = 2.0
    eps: float = 1e-3
    max_iter: int = 400

    def __post_init__(self) -> None:
        if len(self.q_diag) != NX or not all(math.isfinite(v) and v >= 0 for v in self.q_diag):
            raise ConfigError(f"q_diag needs {NX} finite entries >= 0, got {self.q_diag}")
        if len(self.r_diag) != NU or not all(math.isfinite(v) and v > 0 for v in self.r_diag):
            raise ConfigError(f"r_diag needs {NU} finite entries > 0, got {self.r_diag}")
        if not 2 <= self.horizon_steps <= 200:
            raise ConfigError(f"horizon_steps must be in [2, 200], got {self.horizon_steps}")
        if (
            len(self.lookahead_steps) != 2
            or not 0 < self.lookahead_steps[0] < self.lookahead_steps[1]
        ):
            raise ConfigError(
                f"lookahead_steps needs two increasing steps > 0, got {self.lookahead_steps}"
            )
        for key in ("max_body_rate_rad_s", "max_position_error_m", "eps"):
            check_number(key, getattr(self, key), gt=0)


def quartic_horizon(velocity, accel, lookahead, lookahead_steps, dt_s, steps):
    """Offsets, velocities, accelerations ``(N, steps + 1, 3)`` of the quartic per axis with
    ``p(0) = 0, p'(0) = velocity, p''(0) = accel`` through the two lookahead points."""
    t1, t2 = (k * dt_s for k in lookahead_steps)
    # unknowns c3, c4 of p = v t + a t^2 / 2 + c3 t^3 + c4 t^4
    m = np.array([[t1**3, t1**4], [t2**3, t2**4]])
    known = [velocity * t + 0.5 * accel * t * t for t in (t1, t2)]
    rhs = np.stack([lookahead[:, 0] - known[0], lookahead[:, 1] - known[1]], axis=1)  # (N,2,3)
    c = np.einsum("ij,njk->nik", np.linalg.inv(m), rhs)
    t = dt_s * np.arange(steps + 1)[None, :, None]
    v, a, c3, c4 = velocity[:, None], accel[:, None], c[:, :1], c[:, 1:]
    pos = v * t + 0.5 * a * t**2 + c3 * t**3 + c4 * t**4
    vel = v + a * t + 3 * c3 * t**2 + 4 * c4 * t**3
    acc = a + 6 * c3 * t + 12 * c4 * t**2
    return pos, vel, acc


def batched_jacobians(dyn: QuadrotorDynamics, x, u, eps: float = DEFAULT_EPS):
    """Central-difference ``A (K, 16, 16)``, ``B (K, 16, 4)`` at K points ``x (K, 16)``,
    ``u (K, 4)``: :func:`~quadgym.dynamics.linearize.numerical_jacobian`'s differences (same
    step rule), with all ``2 * 20 K`` perturbed points in one call of ``dyn.derivatives``."""
    z0 = np.concatenate([x, u], axis=1)  # (K, 20)
    k, nz = z0.shape
    step = eps * np.maximum(1.0, np.abs(z0))  # (K, 20)
    pert = step[:, :, None] * np.eye(nz)[None]  # (K, 20 perturbed, 20)
    z = np.concatenate([z0[:, None] + pert, z0[:, None] - pert], axis=1).reshape(-1, nz)
    f = dyn.derivatives(z[:, :NX], z[:, NX:]).reshape(k, 2, nz, NX)
    jac = (f[:, 0] - f[:, 1]) / (2.0 * step[:, :, None])  # (K, 20, 16): d f / d z_j
    jac = jac.transpose(0, 2, 1)
    return jac[:, :, :NX], jac[:, :, NX:]


def rk4_discretization(a, b, dt_s: float):
    """The classical RK4 step of ``x' = A x + B u`` (u held): ``(Ad, Bd)`` batched.

    RK4 on a linear system is the 4th-order Taylor series of the exponential:
    ``Ad = sum_{j<=4} (A dt)^j / j!``, ``Bd = sum_{j<=3} (A dt)^j / (j+1)! B dt``, the same
    map as one step of the simulator's integrator (docs/model.md "Integration"), and 4th-order
    close to the zero-order hold (:func:`~quadgym.controllers.lqr.discretize_zoh`).
    """
    ad = np.broadcast_to(np.eye(a.shape[-1]), a.shape).copy()
    term = ad.copy()
    bsum = ad.copy()
    for j in range(1, 5):
        term = term @ a * (dt_s / j)
        ad += term
        if j < 4:
            bsum += term / (j + 1)
    return ad, bsum @ b * dt_s


class _Structure:
    """The fixed sparsity of the QP and where the dynamics matrices sit in it (CSC order)."""

    def __init__(self, horizon: int, q, r, p_terminal, rate_rows) -> None:
        h = horizon
        self.n_e, self.n_var = NX * (h + 1), NX * (h + 1) + NU * h
        blocks = [q] * h + [p_terminal]
        hess = sp.block_diag([sp.block_diag(blocks), sp.kron(sp.eye(h), r)], format="csc")
        self.hessian = sp.triu(2.0 * hess, format="csc")
        rows, cols = [], []
        eq = np.arange(NX)
        rows.append(eq)
        cols.append(eq)  # e_0 = e_init
        for k in range(h):  # -e_{k+1} + A_k e_k + B_k du_k = -c_k
            r0 = NX * (k + 1)
            rows.append(r0 + eq)
            cols.append(NX * (k + 1) + eq)
            rr, cc = np.meshgrid(r0 + eq, NX * k + eq, indexing="ij")
            rows.append(rr.ravel())
            cols.append(cc.ravel())
            rr, cc = np.meshgrid(r0 + eq, self.n_e + NU * k + np.arange(NU), indexing="ij")
            rows.append(rr.ravel())
            cols.append(cc.ravel())
        n_dyn = NX * (h + 1)
        rows.append(n_dyn + np.arange(NU * h))
        cols.append(self.n_e + np.arange(NU * h))  # input bounds
        rate_cols = np.array([NX * k + i for k in range(2, h + 1) for i in rate_rows])
        rows.append(n_dyn + NU * h + np.arange(rate_cols.size))
        cols.append(rate_cols)
        self.rows, self.cols = np.concatenate(rows), np.concatenate(cols)
        self.n_con = n_dyn + NU * h + rate_cols.size
        order = sp.csc_matrix(
            (np.arange(1, self.rows.size + 1, dtype=np.float64), (self.rows, self.cols)),
            shape=(self.n_con, self.n_var),
        )
        self.perm = order.data.astype(np.int64) - 1  # CSC position -> entry index
        self.indptr, self.indices = order.indptr, order.indices
        self.n_rate = rate_cols.size

    def values(self, a_blocks, b_blocks) -> np.ndarray:
        """Entry values (CSC order) for ``a_blocks (H, 16, 16)``, ``b_blocks (H, 16, 4)``."""
        parts = [np.ones(NX)]
        for a, b in zip(a_blocks, b_blocks):
            parts += [-np.ones(NX), a.ravel(), b.ravel()]
        parts += [np.ones(NU * a_blocks.shape[0]), np.ones(self.n_rate)]
        return np.concatenate(parts)[self.perm]

    def matrix(self, values) -> sp.csc_matrix:
        """The constraint matrix with these CSC values."""
        return sp.csc_matrix((values, self.indices, self.indptr), shape=(self.n_con, self.n_var))


class MPCController(FromConfig):
    """LTV MPC for N vehicles (module docstring); one OSQP problem per vehicle.

    Args:
        params: the design vehicle (model, trim, command limits).
        dt: control period s (the discretization and the horizon spacing).
        config: weights, horizon, constraints, solver settings.
    """

    config_class = MPCConfig
    config_name = "mpc"

    uses_reference = True  # the evaluation agent passes the decoded reference

    def __init__(self, params: QuadrotorParams, dt: float, config: MPCConfig | None = None) -> None:
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be a finite number > 0 seconds, got {dt!r}")
        if not params.rotor_lag:
            raise ValueError("the MPC model has rotor lag: needs params.rotor_lag=True")
        self.params, self.dt = params, float(dt)
        self.config = config or MPCConfig()
        self.horizon = self.config.horizon_steps
        self._dyn = QuadrotorDynamics(params, dt=self.dt)
        self._q = np.diag(self.config.q_diag)
        self._r = np.diag(self.config.r_diag)
        x0, u0 = hover_trim(params)
        a, b, _ = numerical_jacobian(self._dyn, x0, u0)
        ad, bd = discretize_zoh(a, b, self.dt)
        self.terminal = scipy.linalg.solve_discrete_are(ad, bd, self._q, self._r)
        self.gain = np.linalg.solve(self._r + bd.T @ self.terminal @ bd, bd.T @ self.terminal @ ad)
        self._structure = _Structure(self.horizon, self._q, self._r, self.terminal, (S.P, S.Q, S.R))
        self._lo, self._hi = params.omega_cmd_min_rad_s, params.omega_cmd_max_rad_s
        self._solvers: list = []
        self._warm: list[np.ndarray | None] = []
        self.fallbacks = 0
        self.solves = 0
        self.last_solution: list[np.ndarray | None] = []

    def reset(self, mask=None) -> None:
        """Forget the warm starts of the vehicles in ``mask`` (all if None)."""
        for i in range(len(self._warm)):
            if mask is None or np.asarray(mask, dtype=bool)[i]:
                self._warm[i] = None

    # ------------------------------------------------------------------ reference
    def _horizon(self, reference, n) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        h, dt = self.horizon, self.dt
        if reference is None:
            zeros = np.zeros((n, h + 1, 3))
            return zeros, zeros, zeros
        if "horizon_offset" in reference:
            out = [
                np.asarray(reference[k], dtype=np.float64)
                for k in ("horizon_offset", "horizon_velocity", "horizon_accel")
            ]
            if out[0].shape[1] < h + 1:
                raise ValueError(
                    f"the reference horizon has {out[0].shape[1]} points, need {h + 1}"
                )
            return tuple(x[:, : h + 1] for x in out)
        ahead = np.asarray(reference["lookahead"], dtype=np.float64)
        if ahead.shape[1] != 2:
            raise ValueError("the MPC needs the two Track-v0 lookahead points (or a horizon)")
        return quartic_horizon(
            np.asarray(reference["velocity"], np.float64),
            np.asarray(reference["accel"], np.float64),
            ahead,
            self.config.lookahead_steps,
            dt,
            h,
        )

    def _linear_models(self, xbar, ubar):
        """Discrete ``A (N, H, 16, 16)``, ``B (N, H, 16, 4)`` at the first H reference points
        of every vehicle, all linearized in one batch."""
        n, h = xbar.shape[0], self.horizon
        a, b = batched_jacobians(
            self._dyn, xbar[:, :h].reshape(-1, NX), ubar[:, :h].reshape(-1, NU)
        )
        a_d, b_d = rk4_discretization(a, b, self.dt)
        return a_d.reshape(n, h, NX, NX), b_d.reshape(n, h, NX, NU)

    # ------------------------------------------------------------------ control
    def act(self, state, target_position=None, target_yaw=None, reference=None) -> np.ndarray:
        """Rotor-speed commands ``(N, 4)`` rad/s for states ``(N, 16)`` (module docstring)."""
        x = np.atleast_2d(np.asarray(state, dtype=np.float64))
        n = x.shape[0]
        pos0 = np.zeros((n, 3)) if target_position is None else target_position
        yaw = np.zeros(n) if target_yaw is None else target_yaw
        xbar, ubar, resid = self._reference_terms(reference, np.broadcast_to(yaw, (n,)))
        err = x.copy()
        err[:, S.POSITION] -= np.broadcast_to(np.asarray(pos0, dtype=np.float64), (n, 3))
        dist = np.linalg.norm(err[:, S.POSITION], axis=1, keepdims=True)
        limit = self.config.max_position_error_m
        err[:, S.POSITION] *= np.minimum(1.0, limit / np.maximum(dist, 1e-12))
        err -= xbar[:, 0]
        err[:, S.PSI] = wrap_angle(err[:, S.PSI])
        a_d, b_d = self._linear_models(xbar, ubar)
        self._ensure(n)
        du = np.stack([self._solve(i, err[i], a_d[i], b_d[i], ubar[i], resid[i]) for i in range(n)])
        return np.clip(ubar[:, 0] + du, self._lo, self._hi)

    def _reference_terms(self, reference, yaw):
        """Reference states ``(N, H + 1, 16)``, commands ``(N, H + 1, 4)`` and the residuals
        ``c_k`` ``(N, H, 16)`` of the model along them (module docstring)."""
        n, h = yaw.shape[0], self.horizon
        offset, vel, acc = self._horizon(reference, n)
        xbar, ubar = flat_reference(
            vel.reshape(-1, 3), acc.reshape(-1, 3), self.params, np.repeat(yaw, h + 1)
        )
        xbar[:, S.POSITION] = offset.reshape(-1, 3)
        xbar, ubar = xbar.reshape(n, h + 1, NX), ubar.reshape(n, h + 1, NU)
        nxt = self._dyn.step(xbar[:, :h].reshape(-1, NX), ubar[:, :h].reshape(-1, NU))
        resid = nxt.reshape(n, h, NX) - xbar[:, 1:]
        resid[..., S.PSI] = wrap_angle(resid[..., S.PSI])
        return xbar, ubar, resid

    __call__ = act

    def _ensure(self, n: int) -> None:
        if len(self._solvers) == n:
            return
        self._solvers = [None] * n
        self._warm = [None] * n
        self.last_solution = [None] * n

    def _bounds(self, e0, ubar, resid):
        h, st = self.horizon, self._structure
        rate = self.config.max_body_rate_rad_s
        lower = np.concatenate(
            [e0, -resid.ravel(), (self._lo - ubar[:h]).ravel(), np.full(st.n_rate, -rate)]
        )
        upper = np.concatenate(
            [e0, -resid.ravel(), (self._hi - ubar[:h]).ravel(), np.full(st.n_rate, rate)]
        )
        return lower, upper

    def _solve(self, i, e0, a_d, b_d, ubar, resid) -> np.ndarray:
        """One QP for vehicle i; returns ``du_0`` (4,)."""
        st = self._structure
        values = st.values(a_d, b_d)
        lower, upper = self._bounds(e0, ubar, resid)
        solver = self._solvers[i]
        if solver is None:
            solver = self._solvers[i] = self._new_solver(st.matrix(values), lower, upper)
        else:
            solver.update(Ax=values, l=lower, u=upper)
        if self._warm[i] is not None:
            solver.warm_start(x=self._warm[i])
        result = solver.solve(raise_error=False)
        self.solves += 1
        if result.info.status_val not in [int(v) for v in self._solved]:
            self.fallbacks += 1
            self._warm[i] = None
            self.last_solution[i] = None
            return -self.gain @ e0
        z = result.x
        self.last_solution[i] = z
        self._warm[i] = self._shifted(z)
        return z[st.n_e : st.n_e + NU]

    def _new_solver(self, matrix, lower, upper):
        """An OSQP problem with the fixed structure (osqp is imported here: it takes ~1 s)."""
        import osqp

        self._solved = (osqp.SolverStatus.OSQP_SOLVED, osqp.SolverStatus.OSQP_SOLVED_INACCURATE)
        solver = osqp.OSQP()
        st = self._structure
        solver.setup(
            st.hessian,
            np.zeros(st.n_var),
            matrix,
            lower,
            upper,
            verbose=False,
            warm_starting=True,
            polishing=False,
            eps_abs=self.config.eps,
            eps_rel=self.config.eps,
            max_iter=self.config.max_iter,
        )
        return solver

    def _shifted(self, z: np.ndarray) -> np.ndarray:
        """The solution one step later: drop the first state and input, repeat the last."""
        st, h = self._structure, self.horizon
        e = z[: st.n_e].reshape(h + 1, NX)
        du = z[st.n_e :].reshape(h, NU)
        return np.concatenate(
            [np.concatenate([e[1:], e[-1:]]).ravel(), np.concatenate([du[1:], du[-1:]]).ravel()]
        )

    def predicted(self, i: int = 0) -> tuple[np.ndarray, np.ndarray] | None:
        """Last predicted errors ``(H + 1, 16)`` and input deviations ``(H, 4)`` of vehicle i."""
        z = self.last_solution[i] if i < len(self.last_solution) else None
        if z is None:
            return None
        st, h = self._structure, self.horizon
        return z[: st.n_e].reshape(h + 1, NX), z[st.n_e :].reshape(h, NU)
