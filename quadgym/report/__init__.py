"""The browser flight viewer: a generic scene schema and the self-contained ``report.html``.

This package knows nothing of tasks or evaluations (NumPy and the standard library only):
:mod:`quadgym.report.scene` defines what is drawn (drones with their attitude and rotor layout,
targets, waypoints, reference paths, race gates, obstacles, fleets), :mod:`quadgym.report.page`
writes the HTML. :mod:`quadgym.evaluation.report` fills it from evaluation results. See
docs/report.md.
"""

from quadgym.report.page import render_page, write_page
from quadgym.report.scene import (
    PLUS_ARM_ANGLES_RAD,
    X_ARM_ANGLES_RAD,
    Box,
    Cylinder,
    Drone,
    Episode,
    Gate,
    Pad,
    Run,
    Vehicle,
)

__all__ = [
    "PLUS_ARM_ANGLES_RAD",
    "X_ARM_ANGLES_RAD",
    "Box",
    "Cylinder",
    "Drone",
    "Episode",
    "Gate",
    "Pad",
    "Run",
    "Vehicle",
    "render_page",
    "write_page",
]
