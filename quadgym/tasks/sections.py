"""The sections every task config shares, apart from :class:`~quadgym.tasks.config.TaskConfig`.

Initial state, reward weights, termination, observation, domain randomization, latency and
plant asymmetry: frozen dataclasses whose field names are the YAML keys, each validated on
construction (a bad value raises :class:`~quadgym.config.ConfigError` naming its dotted key).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

from quadgym.config import check, check_number


def nonneg(*pairs) -> None:
    """Each ``(key, value)`` is a finite number >= 0 (:func:`quadgym.config.check_number`)."""
    for key, value in pairs:
        check_number(key, value, ge=0)


@dataclass(frozen=True)
class InitConfig:
    """Ranges of the uniform initial-state distribution around the first target.

    Each component is drawn from ``[-range, +range]``; rotors start at hover speed.
    """

    position_m: float = 1.0
    attitude_rad: float = 0.3
    yaw_rad: float = 0.3
    velocity_m_s: float = 0.5
    body_rate_rad_s: float = 0.5

    def __post_init__(self) -> None:
        nonneg(*((f"init.{k}", v) for k, v in vars(self).items()))
        check(self.attitude_rad < 1.2, "init.attitude_rad", "< 1.2 rad", self.attitude_rad)


@dataclass(frozen=True)
class RewardConfig:
    """Weights of the per-step reward terms (see the env docstring, "Rewards").

    The defaults are the shipped hover weights (``configs/task/hover.yaml``).

    ``r = alive - position*|e| + precision*exp(-|e|/precision_scale_m) - velocity*|v|
    - attitude*tilt - yaw*|yaw err| - body_rate*|w| - action*|a|^2 - action_rate*|a - a_prev|^2``,
    ``- crash`` once on a crash, ``+ waypoint`` on reaching a waypoint, ``+ progress`` per
    metre the step brought the vehicle closer to the target it flew toward (a potential
    difference: it sums to the distance closed over an episode, whatever the distance, so a
    far goal pulls without making the per-step reward negative; 0 = off).
    """

    alive: float = 1.0
    position: float = 0.5
    precision: float = 2.0
    precision_scale_m: float = 0.1
    velocity: float = 0.1
    attitude: float = 0.1
    yaw: float = 0.1
    body_rate: float = 0.05
    action: float = 0.01
    action_rate: float = 0.05
    crash: float = 10.0
    waypoint: float = 0.0
    progress: float = 0.0

    def __post_init__(self) -> None:
        nonneg(*((f"reward.{k}", v) for k, v in vars(self).items()))
        check(self.precision_scale_m > 0, "reward.precision_scale_m", "> 0", self.precision_scale_m)


@dataclass(frozen=True)
class TerminationConfig:
    """Crash conditions (termination) and the success tolerance."""

    max_tilt_rad: float = 1.2
    max_distance_m: float = 5.0
    ground_z_m: float = 0.0
    success_radius_m: float = 0.1

    def __post_init__(self) -> None:
        check(
            0 < self.max_tilt_rad <= math.pi,
            "termination.max_tilt_rad",
            "in (0, pi]",
            self.max_tilt_rad,
        )
        check(self.max_distance_m > 0, "termination.max_distance_m", "> 0", self.max_distance_m)
        check(
            self.success_radius_m > 0, "termination.success_radius_m", "> 0", self.success_radius_m
        )


@dataclass(frozen=True)
class ObservationConfig:
    """What the observation holds (see the env docstring, "Observation Space")."""

    attitude: Literal["rotation_matrix", "quaternion", "euler"] = "rotation_matrix"
    previous_action: bool = True
    next_target: bool = False
    imu: bool = False
    accel_noise_std_m_s2: float = 0.05
    gyro_noise_std_rad_s: float = 0.01
    complementary_alpha: float = 0.98
    # Gaussian noise per observation term: {term name: std in that term's units}, e.g.
    # {err: 0.01, vel: 0.02}; drawn every step (tasks/observation.py names the terms).
    noise_std: dict[str, float] = field(default_factory=dict)
    # The integral of the position error (m s), clipped to +-error_integral_limit_m_s and
    # zeroed at reset: what a policy needs to cancel a steady force (docs/robustness.md).
    error_integral: bool = False
    error_integral_limit_m_s: float = 2.0
    # > 0: integrate only while the distance to the target is below it (conditional
    # integration, the anti-windup of LQI/PID): the 1-2 m s the transient from a random start
    # would add is kept out, so the integral holds the trim. 0: integrate everywhere.
    error_integral_radius_m: float = 0.0
    # The rotor term and action of the last history_steps steps before the current ones
    # (term "history"): what identifies the motor lag and the delay (docs/robustness.md).
    history_steps: int = 0
    # The accelerometer reading (term "acc": minus the non-gravitational force per mass, body
    # frame, m/s^2) beside the true attitude: it feels a gust's force, and the thrust per mass,
    # before the position does (docs/robustness.md).
    accelerometer: bool = False

    def __post_init__(self) -> None:
        check(
            math.isfinite(self.error_integral_limit_m_s) and self.error_integral_limit_m_s > 0,
            "observation.error_integral_limit_m_s",
            "> 0",
            self.error_integral_limit_m_s,
        )
        nonneg(("observation.error_integral_radius_m", self.error_integral_radius_m))
        check(
            isinstance(self.history_steps, int) and 0 <= self.history_steps <= 10,
            "observation.history_steps",
            "an integer in [0, 10]",
            self.history_steps,
        )
        for term, std in self.noise_std.items():
            check(
                isinstance(std, (int, float))
                and not isinstance(std, bool)
                and math.isfinite(std)
                and std >= 0,
                f"observation.noise_std.{term}",
                "a finite number >= 0",
                std,
            )
        check(
            self.attitude in ("rotation_matrix", "quaternion", "euler"),
            "observation.attitude",
            "one of rotation_matrix, quaternion, euler",
            self.attitude,
        )
        nonneg(
            ("observation.accel_noise_std_m_s2", self.accel_noise_std_m_s2),
            ("observation.gyro_noise_std_rad_s", self.gyro_noise_std_rad_s),
        )
        check(
            0 <= self.complementary_alpha <= 1,
            "observation.complementary_alpha",
            "in [0, 1]",
            self.complementary_alpha,
        )


Factor = float | tuple[float, float]


def randomizes(value: Factor | int) -> bool:
    """Whether a ``randomization`` value is on: a factor range, or a fraction/width > 0."""
    return isinstance(value, tuple) or value > 0


@dataclass(frozen=True)
class RandomizationConfig:
    """Per-episode domain randomization, one draw per env.

    The vehicle factors (``mass`` .. ``drag``) are a fraction ``frac``, drawn from
    ``nominal * (1 + frac U(-1, 1))``, or a factor range ``[low, high]``, drawn from
    ``nominal * U(low, high)`` (e.g. ``tau_motor: [0.4, 2.4]``, one-sided around the nominal).
    """

    mass: Factor = 0.0
    inertia: Factor = 0.0
    k_f: Factor = 0.0
    k_m: Factor = 0.0
    tau_motor: Factor = 0.0
    motor_gain: Factor = 0.0
    drag: Factor = 0.0  # translational and rotational drag coefficients together
    motor_asymmetry: float = 0.0  # each rotor's k_f scaled by its own 1 +/- frac
    com_offset_m: float = 0.0  # centre of mass offset by U(-v, v) m in body x and y
    action_latency_steps: int = 0  # extra actuation delay U{0..v} control steps
    observation_latency_steps: int = 0  # extra observation delay U{0..v} control steps
    wind_speed_m_s: float = 0.0  # mean wind speed wind.mean_speed_m_s + U(-v, v), >= 0, m/s

    def __post_init__(self) -> None:
        for key, value in vars(self).items():
            if key.endswith("_steps"):
                check(
                    isinstance(value, int) and 0 <= value <= MAX_LATENCY_STEPS,
                    f"randomization.{key}",
                    f"an integer in [0, {MAX_LATENCY_STEPS}]",
                    value,
                )
            elif key == "wind_speed_m_s":
                nonneg((f"randomization.{key}", value))
            elif isinstance(value, tuple):
                check(
                    0 < value[0] <= value[1],
                    f"randomization.{key}",
                    "a fraction in [0, 1) or a factor range [low, high] with 0 < low <= high",
                    list(value),
                )
            else:
                check(
                    0 <= value < 1,
                    f"randomization.{key}",
                    "a fraction in [0, 1) or a factor range [low, high]",
                    value,
                )

    @property
    def enabled(self) -> bool:
        """True when any key randomizes something."""
        return any(randomizes(v) for v in vars(self).values())


MAX_LATENCY_STEPS = 10


@dataclass(frozen=True)
class LatencyConfig:
    """Fixed delays in control steps: the plant applies the action of ``action_steps`` steps
    ago (hover commands before the episode had one); the agent sees the observation of
    ``observation_steps`` steps ago (the first observation before that)."""

    action_steps: int = 0
    observation_steps: int = 0

    def __post_init__(self) -> None:
        for key, value in vars(self).items():
            check(
                isinstance(value, int) and 0 <= value <= MAX_LATENCY_STEPS,
                f"latency.{key}",
                f"an integer in [0, {MAX_LATENCY_STEPS}]",
                value,
            )


@dataclass(frozen=True)
class AsymmetryConfig:
    """Fixed plant errors the nominal model lacks (explicit evaluation conditions).

    ``motor``: rotors 1 and 2 have ``k_f (1 - motor)``, rotors 3 and 4 ``k_f (1 + motor)``
    (same total thrust, a steady roll and pitch torque); ``com_x_m``/``com_y_m``: the centre
    of mass offset in the body frame (thrust then has a torque about it).
    """

    motor: float = 0.0
    com_x_m: float = 0.0
    com_y_m: float = 0.0

    def __post_init__(self) -> None:
        check(
            math.isfinite(self.motor) and 0 <= self.motor < 1,
            "asymmetry.motor",
            "in [0, 1)",
            self.motor,
        )
        for key in ("com_x_m", "com_y_m"):
            value = getattr(self, key)
            check(
                math.isfinite(value) and abs(value) < 0.1,
                f"asymmetry.{key}",
                "a finite offset with |value| < 0.1 m",
                value,
            )
