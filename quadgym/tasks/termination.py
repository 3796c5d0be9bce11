"""How an episode ends: terminal reasons and their codes, crashes, the end-of-episode info.

Every task shares the common reasons (codes 1..5, 0 = still flying) and appends its own
(``reasons``, set in ``own_terminal``); a reason that is not one of ``success_reasons`` is a
crash (reward ``crash``, the ``crash`` metric). :class:`Termination` is the part of
:class:`~quadgym.tasks.base.Task` that holds this, over ``(N,)`` arrays.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from quadgym.dynamics import state as S
from quadgym.dynamics.frames import rotation_rows
from quadgym.tasks.config import TaskConfig
from quadgym.tasks.state import TaskState

FLYING = 0
COMMON_REASONS = ("ground", "flipped", "out_of_bounds", "nonfinite", "completed")
"""Terminal reasons of every task (codes 1..5; 0 = still flying); a task appends its own."""
GROUND, FLIPPED, OUT_OF_BOUNDS, NONFINITE, COMPLETED = range(1, 6)


class Termination:
    """Terminal codes, crash classification and end-of-episode info of a task.

    A base of :class:`~quadgym.tasks.base.Task` (which sets ``max_steps`` and
    ``num_targets``); a subclass adds its own reasons with ``reasons`` and ``own_terminal``,
    its success rule with ``success`` and its own end-of-episode info with ``episode_info``.
    """

    reasons: tuple[str, ...] = ()  # terminal reasons of its own, after COMMON_REASONS
    success_reasons: tuple[str, ...] = ("completed",)  # terminations that are not crashes
    max_steps: int
    num_targets: int

    def _build_termination(self, cfg: TaskConfig) -> None:
        """The limits of ``cfg.termination`` and the tables of the reasons."""
        t = cfg.termination
        self.limits = SimpleNamespace(  # (1,) arrays: compared faster than Python floats
            max_distance_m=np.array([t.max_distance_m]),
            ground_z_m=np.array([t.ground_z_m]),
            cos_max_tilt=np.array([np.cos(t.max_tilt_rad)]),
        )
        self.reason_names = ("", *COMMON_REASONS, *self.reasons)
        self.codes = {name: i for i, name in enumerate(self.reason_names) if name}
        self._end_names = np.array(("time_limit", *self.reason_names[1:]), dtype=object)
        crash = [bool(name) and name not in self.success_reasons for name in self.reason_names]
        self._crash_table = np.array(crash)

    # ------------------------------------------------------------ hooks for subclasses
    def own_terminal(self, s: TaskState, rot, code: np.ndarray) -> np.ndarray:
        """Set the task's own terminal reasons (``self.codes[name]``) in ``code``."""
        return code

    def success(self, state: TaskState, code: np.ndarray, terminated: np.ndarray) -> np.ndarray:
        """``is_success`` ``(N,)`` of the envs if their episodes ended at ``state``."""
        raise NotImplementedError

    def episode_info(self, state: TaskState, done: np.ndarray) -> dict:
        """Extra end-of-episode info of the task, ``key -> (N,)`` (valid where ``done``)."""
        return {}

    # ------------------------------------------------------------ pure functions
    def terminal(self, state: TaskState) -> np.ndarray:
        """Termination reason code ``(N,)`` int64 after a step (``reason_names``; 0 = flying)."""
        return self._code(state, rotation_rows(state.x[S.EULER]))

    def crashed(self, code: np.ndarray) -> np.ndarray:
        """Whether each code is a crash: a termination that is not a success reason."""
        return self._crash_table[code]

    def info(self, state: TaskState, code=None, done=None) -> dict:
        """End-of-episode info of the envs in ``done`` (Gymnasium's ``_key`` mask layout).

        ``code`` defaults to :meth:`terminal` of ``state``; ``done`` to terminated or at the
        config's time limit (the env passes both: it may have a shorter limit).
        """
        if code is None:
            code = self.terminal(state)
        terminated = code != FLYING
        if done is None:
            done = terminated | (state.steps >= self.max_steps)
        dist = state.distance_m
        values = {
            "reason": np.where(done, self._end_names[code], ""),
            "is_success": self.success(state, code, terminated) & done,
            "final_error_m": np.where(done, dist, 0.0),
        }
        for key, value in self.episode_info(state, done).items():
            values[key] = np.where(done, value, 0.0)
        out = {}
        for key, value in values.items():
            out[key] = value
            out[f"_{key}"] = done.copy()
        return out

    def _code(self, s: TaskState, rot) -> np.ndarray:
        """Termination codes: the common reasons, then the task's own (``rot``: the 9 entries
        of R of ``s``, :func:`~quadgym.dynamics.frames.frame_rows`)."""
        lim = self.limits
        code = np.zeros(s.num_envs, dtype=np.int64)
        code[s.distance_m > lim.max_distance_m] = OUT_OF_BOUNDS
        code[rot[8] < lim.cos_max_tilt] = FLIPPED  # R22 = cos(phi) cos(theta)
        code[s.x[S.Z] > lim.ground_z_m] = GROUND
        if s.nonfinite is not None:
            code[s.nonfinite] = NONFINITE
        code[(s.target_index >= self.num_targets) & (code == FLYING)] = COMPLETED
        return self.own_terminal(s, rot, code)
