"""Whether a running env can switch from one task core to another (curricula).

:meth:`quadgym.envs.QuadVectorEnv.set_task_config` keeps the env's state and spaces, so the
new :class:`~quadgym.tasks.base.Task` must take the old one's states and show the same
observation space: :func:`interface_changes` lists what would break that.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from quadgym.tasks.state import structure


def _named_changes(what: str, old: Sequence[str], new: Sequence[str]) -> str:
    gone, added = [n for n in old if n not in new], [n for n in new if n not in old]
    parts = [*([f"without {gone}"] if gone else []), *([f"with {added}"] if added else [])]
    return f"{what}: {', '.join(parts) if parts else 'reordered'}"


def interface_changes(old, new) -> list[str]:
    """What differs between two task cores (:class:`~quadgym.tasks.base.Task`) that an env
    cannot change in place: task, control rate, action mode, vehicle, observation terms and
    bounds, and the structure of the task state. Empty: they can swap."""
    a, b = old.cfg, new.cfg
    diffs = [
        f"{key}: {getattr(a, key)!r} -> {getattr(b, key)!r}"
        for key in ("task", "control_hz", "action_mode", "vehicle")
        if getattr(a, key) != getattr(b, key)
    ]
    if old.layout.names != new.layout.names:
        diffs.append(_named_changes("observation terms", old.layout.names, new.layout.names))
    elif not (
        np.array_equal(old.layout.low, new.layout.low)
        and np.array_equal(old.layout.high, new.layout.high)
    ):
        diffs.append("observation bounds differ")
    if diffs:
        return diffs
    rows = old.episode_rows(a)  # one episode: a fleet's K drones
    sa = structure(old.initial(np.random.default_rng(0), rows))
    sb = structure(new.initial(np.random.default_rng(0), rows))
    return [
        _named_changes("randomized vehicle fields", sa[k], sb[k])
        if k == "randomized"
        else f"state {k}: {sa[k]!r} -> {sb[k]!r}"
        for k in sa
        if sa[k] != sb[k]
    ]


def check_switch(old, new) -> None:
    """ValueError naming every :func:`interface_changes` of ``old`` -> ``new``, if any."""
    diffs = interface_changes(old, new)
    if diffs:
        raise ValueError(
            "set_task_config may change values, not what the env keeps or shows (switch "
            "features on in every stage, e.g. a small randomization instead of none): "
            + "; ".join(diffs)
        )


__all__ = ["check_switch", "interface_changes"]
