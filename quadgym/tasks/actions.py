"""Action modes: how a normalized action in [-1, 1]^4 becomes rotor-speed commands.

``ACTION_MODES`` maps ``TaskConfig.action_mode`` to a class with ``command`` (clipped actions
``(4, N)`` -> commands ``(4, N)`` rad/s) and ``action`` (commands ``(N, 4)`` -> the action that
produces them). Adding a mode is one class here and one entry in ``ACTION_MODES`` (plus the
name in ``TaskConfig.action_mode``). A mode with an inner loop (``ctbr``, ``attitude``,
``velocity``) also has ``fly(state, a)``: it runs the physics of one control step itself,
substep by substep, and ``integral_rows``, the rows of ``TaskState.rate_integral`` it keeps
(:func:`build_action_mode` builds any mode from the config).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from quadgym.dynamics import QuadrotorDynamics, QuadrotorParams, mix, motor, wrench_to_rotor_command
from quadgym.dynamics import attitude_control as ac
from quadgym.dynamics import state as S
from quadgym.dynamics.mixer import moment_arms_m
from quadgym.dynamics.rate_control import RateControlGains, rate_control
from quadgym.tasks.core import physics_step


class RotorAction:
    """``Omega_cmd = Omega_hover_cmd + a (Omega_cmd_max - Omega_hover_cmd)`` (a = 0 hovers).

    A vehicle with a ``thrust_curve_N`` is commanded in its normalized motor command instead
    (what its motor driver takes, e.g. PWM / 65535): ``u = u_hover + a (1 - u_hover)``, turned
    into the rotor-speed command of the curve (:mod:`quadgym.dynamics.motor`).
    """

    def __init__(self, params: QuadrotorParams) -> None:
        self.params = params
        self.curve = params.thrust_curve_N is not None
        if self.curve:
            self.hover_cmd = motor.hover_normalized_command(params)
            self.scale = 1.0 - self.hover_cmd
        else:
            self.hover_cmd = params.omega_hover_cmd_rad_s
            self.scale = params.omega_cmd_max_rad_s - self.hover_cmd

    def command(self, a: np.ndarray) -> np.ndarray:
        """Clipped actions ``(4, N)`` -> rotor-speed commands ``(4, N)`` rad/s."""
        if self.curve:
            return motor.omega_cmd_of_normalized(self.hover_cmd + self.scale * a, self.params)
        return self.hover_cmd + self.scale * a

    def action(self, omega_cmd: np.ndarray) -> np.ndarray:
        """Commands ``(N, 4)`` -> unclipped actions ``(N, 4)`` (a curve's ``u`` is in [0, 1])."""
        if self.curve:
            return (motor.normalized_of_omega_cmd(omega_cmd, self.params) - self.hover_cmd) / (
                self.scale
            )
        return (omega_cmd - self.hover_cmd) / self.scale

    def describe(self) -> dict:
        """The map as data (what a deployment needs; the export sidecar holds it)."""
        if self.curve:
            return {
                "formula": "u = hover_command + command_scale * a (normalized motor command in "
                "[0, 1]); thrust_N per rotor = c0 + c1 u + c2 u^2 (thrust_curve_N)",
                "hover_command": float(self.hover_cmd),
                "command_scale": float(self.scale),
                "thrust_curve_N": [float(c) for c in self.params.thrust_curve_N],
            }
        return {
            "formula": "omega_cmd_rad_s = hover_command_rad_s + command_scale_rad_s * a",
            "hover_command_rad_s": float(self.hover_cmd),
            "command_scale_rad_s": float(self.scale),
        }


class WrenchAction:
    """Collective thrust ``m g (1 + a0)`` and moments ``a1..3 * (max moment at hover)``,
    through the inverse mixer (docs/model.md "Rotor forces and the mixer")."""

    def __init__(self, params: QuadrotorParams) -> None:
        p = self.params = params
        dw = p.omega_max_rad_s**2 - p.omega_hover_rad_s**2
        arm_kf_dw = p.k_f_N_s2 * dw
        roll_arm_m, pitch_arm_m = moment_arms_m(p)  # l, l for "+"; sqrt(2) l for "x"
        self.wrench_scale = np.array(
            [
                p.hover_thrust_N,
                roll_arm_m * arm_kf_dw,
                pitch_arm_m * arm_kf_dw,
                2.0 * p.k_m_Nm_s2 * dw,
            ]
        )

    def command(self, a: np.ndarray) -> np.ndarray:
        """Clipped actions ``(4, N)`` -> rotor-speed commands ``(4, N)`` rad/s."""
        wrench = a.T * self.wrench_scale
        wrench[:, 0] += self.params.hover_thrust_N
        return wrench_to_rotor_command(wrench, self.params).T

    def action(self, omega_cmd: np.ndarray) -> np.ndarray:
        """Commands ``(N, 4)`` -> the wrench action that maps back to them (unclipped)."""
        wrench = mix(omega_cmd * self.params.motor_gain, self.params)
        wrench[:, 0] -= self.params.hover_thrust_N
        return wrench / self.wrench_scale

    def describe(self) -> dict:
        """The map as data (what a deployment needs; the export sidecar holds it)."""
        return {
            "formula": "[T_N, Mx, My, Mz]_Nm = [hover_thrust_N, 0, 0, 0] + wrench_scale * a, "
            "then the inverse mixer",
            "hover_thrust_N": float(self.params.hover_thrust_N),
            "wrench_scale": [float(v) for v in self.wrench_scale],
        }


class _SubstepLoop:
    """A mode with a loop at the physics rate: ``substep_command`` gives each substep's rotor
    commands, ``fly`` integrates one control step of ``substeps`` physics steps with it."""

    substeps: int
    inner: QuadrotorDynamics

    def fly(self, s, a):
        """One control step: ``(x, nonfinite, rate_integral)`` after it."""
        x, integral, nonfinite = s.x, s.rate_integral, None
        for _ in range(self.substeps):
            cmd, integral = self.substep_command(a, x, integral)
            x, bad = physics_step(self.inner, x, cmd, s.disturbance, s.coeffs)
            if bad is not None:
                nonfinite = bad if nonfinite is None else nonfinite | bad
        return x, nonfinite, integral


class CtbrAction(_SubstepLoop):
    """Collective thrust and body rates (CTBR), the interface of real flight controllers.

    ``f_c = m g (1 + a0)`` N (a = 0 hovers; ``a0 = 1`` asks for 2 m g) and body-rate commands
    ``w_c = a1..3 * max_rate_rad_s`` (FRD body frame, rad/s). The vehicle's own rate loop
    (:func:`~quadgym.dynamics.rate_control.rate_control`, designed for ``params``) turns them
    into rotor commands through the saturation-aware mixer before **every physics substep**
    (``dt / physics_substeps``), with its integrator in ``TaskState.rate_integral``.

    Args:
        params: the interface vehicle (thrust scale, the loop's inertia and mixer).
        plant: the simulated vehicle (integrated one substep at a time).
        gains: the rate-loop gains (``TaskConfig.rate_control``).
        dt: control period, s; substeps: physics substeps per control step; integrator: as
            in the TaskConfig.
    """

    integral_rows = 3

    def __init__(
        self,
        params: QuadrotorParams,
        plant: QuadrotorParams,
        gains: RateControlGains,
        dt: float,
        substeps: int,
        integrator: str,
    ) -> None:
        self.params, self.gains, self.substeps = params, gains, substeps
        self.h = dt / substeps
        self.inner = QuadrotorDynamics(plant, self.h, 1, integrator)
        self.hover_thrust = params.hover_thrust_N
        self.max_rate = list(gains.max_rate_rad_s)

    def substep_command(self, a, x: np.ndarray, integral: np.ndarray):
        """``(rotor commands (4, N), rate integral)`` of one substep of the rate loop for
        actions ``a`` at state ``x`` (what :meth:`fly` runs before every substep)."""
        f = self.hover_thrust
        thrust = f + f * a[0]
        rates_cmd = [a[i + 1] * self.max_rate[i] for i in range(3)]
        return rate_control(
            thrust, np.array(rates_cmd), x[S.BODY_RATES], integral, self.h, self.gains, self.params
        )

    def command(self, a: np.ndarray) -> np.ndarray:
        """Rotor commands ``(4, N)`` of the first substep from rest (rates 0, integral 0).

        The actual commands depend on the body rates and the integrator, so they are
        computed in :meth:`fly`; this is the stateless map (used for inspection only).
        """
        n = a.shape[1]
        rates_cmd = a[1:4] * np.array(self.max_rate)[:, None]
        thrust = self.hover_thrust * (1.0 + a[0])
        zeros = np.zeros((3, n))
        return rate_control(thrust, rates_cmd, zeros, zeros, self.h, self.gains, self.params)[0]

    def action(self, omega_cmd: np.ndarray) -> np.ndarray:
        """Best-effort inverse, commands ``(N, 4)`` -> actions ``(N, 4)`` (unclipped).

        Exact inverse of :meth:`command` (vehicle at rest, integrator empty): thrust from the
        mixer, and the rate command whose proportional term alone asks for the commanded
        moments, ``w_c = tau / (J kp)``. A rotor-speed controller driving a ctbr env through
        this is only approximate (the loop then adds its own feedback on the true rates).
        """
        p, g = self.params, self.gains
        wrench = mix(omega_cmd * p.motor_gain, p)
        out = np.empty_like(wrench)
        out[:, 0] = wrench[:, 0] / self.hover_thrust - 1.0
        j = np.array([p.ixx_kg_m2, p.iyy_kg_m2, p.izz_kg_m2])
        scale = j * np.array(g.kp_1_s) * np.array(self.max_rate)
        with np.errstate(divide="ignore", invalid="ignore"):
            out[:, 1:] = np.where(scale > 0, wrench[:, 1:] / scale, 0.0)
        return out

    def describe(self) -> dict:
        """The map and the inner loop as data (what a deployment needs; the sidecar holds it)."""
        return {
            "formula": "thrust_N = hover_thrust_N * (1 + a0); body_rates_cmd_rad_s = "
            "max_rate_rad_s * a[1:4] (FRD); a body-rate PI loop with inverse rigid-body "
            "dynamics and the prioritized mixer runs every physics substep",
            "hover_thrust_N": float(self.hover_thrust),
            "thrust_scale_N": float(self.hover_thrust),
            "max_rate_rad_s": [float(v) for v in self.max_rate],
            "rate_loop_hz": float(1.0 / self.h),
            "rate_control": dataclasses.asdict(self.gains),
        }


class _OuterLoopAction(_SubstepLoop):
    """An outer loop above the ctbr rate loop, both run before every physics substep.

    Subclasses give :meth:`_setpoint`: ``(thrust (N,), body-rate set point (3, N), the
    outer loop's next integral rows)`` from the actions, the state and the integral rows past
    the rate loop's three. ``TaskState.rate_integral`` holds ``integral_rows`` rows: the rate
    loop's first, then the outer loop's.
    """

    integral_rows = 3

    def __init__(
        self,
        params: QuadrotorParams,
        plant: QuadrotorParams,
        gains: RateControlGains,
        outer,
        dt: float,
        substeps: int,
        integrator: str,
    ) -> None:
        self.params, self.gains, self.outer, self.substeps = params, gains, outer, substeps
        self.h = dt / substeps
        self.inner = QuadrotorDynamics(plant, self.h, 1, integrator)
        self.hover_thrust = params.hover_thrust_N
        self.simplified = plant.model == "simplified"

    def substep_command(self, a, x, integral):
        """Both loops on ``(k, N)`` arrays."""
        thrust, rates_cmd, outer = self._setpoint(a, x, integral[3:])
        cmd, rate_i = rate_control(
            thrust, rates_cmd, x[S.BODY_RATES], integral[:3], self.h, self.gains, self.params
        )
        integral = np.concatenate([rate_i, outer]) if outer is not None else rate_i
        return cmd, integral

    def _attitude_rates(self, r_des, rot, a3):
        """Body-rate set point ``(N, 3)``: the attitude P loop on the roll/pitch error of ``R``
        ``rot`` to ``r_des`` (both ``(N, 3, 3)``) plus the heading rotation at the yaw rate
        ``a3 * max_yaw_rate_rad_s`` (:mod:`quadgym.dynamics.attitude_control`)."""
        o = self.outer
        err = ac.attitude_error(r_des, rot)
        rates = ac.yaw_rate_feedforward(rot, a3 * o.max_yaw_rate_rad_s)
        rates[:, :2] -= np.asarray(o.attitude_p_1_s) * err[:, :2]
        return rates

    def command(self, a: np.ndarray) -> np.ndarray:
        """Rotor commands ``(4, N)`` of the first substep from rest at hover (inspection only)."""
        x = np.zeros((S.STATE_DIM, a.shape[1]))
        return self.substep_command(a, x, np.zeros((self.integral_rows, a.shape[1])))[0]

    def action(self, omega_cmd: np.ndarray) -> np.ndarray:
        """Best-effort inverse, commands ``(N, 4)`` -> actions: the level hover set point."""
        return np.zeros_like(np.asarray(omega_cmd, dtype=np.float64))

    def describe(self) -> dict:
        """The map and its loops as data (what a deployment needs; the sidecar holds it)."""
        return {
            "formula": self.formula,
            "hover_thrust_N": float(self.hover_thrust),
            "rate_loop_hz": float(1.0 / self.h),
            self.section: dataclasses.asdict(self.outer),
            "rate_control": dataclasses.asdict(self.gains),
        }


class AttitudeAction(_OuterLoopAction):
    """Collective thrust, roll and pitch angle, yaw rate (PX4 offboard / Crazyflie attitude).

    ``f_c = m g (1 + a0)`` N along the body thrust axis, roll ``a1 * max_tilt_rad`` and pitch
    ``a2 * max_tilt_rad`` (Z-Y-X Euler angles at the current heading), yaw rate
    ``a3 * max_yaw_rate_rad_s``. The attitude P loop
    (:mod:`quadgym.dynamics.attitude_control`) gives the roll/pitch body-rate set point, the
    yaw rate enters as the body rates of a heading rotation, and the ctbr rate loop
    (:func:`~quadgym.dynamics.rate_control.rate_control`) does the rest, every substep.

    Args:
        params, plant, gains, dt, substeps, integrator: as :class:`CtbrAction`.
        outer: :class:`~quadgym.dynamics.attitude_control.AttitudeControlGains`.
    """

    section = "attitude_control"
    formula = (
        "thrust_N = hover_thrust_N * (1 + a0); roll_rad, pitch_rad = max_tilt_rad * a[1:3] "
        "(Z-Y-X at the current yaw); yaw_rate_rad_s = max_yaw_rate_rad_s * a3; attitude P and "
        "the ctbr rate loop every physics substep"
    )

    def _setpoint(self, a, x, _outer):
        o = self.outer
        euler = x[S.EULER].T
        rot = ac.rotation_matrices(euler)
        wanted = np.stack([a[1] * o.max_tilt_rad, a[2] * o.max_tilt_rad, euler[:, 2]], axis=1)
        rates = self._attitude_rates(ac.rotation_matrices(wanted), rot, a[3])
        return self.hover_thrust * (1.0 + a[0]), rates.T, None

    def action(self, omega_cmd: np.ndarray) -> np.ndarray:
        """Best-effort inverse: the commands' collective thrust, level, no yaw rate."""
        out = super().action(omega_cmd)
        out[:, 0] = mix(omega_cmd * self.params.motor_gain, self.params)[:, 0] / self.hover_thrust
        out[:, 0] -= 1.0
        return out


class VelocityAction(_OuterLoopAction):
    """World velocity and yaw rate through the cascaded PID's outer loops.

    ``v_sp = a0..2 * max_speed_m_s`` (NED, m/s) and yaw rate ``a3 * max_yaw_rate_rad_s``. The
    velocity PI gives the desired acceleration, :func:`~quadgym.dynamics.attitude_control.
    thrust_vector` the limited thrust vector, whose direction (at the current heading) is the
    attitude set point of the attitude P loop; then the ctbr rate loop, every substep. The
    velocity integral (m/s^2) is rows 3-5 of ``TaskState.rate_integral`` (``integral_rows`` 6).

    Args:
        params, plant, gains, dt, substeps, integrator: as :class:`CtbrAction`.
        outer: :class:`~quadgym.dynamics.attitude_control.VelocityControlGains`.
    """

    integral_rows = 6
    section = "velocity_control"
    formula = (
        "velocity_world_m_s = max_speed_m_s * a[0:3] (NED); yaw_rate_rad_s = "
        "max_yaw_rate_rad_s * a3; velocity PI, thrust vector, attitude P and the ctbr rate loop "
        "every physics substep"
    )

    def _setpoint(self, a, x, acc_i):
        o = self.outer
        euler = x[S.EULER].T
        rot = ac.rotation_matrices(euler)
        vel = x[S.BODY_VELOCITY].T
        if not self.simplified:  # the full model holds the body-frame velocity
            vel = np.einsum("nij,nj->ni", rot, vel)
        e_vel = a[:3].T * np.asarray(o.max_speed_m_s) - vel
        acc = np.asarray(o.velocity_p_1_s) * e_vel + acc_i.T
        force, tilt, floor = ac.thrust_vector(
            acc, self.params, o.max_tilt_rad, o.min_thrust_fraction
        )
        axis = force / np.linalg.norm(force, axis=1, keepdims=True)
        rates = self._attitude_rates(ac.desired_rotation(axis, euler[:, 2]), rot, a[3])
        flags = (tilt, floor, np.zeros(len(force)))  # the rate loop reports no thrust cut
        acc_i = ac.velocity_integral_step(
            acc_i.T, e_vel, self.h, o.velocity_i_1_s2, o.velocity_integral_limit_m_s2, force, flags
        )
        return ac.collective_thrust(force, rot), rates.T, acc_i.T


ACTION_MODES = {
    "rotor": RotorAction,
    "wrench": WrenchAction,
    "ctbr": CtbrAction,
    "attitude": AttitudeAction,
    "velocity": VelocityAction,
}
OUTER_GAINS = {"attitude": "attitude_control", "velocity": "velocity_control"}
"""The loop modes' TaskConfig sections of their outer-loop gains."""


def build_action_mode(cfg, params: QuadrotorParams, plant: QuadrotorParams):
    """The action mode of TaskConfig ``cfg`` (the loop modes get their gains and physics step).

    The ``attitude`` / ``velocity`` gains are the config's ``attitude_control`` /
    ``velocity_control`` sections.
    """
    cls = ACTION_MODES[cfg.action_mode]
    loop = (cfg.dt, cfg.physics_substeps, cfg.integrator)
    if cls is CtbrAction:
        return cls(params, plant, cfg.rate_control, *loop)
    if cfg.action_mode in OUTER_GAINS:
        outer = getattr(cfg, OUTER_GAINS[cfg.action_mode])
        return cls(params, plant, cfg.rate_control, outer, *loop)
    return cls(params)
