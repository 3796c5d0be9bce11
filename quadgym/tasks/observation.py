"""The observation layout: named terms, their slices and bounds, and a decoder.

An observation is a float32 vector of *terms* (docs/model.md frames; "err" = position minus the
current target, world NED):

| term | names | bound | meaning |
|---|---|---|---|
| err | err_x err_y err_z | 2 max_distance + 10 | position - target, world NED, m |
| vel | vel_x vel_y vel_z | 100 | velocity, world NED, m/s |
| attitude | R00..R22, q0..q3 or sin_phi.. | 1 | R row-major, quaternion (q0 >= 0), Euler sin/cos |
| rates | p q r | 100 | body rates, rad/s (gyro reading in IMU mode) |
| rotors | rotor1..rotor4 | max(1, hover/scale) | (Omega/motor_gain - hover) / (max - hover) cmd |
| acc | acc_x acc_y acc_z | 100 | accelerometer, body, m/s^2 (IMU mode; else ``accelerometer``) |
| prev_action | prev_a1..prev_a4 | 1 | previous (clipped) action |
| next_target | next_x next_y next_z | 2 max_distance + 10 | next waypoint - current, m |
| ref_vel | ref_vx ref_vy ref_vz | 100 | reference velocity r'(t), world NED, m/s (track) |
| ref_acc | ref_ax ref_ay ref_az | 100 | reference acceleration r''(t), m/s^2 (track) |
| lookahead | ahead{k}_x .. | 2 max_distance + 10 | r(t + k dt) - r(t) per k, m (track) |

| err_integral | int_x int_y int_z | error_integral_limit_m_s | integral of err, clipped, m s |
| history | h1_rotor1..h1_a4, h2_.. | rotors bound | rotors, action 1..H steps before now |

With a moving target (the track task) ``vel`` is the velocity relative to it, ``v - r'(t)``.
``observation.accelerometer`` appends ``acc`` (noise-free; ``noise_std.acc`` adds noise) after
the other terms when the IMU mode (which already has it after ``rotors``) is off.

Observations are clipped to the bounds. :meth:`ObservationLayout.decode_state` maps an
observation back to the vehicle state *as the agent sees it* (see there).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple

import numpy as np

from quadgym.config import ConfigError
from quadgym.dynamics import QuadrotorParams
from quadgym.dynamics import state as S
from quadgym.dynamics.frames import velocity_state
from quadgym.tasks.core import quaternion_from_euler, quaternion_to_rotation, rotation_rows

WORLD_TERMS = ("err", "vel", "attitude")
"""The world-frame terms :meth:`ObservationLayout.decode_state` reads (every layout has them
but a body-frame race's)."""

ATTITUDE_NAMES = {
    "rotation_matrix": tuple(f"R{i}{j}" for i in range(3) for j in range(3)),
    "quaternion": ("q0", "q1", "q2", "q3"),
    "euler": ("sin_phi", "cos_phi", "sin_theta", "cos_theta", "sin_psi", "cos_psi"),
}


@dataclass(frozen=True)
class ObsTerm:
    """One named block of the observation with a symmetric bound ``|value| <= high``."""

    name: str
    names: tuple[str, ...]
    high: float


@dataclass(frozen=True)
class ObservationLayout:
    """Terms of the observation in order, plus what :meth:`decode_state` needs.

    Attributes:
        terms: the blocks, in order.
        attitude: ``"rotation_matrix"``, ``"quaternion"`` or ``"euler"``.
        simplified: the vehicle uses the simplified model (state slots 3-8 are Euler rates
            and world velocity, docs/model.md "Rigid body").
        rotor_gain, rotor_offset: ``rotor obs = Omega * rotor_gain - rotor_offset``.
    """

    terms: tuple[ObsTerm, ...]
    attitude: str
    simplified: bool
    rotor_gain: float
    rotor_offset: float

    @classmethod
    def from_config(
        cls, cfg, params: QuadrotorParams, lookahead_steps: tuple[int, ...] | None = None
    ) -> ObservationLayout:
        """The layout of a TaskConfig's observation section for the interface vehicle;
        ``lookahead_steps`` (the track task) adds the reference terms."""
        o = cfg.observation
        far = 2.0 * cfg.termination.max_distance_m + 10.0
        hover_cmd = params.omega_hover_cmd_rad_s
        cmd_scale = params.omega_cmd_max_rad_s - hover_cmd
        terms = [
            ObsTerm("err", ("err_x", "err_y", "err_z"), far),
            ObsTerm("vel", ("vel_x", "vel_y", "vel_z"), 100.0),
            ObsTerm("attitude", ATTITUDE_NAMES[o.attitude], 1.0),
            ObsTerm("rates", ("p", "q", "r"), 100.0),
            # Omega = 0 maps to -hover/scale; Omega_max maps to 1.
            ObsTerm(
                "rotors", ("rotor1", "rotor2", "rotor3", "rotor4"), max(1.0, hover_cmd / cmd_scale)
            ),
        ]
        if o.imu:
            terms.append(ObsTerm("acc", ("acc_x", "acc_y", "acc_z"), 100.0))
        if o.previous_action:
            terms.append(ObsTerm("prev_action", ("prev_a1", "prev_a2", "prev_a3", "prev_a4"), 1.0))
        if o.next_target:
            terms.append(ObsTerm("next_target", ("next_x", "next_y", "next_z"), far))
        if lookahead_steps is not None:
            terms.append(ObsTerm("ref_vel", ("ref_vx", "ref_vy", "ref_vz"), 100.0))
            terms.append(ObsTerm("ref_acc", ("ref_ax", "ref_ay", "ref_az"), 100.0))
            if lookahead_steps:
                names = tuple(f"ahead{k}_{c}" for k in lookahead_steps for c in "xyz")
                terms.append(ObsTerm("lookahead", names, far))
        if o.history_steps:
            names = tuple(
                f"h{k}_{n}"
                for k in range(1, o.history_steps + 1)
                for n in ("rotor1", "rotor2", "rotor3", "rotor4", "a1", "a2", "a3", "a4")
            )
            terms.append(ObsTerm("history", names, max(1.0, hover_cmd / cmd_scale)))
        if o.error_integral:
            terms.append(
                ObsTerm("err_integral", ("int_x", "int_y", "int_z"), o.error_integral_limit_m_s)
            )
        if o.accelerometer and not o.imu:
            terms.append(ObsTerm("acc", ("acc_x", "acc_y", "acc_z"), 100.0))
        return cls(
            terms=tuple(terms),
            attitude=o.attitude,
            simplified=params.model == "simplified",
            rotor_gain=1.0 / (params.motor_gain * cmd_scale),
            rotor_offset=hover_cmd / cmd_scale,
        )

    def with_terms(self, *terms: ObsTerm) -> ObservationLayout:
        """This layout with a task's own terms appended (their rows come in ``ObsInputs.own``)."""
        taken = [t.name for t in terms if t.name in self.slices or t.name in TERM_VALUES]
        if taken:
            raise ValueError(f"observation terms {taken} exist already")
        return dataclasses.replace(self, terms=(*self.terms, *terms))

    @cached_property
    def names(self) -> list[str]:
        """Name of every entry, in order."""
        return [n for t in self.terms for n in t.names]

    @property
    def dim(self) -> int:
        """Observation size D."""
        return len(self.names)

    @cached_property
    def slices(self) -> dict[str, slice]:
        """Term name -> slice of the observation vector."""
        out, i = {}, 0
        for t in self.terms:
            out[t.name] = slice(i, i + len(t.names))
            i += len(t.names)
        return out

    @cached_property
    def high(self) -> np.ndarray:
        """Upper bounds ``(D,)`` float32 (the lower bounds are ``-high``)."""
        return np.array([t.high for t in self.terms for _ in t.names]).astype(np.float32)

    @cached_property
    def low(self) -> np.ndarray:
        """Lower bounds ``(D,)`` float32."""
        return -self.high

    def index(self, name: str) -> int:
        """Position of entry ``name`` (e.g. ``"rotor1"``)."""
        return self.names.index(name)

    def decode_state(self, obs) -> np.ndarray:
        """The vehicle state ``(N, 16)`` float64 as the agent sees it, relative to the target.

        From observations ``(N, D)`` (or ``(D,)``): position = the observed error (the target
        at the origin); Euler angles from the attitude term (rotation matrix, quaternion or
        sin/cos; the Z-Y-X angles of docs/model.md, psi in [-pi, pi]); body velocity
        ``[u v w] = R^T v_world`` with R the observed attitude (the simplified model keeps
        world velocity in those slots); body rates as observed (the gyro in IMU mode); rotor
        speeds in rad/s by inverting the rotor normalization. With the IMU off it equals the
        true state relative to the target up to float32 rounding (and clipping at the bounds).
        """
        obs = np.asarray(obs, dtype=np.float64)
        single = obs.ndim == 1
        obs = np.atleast_2d(obs)
        if obs.shape[1] != self.dim:
            raise ValueError(f"observations must have {self.dim} entries, got {obs.shape[1]}")
        sl = self.slices
        missing = [t for t in WORLD_TERMS if t not in sl]
        if missing:
            raise ValueError(
                f"this observation has no {'/'.join(missing)} term (a race with "
                "race.observation_frame=body observes no world frame): no state to decode"
            )
        att = obs[:, sl["attitude"]].T
        if self.attitude == "euler":
            euler = [np.arctan2(att[2 * k], att[2 * k + 1]) for k in range(3)]
            rot = rotation_rows(euler)
        else:
            rot = quaternion_to_rotation(*att) if self.attitude == "quaternion" else tuple(att)
            euler = [
                np.arctan2(rot[7], rot[8]),
                -np.arcsin(np.clip(rot[6], -1.0, 1.0)),
                np.arctan2(rot[3], rot[0]),
            ]
        vel = obs[:, sl["vel"]].T
        if "ref_vel" in sl:  # vel is relative to the moving reference: add r'(t) back
            vel = vel + obs[:, sl["ref_vel"]].T
        vel = velocity_state(vel, rot, self.simplified)
        state = np.empty((obs.shape[0], S.STATE_DIM))
        state[:, S.EULER] = np.stack(euler, axis=1)
        state[:, S.BODY_RATES] = obs[:, sl["rates"]]
        state[:, S.BODY_VELOCITY] = np.stack(vel, axis=1)
        state[:, S.POSITION] = obs[:, sl["err"]]
        state[:, S.ROTORS] = (obs[:, sl["rotors"]] + self.rotor_offset) / self.rotor_gain
        return state[0] if single else state

    def decode_reference(self, obs) -> dict[str, np.ndarray]:
        """What a feedforward controller needs of the reference, from observations ``(N, D)``.

        Returns ``velocity`` r'(t) ``(N, 3)`` m/s, ``accel`` r''(t) ``(N, 3)`` m/s^2 (world
        NED) and ``lookahead`` ``(N, L, 3)`` m (r(t + k dt) - r(t) per lookahead step k). For
        a layout without reference terms (hover, waypoint) the target is at rest: zeros,
        ``L = 0``.
        """
        obs = np.atleast_2d(np.asarray(obs, dtype=np.float64))
        if obs.shape[1] != self.dim:
            raise ValueError(f"observations must have {self.dim} entries, got {obs.shape[1]}")
        sl, n = self.slices, obs.shape[0]
        if "ref_vel" not in sl:
            return {
                "velocity": np.zeros((n, 3)),
                "accel": np.zeros((n, 3)),
                "lookahead": np.zeros((n, 0, 3)),
            }
        ahead = obs[:, sl["lookahead"]] if "lookahead" in sl else np.zeros((n, 0))
        return {
            "velocity": obs[:, sl["ref_vel"]].copy(),
            "accel": obs[:, sl["ref_acc"]].copy(),
            "lookahead": ahead.reshape(n, -1, 3),
        }


Block = np.ndarray | Sequence[np.ndarray]
"""A ``(k, N)`` block of an observation term: an array, or a sequence of k ``(N,)`` rows."""


class ObsInputs(NamedTuple):
    """What the observation terms are made of (:data:`Block` values).

    ``euler``/``rot``/``rates`` are what the agent's attitude and rate sensing report (the
    filter estimate and gyro in IMU mode, else the truth); ``rot`` (the 9 entries of R) may be
    None (then built from ``euler`` when a term needs it).
    """

    x: np.ndarray
    err: Block
    vel: Block
    euler: Block
    rot: Block | None
    rates: Block
    acc: Block | None
    prev_action: Block
    next_rel: Block | None
    ref_vel: Block | None = None
    ref_acc: Block | None = None
    lookahead: Block | None = None
    err_integral: Block | None = None
    history: Block | None = None
    own: dict | None = None  # a task's own terms: name -> Block (``ObservationLayout.with_terms``)


def _attitude(layout: ObservationLayout, o: ObsInputs):
    if layout.attitude == "rotation_matrix":
        return o.rot if o.rot is not None else rotation_rows(o.euler)
    if layout.attitude == "quaternion":
        return quaternion_from_euler(*o.euler)
    sin, cos = np.sin(o.euler), np.cos(o.euler)
    return [sin[0], cos[0], sin[1], cos[1], sin[2], cos[2]]


def rotor_entries(layout: ObservationLayout, x: np.ndarray) -> np.ndarray:
    """The ``rotors`` entries ``(4, N)`` of states ``x`` ``(16, N)``."""
    return x[S.ROTORS] * layout.rotor_gain - layout.rotor_offset


TERM_VALUES = {
    "err": lambda layout, o: o.err,
    "vel": lambda layout, o: o.vel,
    "attitude": _attitude,
    "rates": lambda layout, o: o.rates,
    "rotors": lambda layout, o: rotor_entries(layout, o.x),
    "acc": lambda layout, o: o.acc,
    "prev_action": lambda layout, o: o.prev_action,
    "next_target": lambda layout, o: o.next_rel,
    "ref_vel": lambda layout, o: o.ref_vel,
    "ref_acc": lambda layout, o: o.ref_acc,
    "lookahead": lambda layout, o: o.lookahead,
    "err_integral": lambda layout, o: o.err_integral,
    "history": lambda layout, o: o.history,
}
"""Term name -> ``f(layout, inputs)`` giving its ``(k, N)`` block (add a term: one entry here
and one ObsTerm in :meth:`ObservationLayout.from_config`)."""


def observation_entries(layout: ObservationLayout, inputs: ObsInputs) -> np.ndarray:
    """All entries of the observation ``(D, N)`` float64, in layout order (unclipped)."""
    blocks = []
    for term in layout.terms:
        value = TERM_VALUES.get(term.name)
        blocks.append(inputs.own[term.name] if value is None else value(layout, inputs))
    return np.concatenate(blocks)


def integrate_error(integral: np.ndarray, err: np.ndarray, dist, cfg, dt: float) -> np.ndarray:
    """One step of the ``err_integral`` term ``(3, N)``: ``clip(I + dt e, +-limit)``, with
    ``e`` counted only while ``dist < error_integral_radius_m`` when that is > 0."""
    lim, radius = cfg.error_integral_limit_m_s, cfg.error_integral_radius_m
    if radius > 0:  # conditional integration (a bool factor: 1 or 0)
        err = err * (dist < radius)
    return np.minimum(np.maximum(integral + dt * err, -lim), lim)


def noise_std(noise: dict, layout: ObservationLayout) -> list | None:
    """Per-entry noise std of ``observation.noise_std`` ({term: std}); None when all zero."""
    unknown = sorted(set(noise) - set(layout.slices))
    if unknown:
        raise ConfigError(
            f"observation.noise_std: unknown term {unknown[0]!r}; allowed: {list(layout.slices)}"
        )
    if not any(noise.values()):
        return None
    return [float(noise.get(t.name, 0.0)) for t in layout.terms for _ in t.names]
