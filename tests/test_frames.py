"""quadgym.dynamics.frames: R and the world velocity, on NumPy rows and (N = 1) Python floats.

Two paths, one set of numbers: the N = 1 float path equals the array path bit for bit, and
both equal R built from elementary rotations times the body velocity to rounding.
"""

from __future__ import annotations

import numpy as np
import pytest

from quadgym.dynamics import state as S
from quadgym.dynamics.frames import frame_rows


def _states(n: int) -> np.ndarray:
    """``(16, n)`` states with angles beyond +-pi and velocities of a few m/s."""
    return np.random.default_rng(4).normal(size=(16, n)) * 2.5


def _elementary(phi: float, theta: float, psi: float) -> np.ndarray:
    c, s = np.cos, np.sin
    rx = np.array([[1, 0, 0], [0, c(phi), -s(phi)], [0, s(phi), c(phi)]])
    ry = np.array([[c(theta), 0, s(theta)], [0, 1, 0], [-s(theta), 0, c(theta)]])
    rz = np.array([[c(psi), -s(psi), 0], [s(psi), c(psi), 0], [0, 0, 1]])
    return rz @ ry @ rx


@pytest.mark.parametrize("simplified", [False, True])
def test_one_vehicle_on_floats_equals_the_array_path_bit_for_bit(simplified):
    x = _states(9)
    rot, vel = frame_rows(x, simplified)
    for i in range(x.shape[1]):
        rot_i, vel_i = frame_rows(x[:, i : i + 1].copy(), simplified)
        assert isinstance(rot_i, np.ndarray) and rot_i.shape == (9, 1)  # the float path
        assert np.array_equal(rot_i[:, 0], np.array(rot)[:, i])
        assert np.array_equal(vel_i[:, 0], np.array(vel)[:, i])


def test_the_rows_are_r_times_the_body_velocity():
    x = _states(5)
    rot, vel = frame_rows(x, simplified=False)
    for i in range(x.shape[1]):
        r = _elementary(*x[S.EULER, i])
        np.testing.assert_allclose(np.array(rot)[:, i], r.ravel(), rtol=0, atol=1e-15)
        want = r @ x[S.BODY_VELOCITY, i]
        np.testing.assert_allclose(np.array(vel)[:, i], want, rtol=0, atol=1e-14)
    # the simplified model keeps the world velocity in the state
    assert np.array_equal(np.array(frame_rows(x, simplified=True)[1]), x[S.BODY_VELOCITY])


def test_an_infinite_angle_gives_nan_rows_as_the_array_path_does():
    x = _states(1)
    x[S.PHI, 0] = np.inf  # math.sin(inf) raises: the array path answers
    with np.errstate(invalid="ignore"):
        rot, vel = frame_rows(x, simplified=False)
    assert np.isfinite(rot[0]).all()  # cos(theta) cos(psi): phi is not in it
    assert np.isnan(rot[7]).all() and np.isnan(vel[0]).all()
