"""Vehicle parameters (docs/model.md "Parameters"; seed section 7)."""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass
from functools import cached_property
from typing import Literal

import numpy as np

from quadgym.config import (
    ConfigError,
    check,
    check_number,
    from_dict,
    is_number,
    load_yaml,
    resolve_config_path,
)

DEFAULT_VEHICLE = "iron_drone"
ROTOR_COUNT = 4  # the state holds four rotor speeds (state.py)


def _snap(value: float, scale: float) -> float:
    """``value`` with rounding noise of cos/sin at multiples of 90 degrees set to 0."""
    return 0.0 if abs(value) < 1e-12 * scale else value


REQUIRED_FIELDS = (
    "mass_kg",
    "arm_length_m",
    "ixx_kg_m2",
    "iyy_kg_m2",
    "izz_kg_m2",
    "k_f_N_s2",
    "k_m_Nm_s2",
    "motor_gain",
    "tau_motor_s",
    "omega_cmd_max_rad_s",
    "layout",
    "rotor_radius_m",
)
LAYOUT_ANGLES_DEG = {"+": (0.0, 90.0, 180.0, 270.0), "x": (45.0, 135.0, 225.0, 315.0)}


@dataclass(frozen=True)
class QuadrotorParams:
    """Physical parameters of a quadrotor; defaults are the seed's "+" vehicle, errata fixed.

    Each physical effect can be switched off (``gyroscopic``, ``translational_drag``,
    ``rotational_drag``, ``rotor_lag``; ``ground_effect`` is off by default); ``model``
    selects the full body-frame model (seed section 6) or the simplified Euler-rate model
    (seed section 5). With ``rotor_lag`` off the rotors reach ``motor_gain * command``
    instantly. ``layout`` places the four rotors (docs/model.md "Rotor layouts"): ``"+"`` at 0, 90,
    180 and 270 degrees from the body x axis towards +y, ``"x"`` at 45, 135, 225 and 315, or
    ``"custom"`` at ``rotor_angles_deg``; ``rotor_spin`` is the sign of each rotor's reaction
    moment about +z body (down; +1 for a rotor turning counter-clockwise seen from above).
    ``control_hz`` and ``physics_substeps`` are the vehicle's default control rate and physics
    steps per control step (docs/vehicles.md). ``thrust_curve_N`` (optional) is the steady
    per-rotor thrust ``c0 + c1 u + c2 u^2`` of the normalized motor command ``u`` in [0, 1] (PWM
    fraction), as system identification gives it; the ``rotor`` action mode then commands
    ``u`` (:mod:`quadgym.dynamics.motor`).
    """

    mass_kg: float = 2.677
    gravity_m_s2: float = 9.81
    arm_length_m: float = 0.31
    ixx_kg_m2: float = 0.05527
    iyy_kg_m2: float = 0.05527
    izz_kg_m2: float = 0.10332
    k_f_N_s2: float = 3.159610160717351e-4
    k_m_Nm_s2: float = 9.834895862920147e-6
    j_r_kg_m2: float = 4.3136224e-5
    motor_gain: float = 0.936
    tau_motor_s: float = 0.178
    tau_motor_down_s: float | None = None
    thrust_curve_N: tuple[float, float, float] | None = None
    omega_cmd_min_rad_s: float = 0.0
    omega_cmd_max_rad_s: float = 217.8
    k_t_N_s_m: float = 0.05
    k_r_Nm_s_rad: float = 0.002
    layout: Literal["+", "x", "custom"] = "+"
    rotor_angles_deg: tuple[float, float, float, float] | None = None
    rotor_spin: tuple[int, int, int, int] = (1, -1, 1, -1)
    rotor_radius_m: float = 0.1905
    ground_effect: bool = False
    gyroscopic: bool = True
    translational_drag: bool = True
    rotational_drag: bool = True
    rotor_lag: bool = True
    model: Literal["full", "simplified"] = "full"
    control_hz: float = 50.0
    physics_substeps: int = 1

    def __post_init__(self) -> None:
        positive = (
            "mass_kg",
            "gravity_m_s2",
            "arm_length_m",
            "ixx_kg_m2",
            "iyy_kg_m2",
            "izz_kg_m2",
            "k_f_N_s2",
            "k_m_Nm_s2",
            "motor_gain",
            "tau_motor_s",
            "omega_cmd_max_rad_s",
            "rotor_radius_m",
            "control_hz",
        )
        for name in positive:
            check_number(name, getattr(self, name), gt=0)
        for name in ("j_r_kg_m2", "k_t_N_s_m", "k_r_Nm_s_rad", "omega_cmd_min_rad_s"):
            check_number(name, getattr(self, name), ge=0)
        down = self.tau_motor_down_s
        if down is not None:
            check(
                is_number(down) and down > 0,
                "tau_motor_down_s",
                "a finite number > 0 (or null)",
                down,
            )
        substeps = self.physics_substeps
        check(
            isinstance(substeps, int) and substeps >= 1,
            "physics_substeps",
            "an integer >= 1",
            substeps,
        )
        if self.omega_cmd_min_rad_s >= self.omega_cmd_max_rad_s:
            raise ConfigError(
                f"omega_cmd_min_rad_s ({self.omega_cmd_min_rad_s}) must be below "
                f"omega_cmd_max_rad_s ({self.omega_cmd_max_rad_s})"
            )
        if self.model not in ("full", "simplified"):
            raise ConfigError(f"model must be 'full' or 'simplified', got {self.model!r}")
        self._check_layout()
        self._check_thrust_curve()
        if self.omega_cmd_max_rad_s <= self.omega_hover_cmd_rad_s:
            raise ConfigError(
                f"omega_cmd_max_rad_s ({self.omega_cmd_max_rad_s}) must exceed the hover "
                f"command {self.omega_hover_cmd_rad_s:.2f} rad/s, or the vehicle cannot hover"
            )

    def _check_layout(self) -> None:
        """Layout, angles and spins: four rotors, distinct angles, two spins of each sign."""
        if self.layout not in ("+", "x", "custom"):
            raise ConfigError(f"layout must be '+', 'x' or 'custom', got {self.layout!r}")
        angles = self.rotor_angles_deg
        if self.layout == "custom":
            if angles is None or len(angles) != ROTOR_COUNT:
                raise ConfigError(
                    f"rotor_angles_deg must list {ROTOR_COUNT} arm angles (deg) with layout "
                    f"'custom', got {angles!r}"
                )
            check(all(map(is_number, angles)), "rotor_angles_deg", "finite numbers", angles)
            wrapped = sorted(round(a % 360.0, 9) for a in angles)
            if len(set(wrapped)) != ROTOR_COUNT:
                raise ConfigError(f"rotor_angles_deg must be distinct arms, got {angles!r}")
        elif angles is not None:
            raise ConfigError(
                f"rotor_angles_deg is only read with layout 'custom' (layout is {self.layout!r})"
            )
        spin = self.rotor_spin
        if len(spin) != ROTOR_COUNT or sorted(spin) != [-1, -1, 1, 1]:
            raise ConfigError(
                f"rotor_spin must be {ROTOR_COUNT} signs, two +1 and two -1 (the reaction "
                f"moments cancel at hover), got {spin!r}"
            )
        x, y = self.rotor_positions_m
        if abs(sum(x)) > 1e-9 * self.arm_length_m or abs(sum(y)) > 1e-9 * self.arm_length_m:
            raise ConfigError(
                "rotor_angles_deg must centre the rotors on the centre of mass (hover at equal "
                f"rotor speeds), got {self.rotor_angles_deg!r}"
            )
        if np.linalg.matrix_rank(self.mixer_geometry) < ROTOR_COUNT:
            raise ConfigError(
                "rotor_angles_deg and rotor_spin give a mixer that cannot command thrust, "
                f"roll, pitch and yaw independently: angles {self.rotor_angles_deg!r}, "
                f"spins {spin!r}"
            )

    def _check_thrust_curve(self) -> None:
        """A rising curve from >= 0 that can hover and stays within ``omega_cmd_max``."""
        curve = self.thrust_curve_N
        if curve is None:
            return
        c0, c1, c2 = curve
        if not (all(math.isfinite(c) for c in curve) and c0 >= 0 and c1 >= 0 and c2 >= 0):
            raise ConfigError(
                f"thrust_curve_N must be three finite coefficients >= 0 (c0 + c1 u + c2 u^2, "
                f"N per rotor, rising on [0, 1]), got {curve!r}"
            )
        full, hover = c0 + c1 + c2, self.hover_thrust_N / ROTOR_COUNT
        top = self.k_f_N_s2 * (self.motor_gain * self.omega_cmd_max_rad_s) ** 2
        if not hover < full <= top * (1.0 + 1e-9):
            raise ConfigError(
                f"thrust_curve_N gives {full:.6g} N per rotor at full command: it must exceed "
                f"the hover thrust {hover:.6g} N and not exceed {top:.6g} N, the thrust at "
                "omega_cmd_max_rad_s"
            )

    @cached_property
    def angles_deg(self) -> tuple[float, float, float, float]:
        """Arm angles of rotors 1-4 (deg, from body x towards +y) of the layout."""
        if self.layout == "custom":
            return tuple(float(a) for a in self.rotor_angles_deg)
        return LAYOUT_ANGLES_DEG[self.layout]

    @cached_property
    def rotor_positions_m(self) -> tuple[tuple, tuple]:
        """``(x, y)``: body-frame rotor coordinates (4 each, m), exact zeros on the axes."""
        arm = self.arm_length_m
        if self.layout == "+":
            return (arm, 0.0, -arm, 0.0), (0.0, arm, 0.0, -arm)
        if self.layout == "x":
            d = arm * math.sqrt(0.5)
            return (d, -d, -d, d), (d, d, -d, -d)
        rad = [math.radians(a) for a in self.angles_deg]
        x = tuple(_snap(arm * math.cos(a), arm) for a in rad)
        return x, tuple(_snap(arm * math.sin(a), arm) for a in rad)

    @cached_property
    def mixer_geometry(self) -> np.ndarray:
        """``(4, 4)`` rows ``[1, -y_i, x_i, s_i]`` per rotor column (docs/model.md "Rotor
        layouts")."""
        x, y = self.rotor_positions_m
        roll = [0.0 - v for v in y]  # 0.0 - 0.0 is +0.0: the "+" matrix of seed 5, bit for bit
        return np.array([[1.0] * ROTOR_COUNT, roll, list(x), [float(s) for s in self.rotor_spin]])

    @cached_property
    def hover_thrust_N(self) -> float:
        """Total thrust that balances gravity, ``m g``."""
        return self.mass_kg * self.gravity_m_s2

    @cached_property
    def omega_hover_rad_s(self) -> float:
        """Hover rotor speed ``sqrt(m g / (4 K_f))`` (docs/model.md "Parameters"), any layout."""
        return math.sqrt(self.hover_thrust_N / (ROTOR_COUNT * self.k_f_N_s2))

    @cached_property
    def omega_hover_cmd_rad_s(self) -> float:
        """Hover rotor-speed command ``Omega_hover / motor_gain`` (the lag gain is < 1)."""
        return self.omega_hover_rad_s / self.motor_gain

    @cached_property
    def omega_max_rad_s(self) -> float:
        """Largest steady rotor speed, reached at the largest command."""
        return self.motor_gain * self.omega_cmd_max_rad_s

    @cached_property
    def omega_min_rad_s(self) -> float:
        """Smallest steady rotor speed, reached at the smallest command."""
        return self.motor_gain * self.omega_cmd_min_rad_s

    @cached_property
    def max_thrust_N(self) -> float:
        """Total thrust with all rotors at ``omega_max_rad_s``."""
        return ROTOR_COUNT * self.k_f_N_s2 * self.omega_max_rad_s**2

    def replace(self, **changes) -> QuadrotorParams:
        """``dataclasses.replace`` with validation."""
        return dataclasses.replace(self, **changes)

    @classmethod
    def from_yaml(cls, name: str | os.PathLike = DEFAULT_VEHICLE) -> QuadrotorParams:
        """Load a vehicle file (path, or a name in ``configs/vehicle/``), validating every key.

        A file describes a whole vehicle: the fields of :data:`REQUIRED_FIELDS` must be given
        (the defaults are the iron drone's and would silently mix two vehicles); switches,
        drag, gravity and the rate defaults may be left out.
        """
        path = resolve_config_path(name, "vehicle")
        data = load_yaml(path)
        params = from_dict(cls, data, prefix="vehicle")  # bad values first, then gaps
        missing = [f for f in REQUIRED_FIELDS if f not in data]
        if missing:
            raise ConfigError(
                f"vehicle.{missing[0]} is missing in {path}: a vehicle file must give "
                f"{', '.join(REQUIRED_FIELDS)}"
            )
        return params

    @classmethod
    def default(cls) -> QuadrotorParams:
        """The packaged default vehicle, ``configs/vehicle/iron_drone.yaml``."""
        return cls.from_yaml(DEFAULT_VEHICLE)
