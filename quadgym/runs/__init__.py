"""The run directory: what ``quadgym-train`` writes and evaluation, export and sweeps read.

It sits below training and evaluation so that both use one definition of it:

* :mod:`~quadgym.runs.rundir` - layout, exclusive lock, atomic saves, the newest intact model;
* :mod:`~quadgym.runs.files` - :func:`resolve_run`: a run's model, statistics and config;
* :mod:`~quadgym.runs.provenance` - its config.yaml describes its model, by value.

The contract and the interruption guarantees are in ``docs/runs.md``.
"""

from quadgym.runs.files import RunFiles, resolve_run
from quadgym.runs.provenance import RESUMABLE, check_config_matches_model, config_record
from quadgym.runs.rundir import RunDirError

__all__ = [
    "RESUMABLE",
    "RunDirError",
    "RunFiles",
    "check_config_matches_model",
    "config_record",
    "resolve_run",
]
