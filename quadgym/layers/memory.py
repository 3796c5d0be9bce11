"""Observation memories: the error integral and the rotor/action history (any task).

``observation.error_integral``: the clipped integral of the position error to the target
flown toward (``TaskState.err_integral``, m s; conditional integration near the target with
``error_integral_radius_m``). ``observation.history_steps`` = H: the rotor entries and actions
of the H steps before the current ones (``TaskState.history`` ``(H, 8, N)``, newest first).
"""

from __future__ import annotations

import numpy as np

from quadgym.tasks.config import TaskConfig
from quadgym.tasks.core import push
from quadgym.tasks.observation import ObservationLayout, integrate_error, rotor_entries


class ErrorIntegral:
    """The ``err_integral`` observation term's state."""

    def __init__(self, cfg: TaskConfig) -> None:
        self.cfg, self.dt = cfg.observation, cfg.dt

    @classmethod
    def build(cls, cfg: TaskConfig) -> ErrorIntegral | None:
        """The layer, or None when ``observation.error_integral`` is off."""
        return cls(cfg) if cfg.observation.error_integral else None

    @staticmethod
    def initial(n: int) -> dict:
        """Zero at reset."""
        return {"err_integral": np.zeros((3, n))}

    def advance(self, integral: np.ndarray, err: np.ndarray, dist: np.ndarray) -> dict:
        """One step of the integral of ``err`` ``(3, N)``."""
        return {"err_integral": integrate_error(integral, err, dist, self.cfg, self.dt)}


class History:
    """The ``history`` observation term's state."""

    def __init__(self, cfg: TaskConfig, layout: ObservationLayout) -> None:
        self.steps, self.layout = cfg.observation.history_steps, layout

    @classmethod
    def build(cls, cfg: TaskConfig, layout: ObservationLayout) -> History | None:
        """The layer, or None when ``observation.history_steps`` is 0."""
        return cls(cfg, layout) if cfg.observation.history_steps else None

    def initial(self, x: np.ndarray) -> dict:
        """The start's rotor entries and zero actions, repeated."""
        entry = np.concatenate([rotor_entries(self.layout, x), np.zeros((4, x.shape[1]))])
        return {"history": np.repeat(entry[None], self.steps, axis=0)}

    def advance(self, history: np.ndarray, x_before: np.ndarray, prev_action) -> dict:
        """Push the step before this one: its rotors and its previous action."""
        entry = np.concatenate([rotor_entries(self.layout, x_before), prev_action])
        return {"history": push(history, entry)}
