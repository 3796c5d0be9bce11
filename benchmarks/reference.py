"""The machine's speed figure every benchmark prints beside its wall times.

``shared/bench/reference_workload.py`` beside the checkout (or beside a folder holding it: a
git worktree such as ``wt/<name>``) prints seconds; the issues'
wall-time targets hold where it prints about 0.9 s, so a time measured where it prints R
compares with a target T as ``time <= T * R / 0.9``.

The scale is the issues' rule, and only an estimate across CPU kinds: from machines printing
1.9-3.2 s to one printing 0.93-1.08 s the reference ran 2.0-2.8x faster but the trainings
1.2-1.8x (docs/results.md "Re-measured on a machine at the nominal speed"), so a time scaled
from a slow machine can be optimistic; a time measured where it prints ~0.9 s is not scaled.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

_WORKLOAD = Path("shared", "bench", "reference_workload.py")
REFERENCE = next(
    (p / _WORKLOAD for p in Path(__file__).resolve().parents[2:] if (p / _WORKLOAD).is_file()),
    Path(__file__).resolve().parents[2] / _WORKLOAD,
)
NOMINAL_S = 0.9


def reference_s() -> float | None:
    """What ``reference_workload.py`` prints (s), or None where it is absent or fails."""
    if not REFERENCE.is_file():
        return None
    out = subprocess.run([sys.executable, str(REFERENCE)], capture_output=True, text=True)
    try:
        return float(out.stdout.strip().splitlines()[-1])
    except (ValueError, IndexError):
        return None


def machine_scale(*figures: float | None) -> float | None:
    """How much slower than nominal this machine ran: the mean of the ``figures`` printed
    around a measurement (before and after it) over :data:`NOMINAL_S`; None without any."""
    known = [f for f in figures if f is not None]
    return sum(known) / len(known) / NOMINAL_S if known else None


def reference_figure() -> str:
    """The figure as a phrase to print: ``2.31 s (nominal machine 0.9 s)`` or why not."""
    ref = reference_s()
    if ref is None:
        return f"unavailable ({REFERENCE} missing or failed)"
    return f"{ref:.3g} s (nominal machine {NOMINAL_S} s)"
