"""Shared check of the task core's invariant: fused step = pure functions = float path."""

from __future__ import annotations

import numpy as np

from quadgym.tasks.paths import pack, unpack


def check_fused_step(core, state, a: np.ndarray, fields: tuple[str, ...]):
    """One step of action ``a`` (4, 1) from ``state`` (N = 1) three ways: ``step`` must equal
    ``transition`` + ``observation`` + ``reward`` + ``terminal``, and ``step_scalar`` (the float
    path) must give the same observation, reward, code and state ``fields``. Returns the
    fused step and the next state of the pure functions."""
    fused = core.step(state, a, np.random.default_rng(7))
    nxt = core.transition(state, a, np.random.default_rng(7))
    np.testing.assert_array_equal(core.observation(nxt), fused.observation)
    np.testing.assert_array_equal(core.reward(state, a, nxt), fused.reward)
    np.testing.assert_array_equal(core.terminal(nxt), fused.code)
    scalar = core.step_scalar(unpack(state), a[:, 0].tolist(), np.random.default_rng(7))
    np.testing.assert_array_equal(scalar.observation, fused.observation)
    assert scalar.reward == fused.reward[0] and scalar.code == fused.code[0]
    packed = pack(scalar.state)
    for name in fields:
        np.testing.assert_array_equal(getattr(packed, name), getattr(fused.state, name))
    return fused, nxt
