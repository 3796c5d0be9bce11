"""Body-to-world rotation and world velocity of ``(16, N)`` states, once per step.

The formulas are written once over *components* (a float or an ``(N,)`` row): R = Rz(psi)
Ry(theta) Rx(phi) (docs/model.md "Frames", :func:`~quadgym.dynamics.model.rotation_terms`) and
``v_world = R [u v w]``. :func:`frame_rows` evaluates them on NumPy rows, or with N = 1 on
Python floats (``math.sin``/``cos`` are bit-identical to NumPy's, :mod:`quadgym.dynamics.ops`),
which skips NumPy's per-call overhead on one-element rows, as the N = 1 physics kernel does.
"""

from __future__ import annotations

import math

import numpy as np

from quadgym.dynamics import state as S
from quadgym.dynamics.model import rotation_terms


def rotation_rows(euler) -> tuple:
    """Body-to-world R = Rz(psi) Ry(theta) Rx(phi) (docs/model.md "Frames") of the Euler angles
    ``euler`` ``(3, ...)``: its 9 row-major entries, each shaped like one angle."""
    sin, cos = np.sin(euler), np.cos(euler)
    return rotation_terms(sin[0], cos[0], sin[1], cos[1], sin[2], cos[2])


def velocity_world(x, rot, simplified: bool) -> list:
    """World-frame (NED) velocity, 3 components: ``R [u v w]``, or the state (simplified).

    ``x``: the state ``(16, N)`` (or its 16 floats); ``rot``: the 9 entries of R, alike."""
    u, v, w = x[S.U], x[S.V], x[S.W]
    if simplified:
        return [u, v, w]
    return [
        rot[0] * u + rot[1] * v + rot[2] * w,
        rot[3] * u + rot[4] * v + rot[5] * w,
        rot[6] * u + rot[7] * v + rot[8] * w,
    ]


def body_components(rot, v) -> list:
    """``R^T v``: world vector ``v`` (3 components) in the body frame, 3 components; ``rot``
    the 9 row-major entries of the body-to-world R, each a float or a row, like ``v``'s."""
    return [
        rot[0] * v[0] + rot[3] * v[1] + rot[6] * v[2],
        rot[1] * v[0] + rot[4] * v[1] + rot[7] * v[2],
        rot[2] * v[0] + rot[5] * v[1] + rot[8] * v[2],
    ]


def velocity_state(velocity_world, rot, simplified: bool) -> list:
    """The inverse of :func:`velocity_world`: what the state's velocity slots hold for a
    world velocity, ``[u v w] = R^T v``, or the world velocity itself (simplified)."""
    return list(velocity_world) if simplified else body_components(rot, velocity_world)


def frame_rows(x: np.ndarray, simplified: bool) -> tuple:
    """``(the 9 entries of R, the 3 of the world velocity)`` of states ``x`` ``(16, N)``:
    blocks of ``(N,)`` rows (each indexable, ``rot[8]`` is a row).

    With N = 1 they are computed on Python floats and returned as ``(9, 1)`` and ``(3, 1)``
    arrays, the same numbers; a state that overflows ``math`` (``sin(inf)``) takes the array
    path, which NumPy answers with NaN as before.
    """
    if x.shape[1] == 1:
        try:
            return _frame_rows_one(x, simplified)
        except (ValueError, OverflowError):
            pass
    rot = rotation_rows(x[S.EULER])
    return rot, velocity_world(x, rot, simplified)


def _frame_rows_one(x: np.ndarray, simplified: bool) -> tuple:
    """:func:`frame_rows` of one vehicle on Python floats."""
    s = x[: S.W + 1, 0].tolist()
    phi, theta, psi = s[S.PHI], s[S.THETA], s[S.PSI]
    sin, cos = math.sin, math.cos
    rot = rotation_terms(sin(phi), cos(phi), sin(theta), cos(theta), sin(psi), cos(psi))
    rows = np.array((*rot, *velocity_world(s, rot, simplified)))[:, None]
    return rows[:9], rows[9:]
