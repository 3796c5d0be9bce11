"""The race world: gates, obstacles, tracks, and batched gate, contact and range checks.

NumPy/SciPy, and numba for the loops over the envs (:mod:`.sweep`, :mod:`.nearby`);
imports only ``quadgym.config`` and ``quadgym.files`` besides: no task, no env.
See docs/racing.md. World frame NED (z down, altitude = -z), docs/model.md "Frames".
"""

from quadgym.geometry.batch import TrackBatch
from quadgym.geometry.collisions import KINDS, Contacts, contacts
from quadgym.geometry.events import GatePasses, gate_passes
from quadgym.geometry.generate import (
    GeneratorConfig,
    PerturbConfig,
    perturb,
    random_track,
    random_tracks,
)
from quadgym.geometry.grid import ClearanceGrid, clearance_grid, perturbation_slack
from quadgym.geometry.sensing import (
    fibonacci_directions,
    nearest_obstacles_body,
    next_gates_body,
    range_sensor,
)
from quadgym.geometry.shapes import Box, Gate, Pole, StartPose
from quadgym.geometry.track import Track, load_track, save_track, validate_track

__all__ = [
    "KINDS",
    "Box",
    "ClearanceGrid",
    "Contacts",
    "Gate",
    "GatePasses",
    "GeneratorConfig",
    "PerturbConfig",
    "Pole",
    "StartPose",
    "Track",
    "TrackBatch",
    "clearance_grid",
    "contacts",
    "fibonacci_directions",
    "gate_passes",
    "load_track",
    "nearest_obstacles_body",
    "next_gates_body",
    "perturb",
    "perturbation_slack",
    "random_track",
    "random_tracks",
    "range_sensor",
    "save_track",
    "validate_track",
]
