"""The reward of a step: the weighted terms of :class:`~quadgym.tasks.config.RewardConfig`
(env docstring "Rewards"), over ``(N,)`` rows.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np

from quadgym.dynamics import state as S
from quadgym.tasks.config import RewardConfig
from quadgym.tasks.core import current_target, norm3

# (1,) arrays, as the weights below: the same numbers as the Python floats, fewer conversions
_PI = np.array([math.pi])
_TWO_PI = np.array([2.0 * math.pi])
_ONE, _MINUS_ONE = np.array([1.0]), np.array([-1.0])


class StepReward:
    """The per-step reward of ``RewardConfig`` ``w``; ``waypoints``: pay ``w.waypoint`` per
    target reached (a task with waypoints).

    The weights are kept as ``(1,)`` arrays: NumPy multiplies a row by one of those faster
    than by a Python float (no scalar conversion per call), with the same numbers.
    """

    def __init__(self, w: RewardConfig, waypoints: bool) -> None:
        weights = {name: np.array([value]) for name, value in vars(w).items()}
        weights["precision_rate_1_m"] = np.array([-1.0 / w.precision_scale_m])
        self.w = SimpleNamespace(**weights)
        self.waypoints = waypoints
        self.progress = w.progress > 0  # off: no term, so no extra work per step

    def __call__(self, s, a, nxt, rot, vel, crashed) -> np.ndarray:
        """Reward ``(N,)`` of the step ``s`` -> ``nxt`` under clipped action ``a`` ``(4, N)``;
        ``rot`` the 9 rotation entries and ``vel`` the 3 world velocity components of ``nxt``
        (rows); ``crashed`` ``(N,)`` bool: the step ended in a crash."""
        w, x, dist = self.w, nxt.x, nxt.distance_m
        tilt = np.arccos(np.minimum(np.maximum(rot[8], _MINUS_ONE), _ONE))  # R22 = cos(tilt)
        yaw_err = (x[S.PSI] + _PI) % _TWO_PI - _PI
        rates = x[S.BODY_RATES]
        da = a - s.prev_action
        r = (
            w.alive
            - w.position * dist
            + w.precision * np.exp(dist * w.precision_rate_1_m)
            - w.velocity * norm3(vel)
            - w.attitude * tilt
            - w.yaw * np.abs(yaw_err)
            - w.body_rate * np.sqrt((rates * rates).sum(axis=0))
            - w.action * (a * a).sum(axis=0)
            - w.action_rate * (da * da).sum(axis=0)
            - w.crash * crashed
        )
        if self.waypoints:
            r = r + w.waypoint * (nxt.target_index - s.target_index)
        if self.progress:  # both distances to the target of this step (nxt.distance_m's)
            k = s.targets.shape[0]
            before = norm3(s.x[S.POSITION] - current_target(s.targets, s.target_index, k))
            r = r + w.progress * (before - dist)
        return r


__all__ = ["StepReward"]
