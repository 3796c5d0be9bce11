"""Downwash: the wake of a drone pushes down on any drone below it (fleets; docs/fleets.md).

The time-averaged wake below a hovering quadrotor is modelled as a round turbulent jet, as
Bauersfeld et al. measured it ("Robotics meets Fluid Dynamics: A Characterization of the
Induced Airflow below a Quadrotor as a Turbulent Jet", IEEE RA-L 2025, arXiv:2403.13321:
the flow of all rotors merges into one jet a few drone sizes below the vehicle):

- Source (momentum theory, Leishman, *Principles of Helicopter Aerodynamics*, 2006, ch. 2):
  a thrust ``T`` over the total disk area ``A = n pi r^2`` induces ``v_h = sqrt(T / (2 rho A))``;
  the far wake moves at ``U_j = 2 v_h`` through the contracted area ``A / 2``, diameter
  ``d_j = sqrt(2 A / pi)``, so its momentum flux ``rho U_j^2 A / 2`` is exactly ``T``.
- Self-similar round jet (Pope, *Turbulent Flows*, 2000, sec. 5.1, eqs. 5.6-5.10, constants of
  Hussein, Capp & George 1994, J. Fluid Mech. 258, LDA; Pope Table 5.1): centreline speed
  ``U_c = B U_j d_j / (dz - z_0)`` with ``B = 5.8``, half-width ``r_1/2 = S (dz - z_0)`` with
  ``S = 0.094``, profile ``U = U_c exp(-ln 2 (r / r_1/2)^2)``. The virtual origin
  ``z_0 = -B d_j`` makes ``U_c = U_j`` at the rotor plane, so the near field never exceeds the
  momentum-theory wake speed and there is no singularity (a modelling choice of this module).
- Load on the drone below: the wake's dynamic pressure on its rotor disks,
  ``F = 1/2 rho C_d A U^2`` downward, ``C_d`` ~ 1 for a disk normal to the flow (Hoerner,
  *Fluid-Dynamic Drag*, 1965, ch. 3). The wake is taken straight down (world +z, NED), as in
  gym-pybullet-drones' ``BaseAviary._downwash`` (Panerati et al., IROS 2021), whose
  Crazyflie-only fit (constants in metres and newtons of one vehicle) this model replaces
  because it does not scale to other vehicles. Loads of several drones above add up.

Everything is batched over N envs x K drones: positions ``(N, K, 3)``, thrusts ``(N, K)``.
The Gaussian is cut to exactly zero beyond ``cutoff_half_widths`` half-widths, so a drone
beside the wake (or level with the other drone) feels nothing at all.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from quadgym.config import ConfigError
from quadgym.dynamics.frames import body_components
from quadgym.fleet.pairs import pair_incidence, pair_indices

JET_DECAY_B = 5.8  # Hussein, Capp & George 1994, LDA (Pope 2000, Table 5.1)
JET_SPREAD_S = 0.094  # same source: r_1/2 = S (x - x_0)
_LN2 = math.log(2.0)


@dataclass(frozen=True)
class DownwashConfig:
    """The wake model's parameters (YAML section ``downwash``; keys are these field names).

    ``rotor_radius_m`` defaults to a 10-inch propeller (0.127 m), the size that fits the
    iron drone's 0.31 m arms; set it for other vehicles.
    """

    enabled: bool = True
    rotor_radius_m: float = 0.127
    num_rotors: int = 4
    air_density_kg_m3: float = 1.225  # ISA sea level
    drag_coefficient: float = 1.0
    cutoff_half_widths: float = 3.0

    def __post_init__(self) -> None:
        positive = ("rotor_radius_m", "air_density_kg_m3", "drag_coefficient", "cutoff_half_widths")
        for key in positive:
            value = getattr(self, key)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ConfigError(f"downwash.{key} must be a finite number > 0, got {value!r}")
        if isinstance(self.num_rotors, bool) or not (
            isinstance(self.num_rotors, int) and self.num_rotors >= 1
        ):
            raise ConfigError(
                f"downwash.num_rotors must be an integer >= 1, got {self.num_rotors!r}"
            )

    @property
    def disk_area_m2(self) -> float:
        """Total rotor disk area ``A = n pi r^2``."""
        return self.num_rotors * math.pi * self.rotor_radius_m**2

    @property
    def jet_diameter_m(self) -> float:
        """Diameter of the contracted far wake, ``d_j = sqrt(2 A / pi)``."""
        return math.sqrt(2.0 * self.disk_area_m2 / math.pi)


def wake_speed(dz_m, r_m, thrust_N, cfg: DownwashConfig) -> np.ndarray:
    """Downward air speed (m/s) at ``dz_m`` below and ``r_m`` beside a drone of thrust ``T``.

    Zero where ``dz_m <= 0`` (level with or above the source) or beyond the cutoff radius.
    Arrays broadcast together.
    """
    dz = np.asarray(dz_m, dtype=np.float64)
    thrust = np.maximum(np.asarray(thrust_N, dtype=np.float64), 0.0)
    u_jet = np.sqrt(2.0 * thrust / (cfg.air_density_kg_m3 * cfg.disk_area_m2))
    distance = np.maximum(dz, 0.0) + JET_DECAY_B * cfg.jet_diameter_m  # dz - z_0, > 0
    u_centre = u_jet * (JET_DECAY_B * cfg.jet_diameter_m) / distance
    eta = np.asarray(r_m, dtype=np.float64) / (JET_SPREAD_S * distance)
    inside = (dz > 0.0) & (eta < cfg.cutoff_half_widths)
    return np.where(inside, u_centre * np.exp(-_LN2 * eta * eta), 0.0)


def downwash_force_world(position_world_m, thrust_N, cfg: DownwashConfig) -> np.ndarray:
    """World-frame (NED) force ``(N, K, 3)`` on every drone from the wakes of all drones above.

    Args:
        position_world_m: ``(N, K, 3)`` NED positions (z down, so "above" is smaller z).
        thrust_N: ``(N, K)`` each drone's current total rotor thrust (its wake's source).
        cfg: the wake model; with ``enabled`` false the force is exactly zero.
    """
    pos = np.asarray(position_world_m, dtype=np.float64)
    if pos.ndim != 3 or pos.shape[-1] != 3:
        raise ValueError(f"position_world_m must have shape (N, K, 3), got {pos.shape}")
    thrust = np.asarray(thrust_N, dtype=np.float64)
    if thrust.shape != pos.shape[:2]:
        raise ValueError(f"thrust_N must have shape {pos.shape[:2]}, got {thrust.shape}")
    force = np.zeros_like(pos)
    k = pos.shape[1]
    if not cfg.enabled or k < 2:
        return force
    # Each unordered pair (i, j), i < j: the lower drone (larger NED z) is in the upper's wake.
    ii, jj = pair_indices(k)
    dz = pos[:, jj, 2] - pos[:, ii, 2]  # > 0: j is below i
    r = np.hypot(pos[:, jj, 0] - pos[:, ii, 0], pos[:, jj, 1] - pos[:, ii, 1])
    j_below = dz > 0.0
    source = np.where(j_below, thrust[:, ii], thrust[:, jj])
    u = wake_speed(np.abs(dz), r, source, cfg)
    load = 0.5 * cfg.air_density_kg_m3 * cfg.drag_coefficient * cfg.disk_area_m2 * u * u
    # Scatter each pair's load onto its lower drone: (N, P) @ (P, K) one-hot incidences.
    on_j = np.where(j_below, load, 0.0)
    on_i = load - on_j
    first, second = pair_incidence(k)
    force[..., 2] = on_j @ second + on_i @ first
    return force


def body_disturbance(force_world, rot) -> list:
    """Disturbance d (6 components, docs/model.md "Rigid body"): ``R^T f`` and no torque.

    ``force_world`` is 3 world components and ``rot`` the 9 row-major components of the
    body-to-world R (:func:`quadgym.dynamics.model.rotation_terms`), each a float or an
    ``(M,)`` row, like :func:`quadgym.disturbances.wind.wind_disturbance`; add it to the
    wind's d component by component.
    """
    zero = force_world[0] - force_world[0]
    return [
        *body_components(rot, force_world),
        zero,
        zero,
        zero,
    ]
